"""The ardupilot family: ArduPilot's AC_PID, square-root controller, mixer and thrust curve on cases derived by
hand, Mission Planner's .parm files, the X500 V2 frame tune, and episodes of the x500 on ArduPilot's defaults."""
import json
import math
import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dronetune_ros.controllers.ardupilot import law, margins, parameters as app
from dronetune_ros.controllers.ardupilot.rollout import BatchController, rollout
from dronetune_ros.model import QuadrotorParams, Scenario
from dronetune_ros.model.params import load_config, with_vehicle
from dronetune_ros.paramfiles import parm
from support import patience

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'ardupilot_x500.yaml'
X500 = replace(with_vehicle(QuadrotorParams(), 'x500'), rotor_model=True, torque_input='body')
DT = 0.0025
f32 = parm.float32


def _law(**values):
    """The law of ArduPilot's defaults with ``values`` (as float32; unchecked, so a filter may be off at 0)."""
    gains = app.DEFAULTS.copy()
    for name, value in values.items():
        gains[app.NAMES.index(name)] = f32(value)
    return app.law_vector(gains, X500, DT)


def _pid(gains, steps, limit=False):
    """The roll rate PID's (out, ff, integrator) over ``steps`` of (target, measurement), from a reset."""
    mem, out = np.zeros((1, law.NM)), []
    for k, (target, measurement) in enumerate(steps):
        o, ff = law.rate_pid(0, target, measurement, limit, k == 0, gains, 0, mem, 0, DT)
        out.append((o, ff, mem[0, law.M_PID + 3]))
    return out


def test_the_rate_pid_is_p_on_the_filtered_error_plus_its_integrator_and_d_within_pdmx():
    none = dict(ATC_RAT_RLL_FLTT=0.0, ATC_RAT_RLL_FLTE=0.0, ATC_RAT_RLL_FLTD=0.0)   # filters off: alpha 1
    assert _pid(_law(**none), [(0.0, 0.0)] * 3) == [(0.0, 0.0, 0.0)] * 3
    g = _law(**none, ATC_RAT_RLL_P=0.2, ATC_RAT_RLL_I=0.5, ATC_RAT_RLL_D=0.01, ATC_RAT_RLL_FF=0.1)
    (o0, ff0, i0), (o1, ff1, i1) = _pid(g, [(1.0, 0.4), (1.0, 0.1)])
    # the reset step: no derivative; the integrator takes one step of the error before it is used
    assert i0 == pytest.approx(f32(0.5) * 0.6 * DT, rel=1e-15)
    assert o0 == pytest.approx(f32(0.2) * 0.6 + i0, rel=1e-15) and ff0 == pytest.approx(f32(0.1) * 1.0, rel=1e-15)
    assert o1 == pytest.approx(f32(0.2) * 0.9 + i1 + f32(0.01) * (0.9 - 0.6) / DT, rel=1e-12)
    # PDMX scales P + D down to it, the integrator aside; D_FF is on the target's rate of change
    g = _law(**none, ATC_RAT_RLL_P=0.4, ATC_RAT_RLL_I=0.01, ATC_RAT_RLL_PDMX=0.1, ATC_RAT_RLL_D_FF=0.02)
    (_, _, i0), (o1, ff1, i1) = _pid(g, [(0.0, 0.0), (2.0, 0.0)])
    assert o1 == pytest.approx(f32(0.1) + i1, rel=1e-6) and ff1 == pytest.approx(f32(0.02) * 2.0 / DT, rel=1e-12)


def test_the_integrator_stops_at_imax_and_only_shrinks_while_the_motors_are_at_a_limit():
    g = _law(ATC_RAT_RLL_FLTT=0.0, ATC_RAT_RLL_FLTE=0.0, ATC_RAT_RLL_I=2.0, ATC_RAT_RLL_IMAX=0.01)
    assert _pid(g, [(1.0, 0.0)] * 20)[-1][2] == pytest.approx(f32(0.01))        # 2 x 1 x 0.0025 a step, to 0.01
    mem = np.zeros((1, law.NM))
    law.rate_pid(0, 1.0, 0.0, False, True, g, 0, mem, 0, DT)
    held = mem[0, law.M_PID + 3]
    law.rate_pid(0, 1.0, 0.0, True, False, g, 0, mem, 0, DT)                    # limited: the error would grow it
    assert mem[0, law.M_PID + 3] == held
    law.rate_pid(0, -1.0, 0.0, True, False, g, 0, mem, 0, DT)                   # limited: the error shrinks it
    assert mem[0, law.M_PID + 3] == pytest.approx(held - f32(2.0) * DT)


def test_the_filters_are_arduipilots_low_passes():
    alpha = app.lowpass_alpha(20.0, DT)
    assert alpha == pytest.approx(DT / (DT + 1.0 / (2.0 * math.pi * 20.0))) and app.lowpass_alpha(0.0, DT) == 1.0
    g = _law(ATC_RAT_RLL_FLTT=20.0, ATC_RAT_RLL_FLTE=0.0, ATC_RAT_RLL_P=1.0, ATC_RAT_RLL_I=0.01)
    mem = np.zeros((1, law.NM))
    law.rate_pid(0, 0.0, 0.0, False, True, g, 0, mem, 0, DT)
    law.rate_pid(0, 1.0, 0.0, False, False, g, 0, mem, 0, DT)
    assert mem[0, law.M_PID] == pytest.approx(alpha)                           # the target moved by alpha


@pytest.mark.parametrize('error, p, limit, dt, expected', [
    (0.1, 2.0, 4.0, 0.0, 0.2),                                  # within limit / p^2 = 1: P
    (10.0, 2.0, 4.0, 0.0, math.sqrt(2 * 4 * (10 - 0.5))),       # beyond: the square root, from the linear part on
    (-10.0, 2.0, 4.0, 0.0, -math.sqrt(76.0)),
    (3.0, 0.0, 2.0, 0.0, math.sqrt(12.0)),                      # no P: the square root alone
    (0.1, 2.0, 4.0, 1.0, 0.1),                                  # never more than the error in one step
    (0.5, 3.0, 0.0, 0.0, 1.5),                                  # no limit: P
])
def test_the_square_root_controller_is_arduipilots(error, p, limit, dt, expected):
    assert law.sqrt_controller(error, p, limit, dt) == pytest.approx(expected, rel=1e-12)
    if dt == 0.0 and p > 0 and limit > 0:
        assert law.inv_sqrt_controller(expected, p, limit) == pytest.approx(error, rel=1e-9)


def test_the_mixer_hovers_evenly_keeps_yaw_headroom_and_scales_roll_to_fit():
    g = _law()
    f = app.factors(X500)
    assert np.allclose(np.abs(f), 0.5)                          # an X frame: every factor +-0.5 after normalising
    assert np.all(f[0][f[0] > 0] == 0.5) and set(np.sign(f[2])) == {-1.0, 1.0}

    def mix(roll, pitch, yaw, throttle):
        mem = np.zeros((1, law.NM))
        mem[0, law.M_THROTTLE_FILT] = mem[0, law.M_THROTTLE_AVG_MAX] = throttle
        return np.array(law.motors(roll, pitch, yaw, g, 0, mem, 0)), mem[0, law.M_LIMIT:law.M_LIMIT + 5]

    thrust, limits = mix(0.0, 0.0, 0.0, 0.4)
    assert np.allclose(thrust, 0.4) and not limits.any()
    thrust, limits = mix(0.0, 0.0, 0.9, 0.5)                    # within the room left (0.5 / 0.5): all of it
    assert np.allclose(np.sort(thrust), [0.05, 0.05, 0.95, 0.95]) and not limits.any()
    thrust, limits = mix(0.0, 0.0, 1.5, 0.5)                    # beyond it: cut to the room, flagged
    assert np.allclose(np.sort(thrust), [0.0, 0.0, 1.0, 1.0]) and limits[2] == 1.0 and not limits[:2].any()
    thrust, limits = mix(3.0, 0.0, 0.0, 0.5)                    # roll beyond the range: scaled to fit, all flagged
    assert thrust.min() == pytest.approx(0.0) and thrust.max() == pytest.approx(1.0) and limits[:3].all()


def test_the_thrust_curve_linearises_the_expo_within_the_spin_range():
    g = _law(MOT_THST_EXPO=0.65, MOT_SPIN_MIN=0.15, MOT_SPIN_MAX=0.95)
    for thrust in (0.0, 0.2, 0.64, 1.0):
        a = law.thrust_to_actuator(thrust, g, 0)
        x = (a - 0.15) / 0.8
        assert (1 - f32(0.65)) * x + f32(0.65) * x * x == pytest.approx(thrust, abs=1e-7)
    assert law.thrust_to_actuator(0.5, _law(MOT_THST_EXPO=0.0), 0) == pytest.approx(f32(0.15) + 0.5 * (f32(0.95) - f32(0.15)))


def test_the_hover_throttle_is_what_hover_learning_finds_and_the_defaults_fly_the_x500():
    hover = app.defaults(X500)[app.NAMES.index('MOT_THST_HOVER')]
    assert hover == f32(app.hover_throttle(X500)) and 0.6 < hover < 0.7     # the gz x500's 34 N for 19.6 N
    params, scenario = load_config(CONFIG)
    ok = rollout(app.defaults(params), params, scenario)
    assert not ok.diverged[0] and ok.cost[0] < 0.5
    bad = rollout(app.vector({'ATC_RAT_RLL_P': 0.5, 'ATC_RAT_RLL_D': 0.05}, app.defaults(params)), params, scenario)
    assert bad.diverged[0] or bad.cost[0] > 5 * ok.cost[0]


def test_the_stepwise_controller_flies_the_fused_episode_bit_for_bit():
    from dronetune_ros.plants import plant_rollout
    from dronetune_ros.scenarios import ScenarioSet
    params, scenario = load_config(CONFIG)
    arrays = ScenarioSet.nominal(params, replace(scenario, duration=2.0)).arrays()
    gains = np.vstack([app.defaults(params), app.frame_tune(params)])
    fused, stepwise = rollout(gains, scenarios=arrays, kinds='all'), plant_rollout('model', gains, arrays, kinds='all')
    assert np.array_equal(fused.metrics, stepwise.metrics, equal_nan=True)


def test_the_family_refuses_a_vehicle_it_cannot_fly():
    with pytest.raises(ValueError, match='controller ardupilot needs rotor_model: true'):
        rollout(app.DEFAULTS, replace(X500, rotor_model=False), Scenario(controller='ardupilot', duration=0.1))
    with pytest.raises(ValueError, match='needs torque_input: body'):
        BatchController(replace(X500, torque_input='euler'), Scenario(), app.DEFAULTS)


def test_a_parm_file_round_trips_the_float32_values_a_vehicle_holds(tmp_path):
    values = {'ATC_RAT_RLL_P': 0.123456789, 'ATC_ANG_RLL_P': 26.35878, 'PSC_ACCZ_I': 0.6}
    text = parm.text(values, ['vehicle x500'])
    assert 'ATC_RAT_RLL_P,0.12345679\n' in text and 'ATC_ANG_RLL_P,26.35878\n' in text
    path = tmp_path / 'tuned.parm'
    path.write_text(text)
    read = parm.read(path)
    assert read == {k: f32(v) for k, v in values.items()} and parm.text(read, ['vehicle x500']) == text


@pytest.mark.parametrize('line, named', [
    ('ATC_RAT_RLL_P', 'a parameter line is NAME,VALUE'),
    ('ATC_RAT_RLL_P,0.1,9', 'a parameter line is NAME,VALUE'),
    ('ATC_RAT_RLL_P,fast', "ATC_RAT_RLL_P: the value must be a number, got 'fast'"),
    ('ATC_RAT_RLL_P,nan', 'ATC_RAT_RLL_P: the value must be a finite float32'),
    ('ATC_RAT_RLL_P,1e39', 'ATC_RAT_RLL_P: the value must be a finite float32'),
    ('atc_rat_rll_p,0.1', "'atc_rat_rll_p' is not an ArduPilot parameter name"),
])
def test_a_malformed_parm_line_is_named_with_its_line_number(tmp_path, line, named):
    path = tmp_path / 'bad.parm'
    path.write_text(f'# saved by Mission Planner\n{line}\n')
    with pytest.raises(ValueError, match=r'bad\.parm:2: .*' + re.escape(named)):
        parm.read(path)


def test_a_vehicles_whole_parm_file_gives_the_familys_parameters_and_refuses_a_stranger_among_them(tmp_path):
    # the published X500 V2 frame tune, in MAVProxy's NAME VALUE form, with settings of other subsystems
    path = tmp_path / 'Holybro-X500v2-bdshot.param'
    path.write_text(''.join(f'{n:<16} {v}\n' for n, v in app.FRAME_TUNE.items())
                    + 'INS_HNTCH_ENABLE 1\nSERVO_BLH_AUTO   1\nMOT_BAT_VOLT_MAX 16.8\nATC_RAT_RLL_SMAX 0\n')
    assert np.array_equal(app.read(path, X500), app.frame_tune(X500))
    path.write_text(path.read_text() + 'ATC_RAT_RLL_PP 0.2\n')
    with pytest.raises(ValueError, match="'ATC_RAT_RLL_PP' is not a parameter of the ardupilot family"):
        app.read(path, X500)
    path.write_text('ATC_RAT_PIT_SMAX,25\n')
    with pytest.raises(ValueError, match='ATC_RAT_PIT_SMAX = 25 is not modelled by the ardupilot family; it must be 0'):
        app.read(path, X500)
    path.write_text('ATC_RAT_RLL_P,0.9\n')
    with pytest.raises(ValueError, match='ATC_RAT_RLL_P must be >= 0.01 and <= 0.5, got 0.899999976'):
        app.read(path, X500)


def test_the_loop_margins_fall_with_the_gain_and_the_frame_tunes_yaw_loses_its_margin_on_this_vehicle():
    from dronetune_ros.scenarios import ScenarioSet
    params, scenario = load_config(CONFIG)
    nominal = ScenarioSet.nominal(params, scenario)
    base = margins.loop_margins(app.defaults(params), nominal, {'delay_steps': 2, 'motor_time_constant': 0.025})
    hot = margins.loop_margins(app.vector({'ATC_RAT_RLL_P': 0.4}, app.defaults(params)), nominal,
                               {'delay_steps': 2, 'motor_time_constant': 0.025})
    assert hot['roll']['rate']['phase_margin_deg'] < base['roll']['rate']['phase_margin_deg']
    assert hot['roll']['rate']['gain_margin_db'] < base['roll']['rate']['gain_margin_db']
    frame = margins.loop_margins(app.frame_tune(params), nominal, {'delay_steps': 2, 'motor_time_constant': 0.025})
    assert frame['yaw']['attitude']['phase_margin_deg'] < 0   # made for the real X500 V2's 3.4x thrust to weight
    lines = margins.describe(frame)
    assert len(lines) == 7 and lines[-1].startswith('  yaw attitude: gain margin')


def _cli(*args, timeout=300):
    return subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', *map(str, args)], capture_output=True, text=True,
                          timeout=patience(timeout))


def _experiment(tmp_path, optimiser=None, batch=None) -> Path:
    import yaml
    blocks = {'/**': {'ros__parameters': {'vehicle': 'x500', 'controller': 'ardupilot', 'rotor_model': True,
                                          'torque_input': 'body', 'dt': DT, 'duration': 2.0}},
              '/**/optimiser': {'ros__parameters': {'algorithm': 'aggregate_bbo', 'population_size': 6,
                                                    'iterations': 3, 'seed': 3, 'selection': 'weighted',
                                                    **(optimiser or {})}}}
    if batch:
        blocks.update({f'/**/{node}': {'ros__parameters': {'batch_size': batch}} for node in ('simulator', 'controller')})
    path = tmp_path / 'ardupilot.yaml'
    path.write_text(yaml.safe_dump(blocks))
    return path


def test_a_tuning_writes_the_parm_file_that_simulate_and_validate_fly_as_the_tuning_did(tmp_path):
    exp, out = _experiment(tmp_path), tmp_path / 'out'
    run = _cli('tune', '--params-file', exp, '--out', out, '--backend', 'inprocess')
    assert run.returncode == 0, run.stderr
    run_dir = out / 'aggregate_bbo_seed3'
    summary = json.loads((run_dir / 'summary.json').read_text())
    assert summary['controller'] == 'ardupilot' and summary['gains_file'] == 'best_gains.parm'
    assert f'(ArduPilot defaults {summary["reference_cost"]:.6g}); gains in {run_dir}/best_gains.parm' in run.stdout
    chosen = summary['selection']
    assert parm.read(run_dir / 'best_gains.parm') == {n: f32(v) for n, v in chosen['gains'].items()}
    assert 'yaw attitude: gain margin' in (run_dir / 'best_gains.parm').read_text()
    for gains in (run_dir / 'best_gains.parm', run_dir / 'best_gains.yaml'):
        flown = _cli('simulate', '--params-file', exp, '--gains', gains, '--json')
        assert json.loads(flown.stdout)['objectives'] == chosen['objectives'], flown.stderr
    run = _cli('validate', '--params-file', exp, '--gains', 'default', '--gains', 'frame', '--gains',
               run_dir / 'best_gains.parm', '--json')
    assert run.returncode == 0, run.stderr
    rows = json.loads(run.stdout)['results']
    assert [r['gains'] for r in rows] == ['default', 'frame', str(run_dir / 'best_gains.parm')]
    assert all(set(r['margins']) >= {'roll', 'pitch', 'yaw'} for r in rows)
    run = _cli('validate', '--params-file', exp, '--gains', 'conventional')
    assert run.returncode == 2 and "a gain set of the ardupilot family is 'default' or 'frame', NAME=VALUE pairs" in run.stderr
    run = _cli('simulate', '--params-file', exp, '--gains', 'ATC_RAT_RLL_P=0.9')
    assert run.returncode == 2 and 'ATC_RAT_RLL_P must be >= 0.01 and <= 0.5, got 0.9' in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1


def test_an_ardupilot_tuning_through_the_nodes_equals_the_one_in_process(tmp_path):
    exp = _experiment(tmp_path, {'tuned': ['ATC_RAT_RLL_P', 'ATC_RAT_PIT_D', 'ATC_ANG_YAW_P', 'PSC_ACCZ_I'],
                                 'min_phase_margin': 45.0, 'min_gain_margin': 6.0}, batch=4)   # floors too
    runs = {}
    for backend in ('ros', 'inprocess'):
        run = _cli('tune', '--params-file', exp, '--out', tmp_path / backend, '--backend', backend)
        assert run.returncode == 0, run.stderr
        runs[backend] = tmp_path / backend / 'aggregate_bbo_seed3'
    for name in ('evaluations.csv', 'front.csv', 'best_gains.parm'):
        assert (runs['ros'] / name).read_bytes() == (runs['inprocess'] / name).read_bytes(), name
    assert json.loads((runs['ros'] / 'summary.json').read_text())['evaluator']['backend'] == 'ros'


def test_the_ardupilot_controller_node_takes_arduipilots_parameters_by_name_within_its_ranges(tmp_path, processes,
                                                                                             probe):
    from rcl_interfaces.srv import GetParameters, SetParameters
    from rclpy.parameter import Parameter
    from support import start
    quadrotor = CONFIG.parent / 'quadrotor.yaml'
    start(processes, tmp_path, 'controller', [quadrotor, _experiment(tmp_path, batch=3)], '/ardupilot_node')
    p = probe('/ardupilot_node')
    set_ = p.node.create_client(SetParameters, 'controller/set_parameters')
    get = p.node.create_client(GetParameters, 'controller/get_parameters')
    answer = p.call(set_, SetParameters.Request(parameters=[Parameter('ATC_RAT_RLL_P', value=[0.12]).to_parameter_msg()]))
    assert answer.results[0].successful, answer.results[0].reason
    for name, values, words in (('ATC_RAT_RLL_P', [0.9], 'ATC_RAT_RLL_P[0] must be >= 0.01 and <= 0.5, got 0.9'),
                                ('ATC_ANG_YAW_P', [1.0, 2.0], 'ATC_ANG_YAW_P has 2 values; expected 1 (all drones) or 3'),
                                ('MC_ROLLRATE_P', [0.1], None)):   # PX4's names are not this controller's
        answer = p.call(set_, SetParameters.Request(parameters=[Parameter(name, value=values).to_parameter_msg()]))
        assert not answer.results[0].successful
        assert words is None or words in answer.results[0].reason, answer.results[0].reason
    got = p.call(get, GetParameters.Request(names=['ATC_RAT_RLL_P', 'MOT_THST_HOVER']))
    assert list(got.values[0].double_array_value) == [0.12]
    assert got.values[1].double_array_value[0] == f32(app.hover_throttle(X500))   # the x500's, as hover learning finds


@pytest.mark.parametrize('optimiser, named', [
    ({'tuned': ['ATC_RAT_RLL_P', 'MC_ROLLRATE_P']}, "tuned: 'MC_ROLLRATE_P' is not a parameter of the ardupilot family"),
    ({'tuned': ['MOT_SPIN_MIN']}, "tuned: MOT_SPIN_MIN is not tuned: it is the vehicle's motors'"),
    ({'tune_integral': True}, "tune_integral is the luukkonen law's; a tuning of the ardupilot family names its "
                              'integral gains in tuned (ATC_RAT_RLL_I, ...)'),
    ({'lower_bounds': [0.0] * 3}, 'lower_bounds must be 15 finite numbers (ATC_RAT_RLL_P, '),
])
def test_what_an_ardupilot_tuning_cannot_be_is_refused_in_one_line_before_it_starts(tmp_path, optimiser, named):
    run = _cli('tune', '--params-file', _experiment(tmp_path, optimiser), '--out', tmp_path / 'out', '--backend',
               'inprocess')
    assert run.returncode == 2 and named in run.stderr and len(run.stderr.strip().splitlines()) == 1, run.stderr
    assert not (tmp_path / 'out').exists()


def test_bench_stacks_tunes_holds_out_and_times_the_ardupilot_family_beside_its_frame_tune(tmp_path):
    import yaml
    tuning = _experiment(tmp_path)
    model = yaml.safe_load(tuning.read_text())['/**']['ros__parameters']
    tuning.write_text(yaml.safe_dump({'/**': {'ros__parameters': {**model, 'scenarios': {
        'seed': 1, 'n_scenarios': 2, 'wind_speed': [0.0, 2.0], 'measurement_delay': [2, 3]}}},
        '/**/optimiser': yaml.safe_load(tuning.read_text())['/**/optimiser']}))
    holdout = tmp_path / 'holdout.yaml'
    holdout.write_text(yaml.safe_dump({'/**': {'ros__parameters': {**model, 'scenarios': {
        'seed': 2, 'n_scenarios': 3, 'wind_speed': [0.0, 3.0], 'measurement_delay': [2, 4]}}}}))
    run = _cli('bench', 'stacks', '--json', '--families', 'ardupilot', '--ardupilot-params-file', tuning,
               '--ardupilot-holdout', holdout, '--out', tmp_path / 'out', '--repeats', '1')
    assert run.returncode == 0, run.stderr
    r = json.loads(run.stdout)
    a = r['ardupilot']
    assert r['px4'] is None and r['episodes_per_s_ratio_ardupilot'] == a['speed']['ratio'] > 0
    assert a['episodes'] == 3 and a['cost_ratio_default'] == a['cost_mean'] / a['default_cost_mean']
    assert a['cost_ratio_frame_tune'] == a['cost_mean'] / a['frame_tune_cost_mean']
    assert a['margin_conditions']['delay_steps'] == 4 and Path(a['params_file']).name == 'best_gains.parm'
    run = _cli('bench', 'stacks', '--families', 'ardupilot,px5')
    assert run.returncode == 2 and "--families must name some of px4, ardupilot, got 'ardupilot,px5'" in run.stderr


def test_a_stopped_ardupilot_tuning_with_margin_floors_resumes_to_the_uninterrupted_result(tmp_path):
    from dronetune_ros.tuning.settings import TuningSettings
    from dronetune_ros.tuning.tuning import Tuning

    def settings(out, **floors):
        exp = _experiment(tmp_path, {'iterations': 4, 'tuned': ['ATC_RAT_RLL_P', 'ATC_ANG_RLL_P'],
                                     'min_phase_margin': 45.0, 'min_gain_margin': 6.0, **floors})
        return TuningSettings.from_files([exp], output_dir=str(out))

    whole = Tuning(settings(tmp_path / 'whole')).run()
    penalised = whole.F - Tuning(settings(tmp_path / 'free', min_phase_margin=0.0, min_gain_margin=0.0)).problem.evaluate(
        whole.X)
    assert (penalised >= 0).all() and (penalised > 0).any()   # some candidates fell short of 45 deg or 6 dB
    stopped = Tuning(settings(tmp_path / 'stopped'))
    assert stopped.run(should_stop=lambda: stopped.generation >= 2) is None
    resumed = Tuning(settings(tmp_path / 'stopped'), resume=True)   # its check flies rows again, floors and all
    outcome = resumed.run()
    assert np.array_equal(outcome.X, whole.X) and np.array_equal(outcome.F, whole.F)
    with pytest.raises(ValueError, match='min_phase_margin'):
        Tuning(settings(tmp_path / 'stopped', min_phase_margin=50.0), resume=True)


def test_the_gains_on_a_vehicle_now_seed_a_tuning_from_its_parm_file(tmp_path):
    from dronetune_ros.tuning.settings import TuningSettings
    vehicle = tmp_path / 'vehicle.parm'
    vehicle.write_text('ATC_RAT_RLL_P,0.2\nATC_ANG_RLL_P,6.5\nSERVO1_FUNCTION,33\n')
    exp = _experiment(tmp_path, {'tuned': ['ATC_RAT_RLL_P', 'ATC_ANG_RLL_P'], 'initial_gains_file': str(vehicle)})
    s = TuningSettings.from_files([exp])
    assert s.initial_gains == (f32(0.135), f32(4.5)) and s.seeds == s.initial_gains + (f32(0.2), f32(6.5))
    assert s.fingerprint()['initial_gains_file_seed'] == [f32(0.2), f32(6.5)]
    vehicle.write_text('ATC_RAT_RLL_P,0.45\n')
    exp = _experiment(tmp_path, {'tuned': ['ATC_RAT_RLL_P'], 'initial_gains_file': str(vehicle),
                                 'upper_bounds': [0.3]})
    with pytest.raises(ValueError, match=r'ATC_RAT_RLL_P = 0.45 is outside the search box \[0.01, 0.3\]'):
        TuningSettings.from_files([exp])
    with pytest.raises(ValueError, match='initial_gains_file is a flight stack'):
        TuningSettings(initial_gains_file=str(vehicle))
