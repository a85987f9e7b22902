"""The quadrotor model against physics, the paper, an independent integrator and itself."""
import warnings
from dataclasses import replace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dronetune_ros.model import (CONVENTIONAL_GAINS, GAIN_UPPER, BatchController, BatchSimulator,
                                 QuadrotorParams, Scenario, ScenarioArrays, kernel, rollout)
from dronetune_ros.model.arrays import pack_params, reference_rows
from dronetune_ros.model.reference import MISSION, X

PAPER = QuadrotorParams()
#: Distinct inertias, so that a swapped Ixx/Iyy in a formula cannot hide behind the paper's Ixx = Iyy.
ASYMMETRIC = QuadrotorParams(inertia=(3.1e-3, 5.3e-3, 8.9e-3))


def random_gains(n, seed=0):
    return np.random.default_rng(seed).uniform(0.0, 1.0, (n, 8)) * GAIN_UPPER


def euler_to_body(eta):
    """W(eta): Euler angle rates -> body rates, omega = W eta_d."""
    phi, theta, _ = eta
    return np.array([[1.0, 0.0, -np.sin(theta)],
                     [0.0, np.cos(phi), np.cos(theta) * np.sin(phi)],
                     [0.0, -np.sin(phi), np.cos(theta) * np.cos(phi)]])


def jacobian(eta, inertia):
    """Luukkonen's J(eta) = W^T I W, built here independently of the kernel."""
    W = euler_to_body(eta)
    return W.T @ np.diag(inertia) @ W


def rotation(eta):
    """Body to inertial frame, Z-Y-X Euler angles."""
    phi, theta, psi = eta
    cx, sx, cy, sy, cz, sz = np.cos(phi), np.sin(phi), np.cos(theta), np.sin(theta), np.cos(psi), np.sin(psi)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def derivatives(state, command, params):
    return np.array(kernel.derivatives(np.asarray(state, float), np.asarray(command, float), pack_params(params),
                                       np.zeros(3)))


def random_states(n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        s = np.zeros(12)
        s[0:6] = rng.uniform(-2.0, 2.0, 6)
        s[6:9] = rng.uniform(-1.2, 1.2, 3)
        s[9:12] = rng.uniform(-4.0, 4.0, 3)
        yield s, np.array([rng.uniform(0.0, 10.0), *rng.uniform(-0.05, 0.05, 3)])


@pytest.mark.parametrize('params', [PAPER, ASYMMETRIC], ids=['paper', 'asymmetric'])
def test_angular_dynamics_are_the_euler_lagrange_equations(params):
    """J eta_dd + C eta_d = tau, with C eta_d = J_dot eta_d - 1/2 d/deta (eta_d^T J eta_d) by differences."""
    inertia, h = np.array(params.inertia), 1e-6
    for s, u in random_states(20, seed=1):
        eta, rate = s[6:9], s[9:12]
        j_dot = (jacobian(eta + h * rate, inertia) - jacobian(eta - h * rate, inertia)) / (2 * h)
        grad = np.array([(rate @ jacobian(eta + h * e, inertia) @ rate - rate @ jacobian(eta - h * e, inertia) @ rate)
                         / (2 * h) for e in np.eye(3)])
        coriolis = j_dot @ rate - 0.5 * grad
        accel = derivatives(s, u, params)[9:12]
        np.testing.assert_allclose(jacobian(eta, inertia) @ accel, u[1:] - coriolis, rtol=1e-7, atol=1e-11)


@pytest.mark.parametrize('params', [PAPER, ASYMMETRIC], ids=['paper', 'asymmetric'])
def test_body_torques_give_the_newton_euler_rigid_body(params):
    """torque_input: body. omega = W eta_d, I omega_d + omega x I omega = tau, and eta_dd = W^-1 (omega_d - W_d eta_d)
    (W_d by differences): the kernel's Euler-angle accelerations are the rigid body's."""
    body, inertia, h = replace(params, torque_input='body'), np.diag(params.inertia), 1e-6
    for s, u in random_states(20, seed=2):
        eta, rate = s[6:9], s[9:12]
        W = euler_to_body(eta)
        omega = W @ rate
        omega_dot = np.linalg.solve(inertia, u[1:] - np.cross(omega, inertia @ omega))
        w_dot = (euler_to_body(eta + h * rate) - euler_to_body(eta - h * rate)) / (2 * h)
        expected = np.linalg.solve(W, omega_dot - w_dot @ rate)
        d = derivatives(s, u, body)
        np.testing.assert_allclose(d[9:12], expected, rtol=1e-7, atol=1e-9)
        np.testing.assert_array_equal(d[:9], derivatives(s, u, params)[:9])   # the linear part is the same


def test_the_torque_conventions_agree_level_and_differ_tilted():
    """At a level attitude W = I and the two conventions are one; the paper's tilted start tells them apart."""
    level = Scenario(initial_attitude=(0.0, 0.0, 0.3), reference=(0.0, 0.0, 0.0, 0.0))
    body = QuadrotorParams(torque_input='body')
    np.testing.assert_array_equal(derivatives(np.zeros(12), [5.0, 0.01, -0.02, 0.03], body),
                                  derivatives(np.zeros(12), [5.0, 0.01, -0.02, 0.03], PAPER))
    np.testing.assert_allclose(rollout(CONVENTIONAL_GAINS, body, level).objectives,
                               rollout(CONVENTIONAL_GAINS, PAPER, level).objectives, rtol=1e-3)
    f_euler, f_body = rollout(CONVENTIONAL_GAINS).objectives[0], rollout(CONVENTIONAL_GAINS, body).objectives[0]
    change = np.abs(f_body / f_euler - 1.0)
    assert change[0] > 0.1 and change[2] > 0.1, change   # the scouting: 15-23 % on F_phi and F_psi


def test_linear_dynamics_are_rotated_thrust_gravity_and_drag():
    params = QuadrotorParams(drag=(0.1, 0.2, 0.3))
    for s, u in random_states(20, seed=2):
        d = derivatives(s, u, params)
        expected = rotation(s[6:9]) @ [0.0, 0.0, u[0] / params.mass] - [0.0, 0.0, params.gravity] \
            - np.array(params.drag) * s[3:6] / params.mass
        np.testing.assert_allclose(d[3:6], expected, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(d[0:3], s[3:6])
        np.testing.assert_array_equal(d[6:9], s[9:12])


def test_torque_free_rotation_conserves_kinetic_energy():
    P = pack_params(ASYMMETRIC)
    s = np.array([0, 0, 0, 0, 0, 0, 0.2, -0.3, 0.5, 1.0, -0.7, 0.8])
    inertia = np.array(ASYMMETRIC.inertia)
    energy = lambda x: 0.5 * x[9:12] @ jacobian(x[6:9], inertia) @ x[9:12]  # noqa: E731
    e0, u, still = energy(s), (0.0,) * 4, (0.0,) * 3
    worst = 0.0
    for _ in range(1000):
        s = np.array(kernel.plant_step(tuple(s), u, P, still, 1e-3, 1, u)[0])
        worst = max(worst, abs(energy(s) - e0))
    assert abs(s[7]) < 1.2  # the check stays away from the 1/cos theta singularity
    assert np.abs(s[9:12] - [1.0, -0.7, 0.8]).max() > 0.1  # the rates did change: coupling is exercised
    assert worst <= 1e-9 * e0


def test_free_fall_reaches_the_drag_terminal_velocity():
    scenario = Scenario(duration=40.0, initial_position=(0, 0, 0), initial_attitude=(0, 0, 0), max_distance=1e4)
    sim = BatchSimulator(PAPER, scenario, 1)
    m, g, az = PAPER.mass, PAPER.gravity, PAPER.drag[2]
    worst = 0.0
    while not sim.done:
        sim.step(np.zeros((1, 4)))
        exact = -(m * g / az) * (1.0 - np.exp(-az * sim.time / m))
        worst = max(worst, abs(sim.states[0, 5] - exact))
    assert worst < 1e-9
    assert sim.states[0, 5] == pytest.approx(-m * g / az, rel=1e-8)
    np.testing.assert_array_equal(sim.states[0, [0, 1, 3, 4, 6, 7, 8, 9, 10, 11]], 0.0)


def test_hover_thrust_at_level_attitude_keeps_altitude():
    sim = BatchSimulator(PAPER, Scenario(initial_attitude=(0, 0, 0.3)), 1)
    hover = np.array([[PAPER.mass * PAPER.gravity, 0, 0, 0]])
    while not sim.done:
        sim.step(hover)
        assert abs(sim.states[0, 2] + 1.0) <= 1e-12


def test_conventional_gains_cost_matches_the_paper():
    result = rollout(CONVENTIONAL_GAINS)
    assert not result.diverged[0]
    assert result.cost[0] == pytest.approx(0.3911, rel=0.015)
    assert result.cost[0] == pytest.approx(result.objectives[0].sum(), rel=1e-15)


@pytest.mark.parametrize('gains,substeps', [(CONVENTIONAL_GAINS, 1), (GAIN_UPPER, 2)],
                         ids=['conventional', 'upper-bounds-2-substeps'])
def test_rk4_agrees_with_dop853_under_the_same_held_commands(gains, substeps):
    """Upper-bound gains need 2 substeps: at 1 substep the deviation is 2.6e-6 (conventional: 5.3e-7)."""
    scenario = Scenario(substeps=substeps)
    tr = rollout(gains, scenario=scenario, traces=True).traces
    P = pack_params(PAPER)
    x = tr.states[0, 0]
    worst = 0.0
    for k in range(scenario.steps):
        sol = solve_ivp(lambda t, y, u: np.array(kernel.derivatives(y, u, P, np.zeros(3))), (0.0, scenario.dt), x,
                        method='DOP853', rtol=1e-10, atol=1e-12, args=(tr.commands[0, k],))
        x = sol.y[:, -1]
        worst = max(worst, np.abs(x - tr.states[0, k + 1]).max())
    assert worst <= 1e-6


def test_hover_at_the_reference_stays_put():
    scenario = Scenario(initial_position=(0.3, -0.2, 2.0), initial_attitude=(0, 0, 0.4), reference=(0, 0, 0.4, 2.0))
    result = rollout(random_gains(5), scenario=scenario, ki=[0.5, 0.5, 0.5, 0.5], traces=True)
    assert np.abs(result.traces.states - scenario.initial_state()).max() <= 1e-12
    assert np.abs(result.objectives).max() <= 1e-12


def test_a_batch_gives_bitwise_the_single_drone_rollouts():
    gains = random_gains(24, seed=3)
    batch = rollout(gains, traces=True)
    assert batch.diverged.any() and not batch.diverged.all()
    for i, g in enumerate(gains):
        single = rollout(g, traces=True)
        np.testing.assert_array_equal(single.objectives[0], batch.objectives[i])
        np.testing.assert_array_equal(single.divergence_time[0], batch.divergence_time[i])
        np.testing.assert_array_equal(single.traces.states[0], batch.traces.states[i])
        np.testing.assert_array_equal(single.traces.commands[0], batch.traces.commands[i])


@pytest.mark.parametrize('params,scenario,ki', [
    (PAPER, Scenario(), None),
    (PAPER, Scenario(), [0.3, 0.2, 0.1, 0.4]),
    (QuadrotorParams(rotor_model=True), Scenario(), [0.3, 0.2, 0.1, 0.4]),
    (ASYMMETRIC, Scenario(substeps=3, reference=(0.1, -0.1, 0.2, 0.5)), None),
    (QuadrotorParams(rotor_model=True, torque_input='body'), Scenario(), [0.3, 0.2, 0.1, 0.4]),
], ids=['pd', 'pid', 'pid-rotors', 'substeps', 'body-torques'])
def test_fused_rollout_equals_stepwise_simulator_and_controller_bitwise(params, scenario, ki):
    gains = np.vstack([random_gains(15, seed=4), np.zeros(8)])  # zero gains drift away: a diverged drone
    fused = rollout(gains, params, scenario, ki=ki, traces=True)
    assert fused.diverged.any()
    assert_lockstep_equals_fused(BatchSimulator(params, scenario, len(gains)),
                                 BatchController(params, scenario, gains, ki=ki), fused)


PLAIN_SETS = {
    'paper': None,
    'drawn': {'seed': 2, 'n_scenarios': 8, 'profiles': ['hover', 'altitude_step', 'yaw_step', 'roll_doublet'],
              'initial_attitude': [-0.5, 0.5], 'initial_altitude': [-1.0, 1.0], 'initial_rate': [-0.3, 0.3],
              'step_time': [1.0, 3.0], 'ramp_time': [0.0, 0.5], 'mass': [0.8, 1.2], 'inertia': [0.7, 1.3],
              'drag': [0.5, 1.5]},
}


@pytest.mark.parametrize('params', [PAPER, replace(ASYMMETRIC, torque_input='body')], ids=['paper', 'body'])
@pytest.mark.parametrize('ki', [None, [0.3, 0.2, 0.1, 0.4]], ids=['pd', 'pid'])
@pytest.mark.parametrize('set_name', PLAIN_SETS)
def test_the_plain_kernel_gives_the_full_kernel_s_numbers_bitwise(monkeypatch, params, ki, set_name):
    from dronetune_ros.scenarios import ScenarioSet
    spec = PLAIN_SETS[set_name]
    arrays = ScenarioSet(spec, params).arrays() if spec else ScenarioArrays.nominal(params, Scenario())
    assert arrays.plain
    gains = np.vstack([random_gains(200, seed=6), np.zeros(8), CONVENTIONAL_GAINS])
    plain = rollout(gains, ki=ki, scenarios=arrays)
    monkeypatch.setattr(kernel, 'plain_rollout_kernel', kernel.rollout_kernel)
    full = rollout(gains, ki=ki, scenarios=arrays)
    assert plain.diverged.any() and not plain.diverged.all()
    for field in ('objectives', 'cost', 'divergence_time', 'saturation'):
        np.testing.assert_array_equal(getattr(plain, field), getattr(full, field), err_msg=field)
    np.testing.assert_array_equal(plain.metrics[:, 0], full.metrics[:, 0])


@pytest.mark.parametrize('case,plain', [
    ({}, True), ({'ki': [0.1, 0.1, 0.1, 0.1]}, True), ({'traces': True}, False), ({'kinds': ('iae', 'ise')}, False),
    ({'integral_limit': [1.0, 1.0, 1.0, 1.0], 'ki': [0.1, 0.1, 0.1, 0.1]}, False),
    ({'params': QuadrotorParams(rotor_model=True)}, False), ({'set': {'n_scenarios': 2, 'wind_speed': 1.0}}, False),
    ({'set': {'n_scenarios': 2, 'noise_rate': 0.01}}, False), ({'set': {'n_scenarios': 2, 'actuation_delay': 1}}, False),
    ({'mission': True}, False), ({'set': {'n_scenarios': 2, 'mass': 1.1}}, True)],
    ids=['pd', 'pid', 'traces', 'kinds', 'windup', 'rotors', 'wind', 'noise', 'delay', 'mission', 'mass'])
def test_a_batch_flies_the_plain_kernel_exactly_when_it_has_nothing_the_plain_kernel_drops(monkeypatch, case, plain):
    from dronetune_ros.scenarios import ScenarioSet
    flown = []
    for name in ('rollout_kernel', 'plain_rollout_kernel'):
        monkeypatch.setattr(kernel, name, lambda *a, _f=getattr(kernel, name), _n=name: flown.append(_n) or _f(*a))
    case = dict(case)
    spec, params = case.pop('set', None), case.pop('params', PAPER)
    arrays = ScenarioSet(spec, params).arrays() if spec else ScenarioArrays.nominal(params, Scenario())
    if case.pop('mission', False):   # the references of a mission (the flight-stack families fly them)
        references = arrays.references.copy()
        references[..., MISSION] = 1.0
        arrays = replace(arrays, references=references)
    rollout(CONVENTIONAL_GAINS, scenarios=arrays, **case)
    assert flown == ['plain_rollout_kernel' if plain else 'rollout_kernel']


def assert_lockstep_equals_fused(sim, ctl, fused):
    """Step ``sim`` with ``ctl`` as the nodes do; commands, states, rotor speeds and results equal ``fused``."""
    k = 0
    while not sim.done:
        alive = ~np.isnan(fused.traces.commands[:, k, 0])
        u = ctl.compute(sim.measurements, sim.references)
        np.testing.assert_array_equal(u[alive], fused.traces.commands[alive, k])
        sim.step(u)
        np.testing.assert_array_equal(sim.states[alive], fused.traces.states[alive, k + 1])
        if sim.params.rotor_model:
            np.testing.assert_array_equal(sim.rotor_speeds[alive], fused.traces.rotor_speeds[alive, k])
        k += 1
    stepwise = sim.result()
    for field in ('objectives', 'metrics', 'saturation', 'diverged', 'divergence_time'):
        np.testing.assert_array_equal(getattr(stepwise, field), getattr(fused, field), err_msg=field)


def test_divergence_is_flagged_finite_worse_than_stable_and_ranked_by_survival():
    gains = np.vstack([random_gains(300, seed=5), CONVENTIONAL_GAINS, np.zeros(8), np.full(8, 1e200)])
    tilt = Scenario(reference=(0.5, 0.0, 0.0, 0.0))  # undamped roll about 0.5 rad overshoots the tilt limit
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        result = rollout(gains, traces=True)
        tilted = rollout([6.0, 0.0, 6.0, 1.75, 6.0, 1.75, 1.5, 2.5], scenario=tilt, traces=True)
    assert tilted.diverged[0] and np.isfinite(tilted.objectives).all()
    k = int(round(tilted.divergence_time[0] / tilt.dt))
    assert abs(tilted.traces.states[0, k, 6]) >= tilt.max_tilt
    assert np.isnan(tilted.traces.states[0, k + 1:]).all() and np.isnan(tilted.traces.commands[0, k:]).all()

    div = result.diverged
    assert div[-2] and div[-1] and not div[-3]  # zero gains drift away; absurd gains go non-finite
    assert result.divergence_time[-1] == pytest.approx(0.01)
    assert 20 < div.sum() < 200
    assert np.isfinite(result.objectives).all() and np.isfinite(result.cost).all()
    assert np.isnan(result.divergence_time[~div]).all()
    assert (result.objectives[div].min(axis=0) > result.objectives[~div].max(axis=0)).all()
    order = np.argsort(result.divergence_time[div])
    t, f = result.divergence_time[div][order], result.objectives[div][order]
    later = np.diff(t) > 0
    assert later.sum() > 10
    assert (np.diff(f, axis=0)[later] < 0).all()  # surviving longer is strictly better in every objective


def rotor_map(u, P):
    """(thrust and torques produced, rotor speeds, clipped) of the command u through the mixer and limits."""
    w2, clipped = kernel.mix(tuple(u), P)
    return np.array(kernel.forces(w2, P[9], P[10], P[8])), np.sqrt(w2), clipped


def test_rotor_map_round_trips_unsaturated_commands_and_clips_to_the_limits():
    params = QuadrotorParams(rotor_model=True, rotor_speed_min=100.0, rotor_speed_max=900.0)
    P = pack_params(params)
    for u in np.random.default_rng(6).uniform([3.0, -0.02, -0.02, -0.01], [6.0, 0.02, 0.02, 0.01], (50, 4)):
        applied, w, clipped = rotor_map(u, P)
        assert ((w > 100.0) & (w < 900.0)).all() and not clipped
        np.testing.assert_allclose(applied, u, rtol=1e-12, atol=1e-15)
    k = params.thrust_coefficient
    applied, w, clipped = rotor_map([100.0, 0, 0, 0], P)
    np.testing.assert_allclose(w, 900.0, rtol=1e-15)
    assert clipped and applied[0] == pytest.approx(4 * k * 900.0 ** 2, rel=1e-15)
    applied, w, clipped = rotor_map([-1.0, 0, 0, 0], P)
    np.testing.assert_allclose(w, 100.0, rtol=1e-15)


def test_rollout_with_rotor_model_traces_rotor_speeds_within_limits():
    plain = rollout(CONVENTIONAL_GAINS, traces=True)
    assert plain.traces.rotor_speeds is None
    unsaturated = rollout(CONVENTIONAL_GAINS, QuadrotorParams(rotor_model=True), traces=True)
    assert unsaturated.traces.rotor_speeds.max() < QuadrotorParams().rotor_speed_max
    assert unsaturated.cost[0] == pytest.approx(plain.cost[0], rel=1e-9)

    params = QuadrotorParams(rotor_model=True, rotor_speed_max=850.0)
    result = rollout(np.vstack([CONVENTIONAL_GAINS, random_gains(20, seed=7)]), params, traces=True)
    w = result.traces.rotor_speeds
    assert w.shape == (21, 1000, 4)
    live = w[~np.isnan(w)]
    assert live.min() >= 0.0 and live.max() <= 850.0
    assert (w[0] == 850.0).any()  # the conventional gains' first thrust demand saturates
    assert not result.diverged[0] and result.cost[0] > 1.05 * plain.cost[0]


def test_integral_term_removes_the_altitude_offset_of_a_mass_mismatch():
    """A controller that believes m = 0.4 kg under-thrusts the 0.468 kg drone; PD settles below the reference."""
    plant, believed = PAPER, QuadrotorParams(mass=0.4)
    scenario = Scenario(duration=30.0, initial_position=(0, 0, 0), initial_attitude=(0, 0, 0))
    final, f_z = {}, {}
    for ki_z in (0.0, 1.0):
        sim = BatchSimulator(plant, scenario, 1)
        ctl = BatchController(believed, scenario, CONVENTIONAL_GAINS, ki=[0, 0, 0, ki_z])
        while not sim.done:
            sim.step(ctl.compute(sim.states))
        final[ki_z], f_z[ki_z] = sim.states[0, 2], sim.result().objectives[0, 3]
    kp_z = CONVENTIONAL_GAINS[6]
    assert final[0.0] == pytest.approx(-plant.gravity * (plant.mass / believed.mass - 1) / kp_z, abs=1e-3)
    assert abs(final[1.0]) < 0.01
    assert f_z[1.0] < 0.2 * f_z[0.0]


def test_traces_have_the_documented_shapes():
    result = rollout(random_gains(3), traces=True)
    tr = result.traces
    assert result.objectives.shape == (3, 4) and result.cost.shape == (3,) and result.diverged.shape == (3,)
    assert tr.time.shape == (1001,) and tr.time[-1] == pytest.approx(10.0)
    assert tr.states.shape == (3, 1001, 12) and tr.commands.shape == (3, 1000, 4)
    np.testing.assert_array_equal(tr.states[:, 0], np.broadcast_to(Scenario().initial_state(), (3, 12)))
    assert rollout(random_gains(3)).traces is None


def disturbed_arrays(n=6, seed=8, max_delay=2):
    """Hand-made scenarios with wind, noise and bias, delays, uncertain plants, rotor limits and motor lag."""
    rng = np.random.default_rng(seed)
    nominal = QuadrotorParams(rotor_model=True, rotor_speed_min=80.0, rotor_speed_max=880.0)
    scenario = Scenario(duration=3.0, substeps=2)
    steps = scenario.steps
    plant = np.array([pack_params(QuadrotorParams(
        mass=nominal.mass * rng.uniform(0.8, 1.2), inertia=tuple(np.array(nominal.inertia) * rng.uniform(0.7, 1.3, 3)),
        drag=tuple(np.array(nominal.drag) * rng.uniform(0.5, 1.5, 3)), rotor_model=True,
        thrust_coefficient=nominal.thrust_coefficient * rng.uniform(0.9, 1.1), rotor_speed_min=80.0,
        rotor_speed_max=880.0), nominal, motor_time_constant=[0.0, 0.02][j % 2], substep=scenario.dt / 2,
        torque_priority=j % 3 == 0) for j in range(n)])
    x0 = np.tile(scenario.initial_state(), (n, 1))
    x0[:, 6:9] = rng.uniform(-0.5, 0.5, (n, 3))
    refs = np.tile(np.array(scenario.reference), (n, steps + 1, 1))
    refs[:, 100:, 3] += rng.uniform(-1, 1, (n, 1))      # altitude steps at 1 s
    refs[:, 150:, 2] += rng.uniform(-0.5, 0.5, (n, 1))   # yaw steps at 1.5 s
    refs[0, 50:, 0] = 1.35                               # a roll step to the brink of max_tilt: some diverge
    wind = rng.normal(0.0, 2.0, (n, steps, 3)).cumsum(axis=1) * 0.05 + rng.uniform(-3, 3, (n, 1, 3))
    noise = rng.normal(0.0, 1.0, (n, steps, 8)) * [0.01, 0.01, 0.01, 0.05, 0.05, 0.05, 0.1, 0.1] + \
        rng.uniform(-0.01, 0.01, (n, 1, 8))
    delays = np.column_stack([np.arange(n) % (max_delay + 1), (np.arange(n) // 2) % 2])
    return ScenarioArrays(nominal, scenario, x0, refs, plant, wind, noise, delays)


def test_fused_rollout_equals_stepwise_pair_bitwise_with_every_disturbance():
    """Wind, noise with bias, measurement and actuation delays, uncertain plants, limits, lag, PID with anti-windup."""
    arrays = disturbed_arrays()
    gains = np.vstack([random_gains(5, seed=9), CONVENTIONAL_GAINS])
    ki, limit = np.random.default_rng(10).uniform(0.0, 2.0, (len(gains), 4)), [0.5, 0.5, 0.5, 2.0]
    fused = rollout(gains, ki=ki, integral_limit=limit, traces=True, scenarios=arrays, kinds='all')
    assert fused.objectives.shape == (len(gains) * len(arrays), 4)
    assert fused.diverged.any() and not fused.diverged.all()
    assert (fused.saturation > 0).any() and np.isfinite(fused.metrics).all()
    assert_lockstep_equals_fused(
        BatchSimulator(None, None, len(gains), scenarios=arrays, kinds='all'),
        BatchController(arrays.params, arrays.scenario, gains, ki=ki, integral_limit=limit, repeat=len(arrays)), fused)


def one_scenario(params=PAPER, scenario=None, **changes):
    """The nominal arrays of (params, scenario) with some per-scenario arrays replaced."""
    base = ScenarioArrays.nominal(params, scenario or Scenario())
    return replace(base, **{k: np.asarray(v, dtype=float)[None] if k != 'delays' else np.asarray([v])
                            for k, v in changes.items()})


def test_every_objective_kind_matches_its_definition_on_the_traces():
    scenario = Scenario(duration=6.0)
    steps, dt = scenario.steps, scenario.dt
    refs = np.zeros((steps + 1, 4))
    refs[200:, 3] = 1.0    # altitude step at 2 s
    refs[300:, 2] = 0.5    # yaw step at 3 s
    arrays = one_scenario(scenario=scenario, references=refs)
    gains = np.vstack([CONVENTIONAL_GAINS, [8.0, 1.0, 8.0, 1.0, 8.0, 1.0, 3.0, 1.0]])
    r = rollout(gains, scenarios=arrays, traces=True, kinds='all')
    assert not r.diverged.any()
    t = np.arange(steps + 1)
    for i in range(len(gains)):
        e = r.traces.states[i][:, [6, 7, 8, 2]] - refs
        a = np.abs(e)
        np.testing.assert_allclose(r.kind('iae')[i], 0.5 * (a[:-1] + a[1:]).sum(0) / steps, rtol=1e-12)
        np.testing.assert_allclose(r.kind('itae')[i], (t[:-1, None] * a[:-1] + t[1:, None] * a[1:]).sum(0) / steps ** 2,
                                   rtol=1e-12)
        np.testing.assert_allclose(r.kind('ise')[i], 0.5 * (a[:-1] ** 2 + a[1:] ** 2).sum(0) / steps, rtol=1e-12)
        band = np.array(arrays.band)
        for ax, changes in enumerate([[0], [0], [0, 300], [0, 200]]):
            over, settle = 0.0, 0.0
            for n, start in enumerate(changes):
                end = changes[n + 1] if n + 1 < len(changes) else steps + 1
                seg = e[start:end, ax]
                over = max(over, (-np.sign(seg[0]) * seg).max(initial=0.0))
                out = np.flatnonzero(np.abs(seg) > band[ax])
                settle += 0.0 if not out.size else min(out[-1] + 1, end - start - (end == steps + 1)) * dt
            assert r.kind('overshoot')[i, ax] == pytest.approx(over, rel=1e-12, abs=1e-15)
            assert r.kind('settling_time')[i, ax] == pytest.approx(settle, rel=1e-9)
        u = r.traces.commands[i]
        hover = PAPER.mass * PAPER.gravity
        w2 = PAPER.rotor_speed_max ** 2
        scale = [PAPER.arm_length * PAPER.thrust_coefficient * w2] * 2 + [2 * PAPER.torque_coefficient * w2, hover]
        demand = np.abs(u[:, [1, 2, 3, 0]] - [0.0, 0.0, 0.0, hover]) / scale
        np.testing.assert_allclose(r.kind('control_effort')[i], np.minimum(demand, 1.0).mean(0), rtol=1e-12)
        np.testing.assert_array_equal(r.kind('rotor_saturation')[i], 0.0)  # no rotor model, no limits
    assert r.kind('overshoot')[1, 3] > 0.01 and r.kind('settling_time')[0, 3] > 1.0


def test_diverged_drones_get_every_kind_s_penalty_and_unwanted_kinds_are_not_computed():
    r = rollout(np.vstack([CONVENTIONAL_GAINS, np.full(8, 1e200)]), kinds='all')
    frac = 2.0 - r.divergence_time[1] / Scenario().duration
    L = np.array([1.4, 1.4, 2 * np.pi, 50.0])
    np.testing.assert_allclose(r.kind('iae')[1], L * frac)
    np.testing.assert_allclose(r.kind('ise')[1], L ** 2 * frac)
    np.testing.assert_allclose(r.kind('settling_time')[1], 10.0 * frac)
    np.testing.assert_allclose(r.kind('rotor_saturation')[1], frac)
    assert (r.metrics[1] > r.metrics[0]).all()
    only = rollout(CONVENTIONAL_GAINS, kinds=('ise',))
    assert np.isnan(only.kind('itae')).all() and np.isfinite(only.kind('ise')).all()
    assert np.isnan(rollout(CONVENTIONAL_GAINS).kind('ise')).all()   # by default IAE alone, as a tuning needs
    np.testing.assert_array_equal(only.kind('ise'), r.kind('ise')[:1])
    np.testing.assert_array_equal(only.objectives, r.objectives[:1])  # IAE always comes along


def test_measurements_are_the_delayed_state_plus_noise():
    noise = np.random.default_rng(11).normal(0.0, 0.01, (Scenario().steps, 8))
    arrays = one_scenario(noise=noise, delays=[3, 0])
    sim, ctl = BatchSimulator(None, None, 1, scenarios=arrays), BatchController(PAPER, Scenario(), CONVENTIONAL_GAINS)
    states = [sim.states.copy()]
    channels = [6, 7, 8, 9, 10, 11, 2, 5]
    while not sim.done:
        k = sim.step_index
        seen = states[max(k - 3, 0)][0]
        np.testing.assert_array_equal(sim.measurements[0, channels], seen[channels] + noise[k])
        np.testing.assert_array_equal(sim.measurements[0, [0, 1, 3, 4]], seen[[0, 1, 3, 4]])
        sim.step(ctl.compute(sim.measurements, sim.references))
        states.append(sim.states.copy())


def test_actuation_delay_holds_the_hover_command_until_the_first_one_arrives():
    arrays = one_scenario(scenario=Scenario(initial_attitude=(0, 0, 0), duration=1.0), delays=[0, 4])
    sim = BatchSimulator(None, None, 1, scenarios=arrays)
    climb = np.array([[2.0 * PAPER.mass * PAPER.gravity, 0.0, 0.0, 0.0]])
    heights = []
    while not sim.done:
        sim.step(climb)
        heights.append(sim.states[0, 2])
    np.testing.assert_array_equal(heights[:4], -1.0)  # four steps of the hover command
    assert heights[4] > -1.0 and heights[-1] > heights[5]


def test_motor_speeds_follow_their_command_as_a_first_order_lag():
    params = QuadrotorParams(rotor_model=True, rotor_speed_max=900.0)
    scenario = Scenario(initial_attitude=(0, 0, 0), duration=0.5, substeps=3)
    tau = 0.02
    plant = pack_params(params, params, motor_time_constant=tau, substep=scenario.dt / 3)
    sim = BatchSimulator(None, None, 1, scenarios=one_scenario(params, scenario, plant=plant))
    k, b = params.thrust_coefficient, params.torque_coefficient
    w_hover = np.sqrt(params.mass * params.gravity / (4 * k))
    np.testing.assert_allclose(sim.rotor_speeds[0], w_hover, rtol=1e-15)
    thrust = 1.3 * params.mass * params.gravity
    target = np.sqrt(thrust / (4 * k))
    for step in range(1, 21):
        sim.step(np.array([[thrust, 0.0, 0.0, 0.0]]))
        expected = target + (w_hover - target) * np.exp(-step * scenario.dt / tau)
        np.testing.assert_allclose(sim.rotor_speeds[0], expected, rtol=1e-12)
    assert b > 0


def test_a_drone_drifts_with_a_steady_wind():
    scenario = Scenario(initial_attitude=(0, 0, 0), duration=20.0, max_distance=1e3)
    wind = np.tile([3.0, -1.0, 0.0], (scenario.steps, 1))
    r = rollout(CONVENTIONAL_GAINS, scenarios=one_scenario(scenario=scenario, wind=wind), traces=True)
    np.testing.assert_allclose(r.traces.states[0, -1, 3:5], [3.0, -1.0], rtol=1e-3)  # carried at the wind's speed
    assert abs(r.traces.states[0, -1, 2]) < 1e-3 and r.kind('iae')[0, 0] < 1e-12


def test_the_integral_clamp_bounds_the_integrators_and_tames_the_windup():
    """Tight rotor limits saturate a 3 m climb; a clamped integrator overshoots less than a free one."""
    params = QuadrotorParams(rotor_model=True, rotor_speed_max=660.0)  # thrust / weight 1.13
    scenario = Scenario(initial_position=(0, 0, -3.0), initial_attitude=(0, 0, 0), duration=15.0)
    gains, ki, limit = CONVENTIONAL_GAINS, [0.0, 0.0, 0.0, 2.0], [1.0, 1.0, 1.0, 1.0]
    free = {}
    for clamp in (None, limit):
        sim = BatchSimulator(params, scenario, 1, kinds='all')
        ctl = BatchController(params, scenario, gains, ki=ki, integral_limit=clamp)
        worst = 0.0
        while not sim.done:
            sim.step(ctl.compute(sim.measurements, sim.references))
            worst = max(worst, abs(ctl.integ[0, 3]))
        free[clamp is None] = sim.result()
        if clamp is not None:
            assert worst == pytest.approx(limit[3] / ki[3])
    assert free[True].saturation[0] > 0.2 > free[False].saturation[0]
    cut = free[True].kind('rotor_saturation')[0]
    assert cut[3] == free[True].saturation[0] and (cut[:3] <= cut[3]).all()  # the thrust is what gets cut
    assert free[False].kind('overshoot')[0, 3] < 0.2 * free[True].kind('overshoot')[0, 3]
    assert free[False].objectives[0, 3] < 0.5 * free[True].objectives[0, 3]


def test_a_non_finite_measurement_never_enters_the_controller_state():
    ctl = BatchController(PAPER, Scenario(), np.tile(CONVENTIONAL_GAINS, (3, 1)), ki=[0.5, 0.5, 0.5, 0.5])
    states = np.tile(Scenario().initial_state(), (3, 1))
    first = ctl.compute(states)
    integ = ctl.integ.copy()
    bad = states.copy()
    bad[1, 6], bad[2, 2] = np.nan, np.inf
    second = ctl.compute(bad)
    np.testing.assert_array_equal(second[1:], first[1:])            # the last command, held
    np.testing.assert_array_equal(ctl.integ[1:], integ[1:])          # integrators untouched
    assert np.isfinite(ctl.integ).all() and (ctl.integ[0] != integ[0]).any()
    np.testing.assert_array_equal(BatchController(PAPER, Scenario(), CONVENTIONAL_GAINS).compute(bad[1:2]), 0.0)
    references = reference_rows(np.tile(Scenario().reference, (3, 1)))
    references[2, X] = -np.inf                                        # a column the law does not read, garbled
    third = ctl.compute(states, references)
    np.testing.assert_array_equal(third[2], second[2])
    assert (third[:2] != second[:2]).any()


def test_a_torque_priority_mixer_keeps_the_torques_and_gives_up_thrust():
    params = QuadrotorParams(rotor_model=True, rotor_speed_min=100.0, rotor_speed_max=800.0)
    clip, keep = pack_params(params), pack_params(params, torque_priority=True)
    k, w2 = params.thrust_coefficient, 800.0 ** 2
    u = [2.0 * 4 * k * w2, 0.02, -0.03, 0.004]        # twice the thrust the rotors have, moderate torques
    clipped, _, cut = rotor_map(u, clip)
    kept, speeds, changed = rotor_map(u, keep)
    assert cut and changed and speeds.max() == pytest.approx(800.0)
    np.testing.assert_allclose(kept[1:], u[1:], rtol=1e-12)                  # every torque as asked
    assert kept[0] < u[0] and abs(clipped[1] - u[1]) > 0.5 * abs(u[1])       # clipping loses the roll torque
    huge = [4 * k * w2 / 2, 10.0, 0.0, 0.0]                                 # more roll than two rotors give
    kept, speeds, _ = rotor_map(huge, keep)
    assert speeds.min() == pytest.approx(100.0) and speeds.max() == pytest.approx(800.0)
    assert 0 < kept[1] < 10.0  # the roll torque scaled to the whole range, the collective then has one value
    assert kept[0] == pytest.approx(2 * k * (100.0 ** 2 + w2), rel=1e-12)
    calm = [0.9 * 4 * k * w2, 0.001, 0.0, 0.0]
    np.testing.assert_array_equal(rotor_map(calm, keep)[0], rotor_map(calm, clip)[0])
    assert not rotor_map(calm, keep)[2]


def test_conditional_integration_holds_an_integrator_while_its_axis_moves():
    """The paper's recovery with a z integrator: gated, it stays still while the drone climbs, and overshoots less."""
    gains, ki = CONVENTIONAL_GAINS, [0.0, 0.0, 0.0, 1.5]
    runs = {}
    for gate in (None, [0.5, 0.5, 0.5, 0.2]):
        sim = BatchSimulator(PAPER, Scenario(), 1, kinds=('overshoot',))
        ctl = BatchController(PAPER, Scenario(), gains, ki, integral_gate=gate)
        held = True
        while not sim.done:
            before = ctl.integ[0, 3]
            m = sim.measurements.copy()
            sim.step(ctl.compute(m, sim.references))
            if gate is not None and abs(m[0, 5]) > gate[3]:
                held &= ctl.integ[0, 3] == before
            elif gate is not None:
                assert ctl.integ[0, 3] == before + (0.0 - m[0, 2]) * 0.01
        assert held
        runs[gate is None] = sim.result()
    assert runs[False].kind('overshoot')[0, 3] < 0.5 * runs[True].kind('overshoot')[0, 3]
    gated = rollout(gains, ki=ki, integral_gate=[0.5, 0.5, 0.5, 0.2], kinds=('overshoot',))
    np.testing.assert_array_equal(gated.objectives, runs[False].objectives)
    with pytest.raises(ValueError, match='integral_gate must be 4 numbers > 0'):
        rollout(gains, ki=ki, integral_gate=[0.5, 0.5, 0.0, 0.2])


@pytest.mark.parametrize('args, status, said', [
    (['--controllers', 'luukkonen,se3', '--jobs', '2'], 0, 'kernels compiled or loaded in'),
    (['--controllers', 'luukkonen', '--jobs', '0'], 2, "warm: error: --jobs 0: must be an integer >= 1"),
    (['--controllers', 'luukkonen,pid'], 2, "warm: error: --controllers 'luukkonen,pid': each must be one of"),
])
def test_warm_compiles_each_family_in_a_process_of_its_own_and_refuses_bad_arguments(args, status, said):
    import subprocess
    import sys
    run = subprocess.run([sys.executable, '-m', 'dronetune_ros.model.warm', *args], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == status and said in run.stderr, run.stderr
    assert len(run.stderr.strip().splitlines()) == 1, run.stderr
