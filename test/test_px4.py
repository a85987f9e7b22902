"""The px4 family: PX4's rate and attitude arithmetic on cases derived by hand, its allocation from the
rotors, its filters, QGroundControl's .params files, and episodes of the x500 on PX4's defaults."""
import math
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dronetune_ros.controllers.px4 import law, parameters as px4p
from dronetune_ros.controllers.px4.rollout import rollout
from dronetune_ros.model import QuadrotorParams, Scenario
from dronetune_ros.model.params import with_vehicle
from dronetune_ros.model.reference import OBSERVATION
from dronetune_ros.paramfiles import qgc

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'px4_x500.yaml'
X500 = replace(with_vehicle(QuadrotorParams(), 'x500'), rotor_model=True, torque_input='body')
DT = 0.004


def _law(**values):
    return px4p.law_vector(px4p.vector(values), X500, DT)


def _mem(**entries):
    mem = np.zeros((1, law.NM))
    for name, value in entries.items():
        mem[0, law.MEM.index(name)] = value
    return mem


def test_the_rate_controller_is_p_on_the_error_plus_the_integrator_minus_d_on_the_acceleration_plus_ff():
    gains = _law(MC_ROLLRATE_P=0.2, MC_ROLLRATE_D=0.004, MC_ROLLRATE_FF=0.05, MC_ROLLRATE_K=1.5,
                 MC_PITCHRATE_P=0.1, MC_YAWRATE_P=0.3)
    assert law.rate_torque((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), gains, 0, _mem(), 0) == (0.0, 0.0, 0.0)
    torque = law.rate_torque((0.1, 0.2, -0.3), (0.5, 0.0, 0.1), (2.0, 0.0, 0.0), gains, 0, _mem(INT_X=0.07), 0)
    # K scales P and D, not FF; a gain is the float32 PX4 holds
    f = qgc.float32
    assert torque[0] == pytest.approx(1.5 * f(0.2) * 0.4 + 0.07 - 1.5 * f(0.004) * 2.0 + f(0.05) * 0.5, rel=1e-15)
    assert torque[1] == pytest.approx(f(0.1) * -0.2, rel=1e-15) and torque[2] == pytest.approx(f(0.3) * 0.4, rel=1e-15)


def test_the_integrator_fades_with_the_i_factor_stops_at_its_limit_and_freezes_into_saturation():
    gains, dt = _law(MC_ROLLRATE_I=0.5, MC_RR_INT_LIM=0.1), 0.01
    mem = _mem()
    law.rate_integrate((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), gains, 0, mem, 0, dt)
    f = 1.0 - (1.0 / math.radians(400.0)) ** 2
    assert mem[0, law.M_INT] == pytest.approx(f * 0.5 * 1.0 * dt, rel=1e-15)
    mem = _mem()
    law.rate_integrate((0.0, 0.0, 0.0), (math.radians(500.0), 0.0, 0.0), gains, 0, mem, 0, dt)
    assert mem[0, law.M_INT] == 0.0                      # beyond 400 deg/s of error the i-factor is 0
    mem = _mem(INT_X=0.099)
    law.rate_integrate((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), gains, 0, mem, 0, dt)
    assert mem[0, law.M_INT] == qgc.float32(0.1)         # MC_RR_INT_LIM
    mem = _mem(INT_X=0.05, SAT_POS_X=1.0)
    law.rate_integrate((0.0, 0.0, 0.0), (1.0, 0.0, 0.0), gains, 0, mem, 0, dt)
    assert mem[0, law.M_INT] == 0.05                     # saturated upward: a positive error does not wind up
    law.rate_integrate((0.0, 0.0, 0.0), (-1.0, 0.0, 0.0), gains, 0, mem, 0, dt)
    assert mem[0, law.M_INT] < 0.05                      # but a negative one unwinds


def test_the_attitude_controller_gives_p_times_the_small_error_and_weights_yaw():
    gains = _law(MC_ROLL_P=5.0, MC_PITCH_P=4.0, MC_YAW_P=2.0, MC_YAW_WEIGHT=0.5)
    level = law.euler_quaternion(0.0, 0.0, 0.0)
    assert law.attitude(level, level, gains, 0) == (0.0, 0.0, 0.0)
    rates = law.attitude(level, law.euler_quaternion(0.01, 0.0, 0.0), gains, 0)
    assert rates[0] == pytest.approx(5.0 * 0.01, rel=1e-4) and abs(rates[1]) < 1e-12 and abs(rates[2]) < 1e-12
    # pure yaw error: the yaw weight scales the error and PX4 divides the yaw gain by it, so P acts
    rates = law.attitude(level, law.euler_quaternion(0.0, 0.0, 0.02), gains, 0)
    assert rates[2] == pytest.approx(2.0 * 0.02, rel=1e-3)
    # large errors stop at the rate limits (220 deg/s for roll)
    rates = law.attitude(level, law.euler_quaternion(1.0, 0.0, 0.0), _law(MC_ROLL_P=12.0), 0)
    assert rates[0] == math.radians(220.0)


def test_the_normalised_allocation_of_an_x_frame_is_pxs_and_inverts_its_effectiveness():
    mix, effect = px4p.normalised_allocation(X500)
    assert np.allclose(np.abs(mix[:, :2]), 1 / math.sqrt(2)) and np.allclose(np.abs(mix[:, 2:]), 1.0)
    assert np.allclose(effect @ mix, np.eye(4), atol=1e-12)
    # each rotor's share of roll has the sign of its y position (FLU), yaw that of its spin against it
    rotors = np.asarray(X500.rotors).reshape(-1, 3)
    assert np.array_equal(np.sign(mix[:, 0]), np.sign(rotors[:, 1]))
    assert np.array_equal(np.sign(mix[:, 2]), -rotors[:, 2])


def test_sequential_desaturation_keeps_roll_lowers_thrust_and_flags_what_it_cut():
    gains = _law()
    u = law.allocate((0.0, 0.0, 0.0), 0.5, gains, 0)
    assert u == pytest.approx((0.5, 0.5, 0.5, 0.5), abs=1e-14)
    mix, effect = px4p.normalised_allocation(X500)
    u = law.allocate((0.6, 0.0, 0.0), 0.76, gains, 0)     # a roll that fits only below hover thrust
    achieved = effect @ np.array(u)
    assert min(u) >= 0.0 and max(u) <= 1.0
    assert achieved[0] == pytest.approx(0.6, abs=1e-12) and achieved[3] < 0.76   # thrust gave way to the roll
    mem = _mem()
    u = law.allocate((1.0, 0.0, 0.0), 0.76, gains, 0)     # an X spreads roll 1 over 1.41 of the range:
    law._saturation((1.0, 0.0, 0.0), u, gains, 0, mem, 0)
    assert (effect @ np.array(u))[0] == pytest.approx(1 / math.sqrt(2), abs=1e-12)   # the most it can
    assert mem[0, law.M_SAT_POS] == 1.0 and mem[0, law.M_SAT_NEG] == 0.0
    mem = _mem()
    u = law.allocate((0.0, 0.0, 1.0), 0.76, gains, 0)     # full yaw does not fit: yaw is cut and flagged
    law._saturation((0.0, 0.0, 1.0), u, gains, 0, mem, 0)
    assert (effect @ np.array(u))[2] < 1.0 and mem[0, law.M_SAT_POS + 2] == 1.0 and mem[0, law.M_SAT_NEG + 2] == 0.0


def test_the_filters_are_pxs_butterworth_and_first_order_low_passes():
    b0, b1, b2, a1, a2 = px4p.biquad(40.0, 250.0)
    assert (b0, a1, a2) == pytest.approx((0.14532388, -0.67102909, 0.25232463), abs=1e-8)   # PX4's figures
    assert (b0 + b1 + b2) / (1 + a1 + a2) == pytest.approx(1.0)   # unit gain at DC
    assert px4p.biquad(0.0, 250.0) == (1.0, 0.0, 0.0, 0.0, 0.0) and px4p.biquad(130.0, 250.0)[0] == 1.0
    assert px4p.alpha(30.0, 1 / 250.0) == pytest.approx(0.42987, abs=1e-5) and px4p.alpha(0.0, 0.004) == 1.0


def test_the_kept_setpoint_quaternion_flies_as_one_made_afresh_when_the_reference_holds_or_moves():
    """The law keeps the attitude setpoint's quaternion between steps whose reference angles are the same: each
    step's command equals that of a controller whose kept quaternion was spoilt (NaN: made again)."""
    from dronetune_ros.model.arrays import pack_params
    gains, Pc = _law(), pack_params(X500)
    m = np.array([0.1, -0.2, -0.3, 0.2, 0.1, -0.1, 0.3, -0.2, 0.5, 0.4, -0.3, 0.2])
    kept = _mem()
    for ref in ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.1, -0.05, 0.3), (0.1, -0.05, 0.3), (0.1, -0.05, 0.0),
                (0.1, 0.0, 0.0), (0.0, 0.0, 0.0)):
        row = np.zeros(law.MISSION + 1)
        row[:3], row[3] = ref, 0.5
        fresh = kept.copy()
        fresh[0, law.M_SP:law.M_SP + 3] = np.nan
        assert law.control(m, row, gains, 0, kept, 0, Pc, DT) == law.control(m, row, gains, 0, fresh, 0, Pc, DT), ref
        assert np.array_equal(kept, fresh)


def test_pxs_defaults_fly_the_x500_out_of_the_papers_upset_and_a_bad_gain_loses_it():
    scenario = Scenario(dt=DT, duration=4.0)
    defaults = px4p.vector({'MPC_THR_HOVER': px4p.hover_thrust(X500)})
    result = rollout([defaults, px4p.vector({'MC_ROLLRATE_P': 0.5, 'MC_ROLLRATE_K': 5.0, 'MC_ROLLRATE_D': 0.01})],
                     X500, scenario, traces=True)
    assert not result.diverged[0]
    final = result.traces.states[0, -1]
    assert np.all(np.abs(final[6:9]) < 0.02) and abs(final[2]) < 0.1     # level, and back near z = 0
    assert result.cost[1] > 2 * result.cost[0]


def test_the_family_refuses_a_vehicle_it_cannot_fly():
    with pytest.raises(ValueError, match='controller px4 needs rotor_model: true'):
        rollout(px4p.DEFAULTS, replace(X500, rotor_model=False), Scenario(dt=DT, duration=0.1))
    with pytest.raises(ValueError, match="controller px4 needs torque_input: body .*got 'euler'"):
        rollout(px4p.DEFAULTS, replace(X500, torque_input='euler'), Scenario(dt=DT, duration=0.1))


def test_a_params_file_round_trips_the_float32_values_a_vehicle_holds(tmp_path):
    values = {'MC_ROLLRATE_P': 0.123456789, 'MC_ROLLRATE_D': 0.003, 'MC_ROLL_P': 12.0}
    path = qgc.write(tmp_path / 'tuned.params', values, comments=['vehicle x500'])
    text = path.read_text()
    assert '1\t1\tMC_ROLLRATE_P\t0.123456791043281555\t9' in text and '12.000000000000000000' in text
    read = qgc.read(path)
    assert read == {k: qgc.float32(v) for k, v in values.items()}
    assert qgc.write(tmp_path / 'again.params', read, comments=['vehicle x500']).read_text() == text


@pytest.mark.parametrize('line, named', [
    ('1\t1\tMC_ROLLRATE_P\t0.1', '5 tab-separated fields'),
    ('1 1 MC_ROLLRATE_P 0.1 9', '5 tab-separated fields'),
    ('1\t1\tMC_ROLLRATE_P\tfast\t9', "MC_ROLLRATE_P: value and type must be numbers, got 'fast'"),
    ('1\t1\tMC_ROLLRATE_P\t0.1\t4', 'MC_ROLLRATE_P: type must be 9 (REAL32) or 6 (INT32), got 4'),
])
def test_a_malformed_params_line_is_named_with_its_line_number(tmp_path, line, named):
    path = tmp_path / 'bad.params'
    path.write_text(f'# Vehicle-Id Component-Id Name Value Type\n{line}\n')
    with pytest.raises(ValueError, match=r'bad\.params:2: .*' + re.escape(named)):
        qgc.read(path)


def test_a_px4_controller_parameter_file_is_a_gain_set_and_a_stranger_key_is_named(tmp_path):
    path = tmp_path / 'best_gains.yaml'
    path.write_text("/**/controller:\n  ros__parameters:\n    MC_ROLLRATE_P: [0.25]\n    gains_id: 0.0\n")
    assert px4p.read(path, X500)[px4p.NAMES.index('MC_ROLLRATE_P')] == qgc.float32(0.25)
    path.write_text("/**/controller:\n  ros__parameters:\n    MC_ROLLRATE_Q: [0.25]\n")
    with pytest.raises(ValueError, match="'MC_ROLLRATE_Q' is not a parameter of the px4 family"):
        px4p.read(path, X500)
    path.write_text("/**/controller:\n  ros__parameters:\n    MC_ROLLRATE_P: fast\n")
    with pytest.raises(ValueError, match="MC_ROLLRATE_P must be a number"):
        px4p.read(path, X500)


def test_a_px4_parameter_unknown_or_outside_pxs_range_is_refused_by_name():
    with pytest.raises(ValueError, match="'MC_ROLLRATE_Q' is not a parameter of the px4 family"):
        px4p.vector({'MC_ROLLRATE_Q': 0.1})
    with pytest.raises(ValueError, match='MC_ROLLRATE_P must be .*>= 0.01 and <= 0.5, got 0.9'):
        px4p.vector({'MC_ROLLRATE_P': 0.9})


def _simulate(*args):
    import json
    import subprocess
    import sys
    run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'simulate', '--controller', 'px4', '--params-file',
                          str(CONFIG), *args], capture_output=True, text=True, timeout=600)
    return run, (json.loads(run.stdout) if run.returncode == 0 else None)


def test_simulate_flies_pxs_defaults_a_params_file_and_pairs_and_refuses_a_parameter_px4_lacks(tmp_path):
    run, default = _simulate('--json')
    assert run.returncode == 0 and not default['diverged'], run.stderr
    # the gains on a vehicle now, as QGC saved them: the same episode as the pairs that say them
    path = qgc.write(tmp_path / 'vehicle.params', {'MC_ROLLRATE_P': 0.3, 'MC_PITCHRATE_P': 0.3})
    _, from_file = _simulate('--gains', str(path), '--json')
    _, from_pairs = _simulate('--gains', f'MC_ROLLRATE_P={qgc.float32(0.3)!r},MC_PITCHRATE_P={qgc.float32(0.3)!r}',
                              '--json')
    assert from_file == from_pairs and from_file['cost'] != default['cost']
    path.write_text(path.read_text() + '1\t1\tMC_ROLLRATE_Q\t0.1\t9\n')
    run, _ = _simulate('--gains', str(path))
    assert run.returncode == 2 and "'MC_ROLLRATE_Q' is not a parameter of the px4 family" in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
    run, _ = _simulate('--gains', 'MC_ROLLRATE_P=0.9')
    assert run.returncode == 2 and 'MC_ROLLRATE_P must be >= 0.01 and <= 0.5, got 0.9' in run.stderr


LOG = Path(__file__).resolve().parent / 'data' / 'px4_ulog' / 'sample_log_small.ulg'


def test_a_px4_flight_logs_parameters_are_a_gain_set_of_the_vehicle_that_flew_it(tmp_path):
    from dronetune_ros.paramfiles import ulog
    values = ulog.read(LOG)
    assert len(values) == 980 and values['MC_ROLLRATE_MAX'] == 60.0 and values['IMU_DGYRO_CUTOFF'] == 15.0
    gains = px4p.read(LOG, X500)
    for name in px4p.NAMES:
        if name != 'MPC_THR_HOVER':    # the log's float32, every one it holds; PX4's default where it holds none
            expected = values[name] if name in values else px4p.DEFAULTS[px4p.NAMES.index(name)]
            assert gains[px4p.NAMES.index(name)] == expected, name
    assert 'MPC_THR_XY_MARG' not in values    # the log's PX4 predates the horizontal thrust margin
    # the log's vehicle estimated its hover thrust (MPC_USE_HTE 1): the model flies its own hover there
    assert values['MPC_USE_HTE'] == 1.0 and gains[px4p.NAMES.index('MPC_THR_HOVER')] == px4p.defaults(X500)[
        px4p.NAMES.index('MPC_THR_HOVER')]
    assert px4p.from_log({**values, 'MPC_USE_HTE': 0.0})['MPC_THR_HOVER'] == values['MPC_THR_HOVER']
    # simulate flies the log's gains as the same values given by name
    changed = {n: values[n] for n in px4p.NAMES if n != 'MPC_THR_HOVER' and n in values
               and values[n] != px4p.DEFAULTS[px4p.NAMES.index(n)]}
    assert changed   # the log's vehicle was not on every default
    _, from_log = _simulate('--gains', str(LOG), '--json')
    _, by_name = _simulate('--gains', ','.join(f'{n}={v!r}' for n, v in changed.items()), '--json')
    assert from_log == by_name
    # a log cut short before its parameters, or another file, is named in one line
    short = tmp_path / 'short.ulg'
    short.write_bytes(LOG.read_bytes()[:5000])
    other = tmp_path / 'other.ulg'
    other.write_bytes(b'not a log at all')
    for path, words in ((short, 'the log holds no parameters'), (other, 'not a PX4 ULog')):
        run, _ = _simulate('--gains', str(path))
        assert run.returncode == 2 and f'{path}: {words}' in run.stderr and len(run.stderr.strip().splitlines()) == 1


def test_the_stepwise_cascade_on_any_plant_flies_the_fused_episodes_bit_for_bit_and_rotorpy_agrees():
    from dronetune_ros.controllers.px4.rollout import BatchController
    from dronetune_ros.plants import plant_rollout
    from dronetune_ros.scenarios import ScenarioSet, load_scenario_set
    robust = load_scenario_set(CONFIG)      # wind, noise, biases, delays, motor lag, uncertain vehicles
    arrays = robust.arrays(0, 3)
    gains = np.stack([px4p.defaults(robust.params), px4p.vector({'MC_ROLLRATE_P': 0.25, 'MC_YAWRATE_I': 0.2})])
    fused = rollout(gains, scenarios=arrays, kinds='all')
    stepwise = plant_rollout('model', gains, arrays, kinds='all')     # the lockstep a plant node runs
    assert np.array_equal(fused.metrics, stepwise.metrics, equal_nan=True)
    assert np.array_equal(fused.diverged, stepwise.diverged)
    # a drone whose observation is not finite keeps its command and its state
    law_ = BatchController(robust.params, robust.base, gains[:1], repeat=2)
    observed = np.zeros((2, OBSERVATION))
    out = np.full((2, 4), 7.0)
    observed[1, 3] = np.nan
    law_.command(observed, out)
    assert np.all(out[1] == 7.0) and np.all(law_.mem[1] == 0.0) and out[0, 0] > 0 and np.any(law_.mem[0] != 0.0)
    # RotorPy's rigid body and rotors under PX4's cascade: within 2 % of the model on the x500 in wind and lag
    base = Scenario(dt=DT, duration=2.0, controller='px4')
    small = ScenarioSet({'seed': 3, 'n_scenarios': 2, 'wind_speed': [0.0, 3.0], 'motor_time_constant': [0.0125, 0.025]},
                        X500, base)
    model = rollout(gains[:1], scenarios=small.arrays(), kinds='all').cost
    flown = plant_rollout('rotorpy', gains[:1], small.arrays(), kinds='all').cost   # measured: -0.22 % in the mean
    assert np.all(np.abs(flown / model - 1.0) < 0.02), (model, flown)
