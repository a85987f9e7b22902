"""Missions: the trajectories against their closed forms, mission scenario sets and their one-line refusals, the
mission objectives against the traces, and PX4's position controller (fused == stepwise, its limits)."""
import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from dronetune_ros.missions import trajectories as tr
from dronetune_ros.model import QuadrotorParams, Scenario
from dronetune_ros.model.params import with_vehicle
from dronetune_ros.model.reference import MISSION, NR, PSI, TX, TY, VX, X, Z
from dronetune_ros.scenarios import ScenarioSet

T = np.linspace(0.0, 20.0, 5001)
X500 = replace(with_vehicle(QuadrotorParams(), 'x500'), rotor_model=True, torque_input='body')
BASE = Scenario(dt=0.004, duration=8.0, controller='px4', max_distance=100.0, initial_attitude=(0.0, 0.0, 0.0),
                initial_position=(0.0, 0.0, 0.0))


def _speed(v):
    return np.linalg.norm(v, axis=1)


def test_a_circle_flies_its_speed_on_its_radius_with_curvature_one_over_the_radius_from_rest():
    c = tr.circle(T, (1.0, 2.0, 3.0), radius=2.5, speed=3.0, direction=0.7, ramp=2.0, yaw_mode='along')
    after = T >= 2.0
    centre = np.array([1.0, 2.0, 3.0]) + 2.5 * np.array([math.cos(0.7), math.sin(0.7), 0.0])
    np.testing.assert_allclose(np.linalg.norm(c.position - centre, axis=1), 2.5, rtol=1e-12)
    np.testing.assert_allclose(_speed(c.velocity[after]), 3.0, rtol=1e-12)
    np.testing.assert_allclose(_speed(c.acceleration[after]), 3.0 ** 2 / 2.5, rtol=1e-12)
    v, a = c.velocity[after], c.acceleration[after]
    curvature = np.abs(v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / _speed(v) ** 3
    np.testing.assert_allclose(curvature, 1 / 2.5, rtol=1e-12)
    assert np.array_equal(c.position[0], [1.0, 2.0, 3.0]) and np.all(c.velocity[0] == 0.0)
    np.testing.assert_allclose(c.tangent[after], v[:, :2] / _speed(v)[:, None], rtol=1e-12)


def test_a_yaw_along_the_path_turns_to_the_heading_at_pxs_auto_yaw_rate_at_most_and_then_follows_it():
    c = tr.circle(T, (0.0, 0.0, 1.0), radius=2.5, speed=1.5, direction=2.0, ramp=1.0, yaw=0.3, yaw_mode='along')
    assert c.yaw[0] == 0.3 and np.max(np.abs(np.diff(c.yaw) / np.diff(T))) <= tr.YAW_RATE * (1 + 1e-12)
    caught = T >= 10.0
    heading = np.arctan2(c.velocity[caught, 1], c.velocity[caught, 0])
    np.testing.assert_allclose(np.angle(np.exp(1j * (c.yaw[caught] - heading))), 0.0, atol=1e-9)
    np.testing.assert_allclose(np.gradient(c.yaw, T)[caught][5:-5], 1.5 / 2.5, rtol=1e-6)


def test_the_velocity_and_acceleration_of_a_ramped_curve_are_the_derivatives_of_its_position():
    for path in (tr.circle(T, (0, 0, 1), 2.0, 2.0, ramp=3.0), tr.lemniscate(T, (0, 0, 1), 3.0, 2.0, 1.0, ramp=3.0)):
        h = T[1] - T[0]
        dp = np.gradient(path.position, h, axis=0)
        np.testing.assert_allclose(dp[2:-2], path.velocity[2:-2], atol=2e-4)
        dv = np.gradient(path.velocity, h, axis=0)
        np.testing.assert_allclose(dv[2:-2], path.acceleration[2:-2], atol=5e-3)


def test_the_lemniscate_is_geronos_figure_eight_at_its_mean_speed():
    a, direction = 3.0, 0.4
    f = tr.lemniscate(T, (1.0, -1.0, 2.0), size=a, speed=2.0, direction=direction)
    local = f.position[:, :2] - (1.0, -1.0)
    c, s = math.cos(direction), math.sin(direction)
    x, y = c * local[:, 0] + s * local[:, 1], -s * local[:, 0] + c * local[:, 1]
    np.testing.assert_allclose(x ** 4, a ** 2 * (x ** 2 - y ** 2), atol=1e-9)
    lap = tr.lemniscate_length(a) / 2.0       # a lap at 2 m/s
    one = T <= lap
    length = np.sum(np.linalg.norm(np.diff(f.position[one], axis=0), axis=1))
    assert length / T[one][-1] == pytest.approx(2.0, rel=2e-3)
    from scipy.integrate import quad
    exact = quad(lambda p: math.hypot(math.cos(p), math.cos(2 * p)), 0.0, 2 * math.pi, limit=200)[0]
    assert tr.lemniscate_length(1.0) == pytest.approx(exact, rel=1e-7)


def test_a_rest_to_rest_move_is_the_minimum_snap_polynomial_and_one_spline_segment_is_the_same():
    d, t0, dur = np.array([3.0, -1.0, 0.5]), 1.0, 4.0
    m = tr.rest_to_rest(T, (0, 0, 0), d, t0, dur)
    u = np.clip((T - t0) / dur, 0, 1)
    closed = 35 * u ** 4 - 84 * u ** 5 + 70 * u ** 6 - 20 * u ** 7
    np.testing.assert_allclose(m.position, closed[:, None] * d, atol=1e-12)
    mid = np.argmin(np.abs(T - (t0 + dur / 2)))
    np.testing.assert_allclose(m.velocity[mid], 35 / 16 * d / dur, rtol=1e-9)     # the peak speed: 35/16 the mean
    spline = tr.minimum_snap(T, [(0, 0, 0), d], [dur], t0)
    np.testing.assert_allclose(spline.position, m.position, atol=1e-10)
    np.testing.assert_allclose(spline.velocity, m.velocity, atol=1e-10)
    np.testing.assert_allclose(spline.acceleration, m.acceleration, atol=1e-10)


def test_the_minimum_snap_spline_passes_its_waypoints_at_rest_at_the_ends_and_is_smooth_up_to_snap_and_beyond():
    points = np.array([[0, 0, 1], [2, 1, 1.5], [4, -1, 1], [5, 2, 2], [1, 3, 1]], dtype=float)
    durations = tr.segment_times(points, 1.5)
    c = tr.snap_spline(points, durations)
    poly = np.polynomial.polynomial
    for i in range(len(durations)):
        for q in range(3):
            assert poly.polyval(0.0, c[i][q]) == pytest.approx(points[i, q], abs=1e-9)
            assert poly.polyval(1.0, c[i][q]) == pytest.approx(points[i + 1, q], abs=1e-9)
    for q in range(3):
        for order in (1, 2, 3):
            assert poly.polyval(0.0, poly.polyder(c[0][q], order)) == pytest.approx(0.0, abs=1e-9)
            assert poly.polyval(1.0, poly.polyder(c[-1][q], order)) == pytest.approx(0.0, abs=1e-9)
        for i in range(len(durations) - 1):
            for order in range(1, 7):         # velocity, acceleration, jerk, snap, and the 5th and 6th
                left = poly.polyval(1.0, poly.polyder(c[i][q], order)) / durations[i] ** order
                right = poly.polyval(0.0, poly.polyder(c[i + 1][q], order)) / durations[i + 1] ** order
                assert left == pytest.approx(right, rel=1e-7, abs=1e-7), (i, q, order)
    # a C^6 spline of degree 7 with its waypoints is the minimum of the snap's integral: any other spline through
    # them (a perturbation vanishing with its first three derivatives at the knots) has more
    def snap_energy(coefficients):
        total = 0.0
        for i, cs in enumerate(coefficients):
            for q in range(3):
                s4 = poly.polyder(cs[q], 4) / durations[i] ** 4
                total += poly.polyval(1.0, poly.polyint(poly.polymul(s4, s4))) * durations[i]
        return total
    bump = poly.polymul([0, 0, 0, 0, 1.0], poly.polypow([1.0, -1.0], 4))     # u^4 (1 - u)^4
    for eps in (1e-2, -1e-2):
        other = [list(cs) for cs in c]
        other[1][0] = poly.polyadd(c[1][0], eps * bump)
        assert snap_energy(other) > snap_energy(c)


def test_a_waypoint_tour_flies_no_faster_than_its_peak_speed():
    points = np.array([[0, 0, 0], [0.4, 0.2, 0], [3.0, -2.5, 0.4], [2.6, -2.0, 0.3], [-1.0, 1.0, -0.2]], dtype=float)
    legs = tr.segment_times(points, 2.5)
    fast = tr.minimum_snap(T, points, legs)
    assert _speed(fast.velocity).max() > 3.0            # the legs' rest-to-rest times alone overshoot the peak
    times = tr.tour_times(points, 2.5)
    t = np.linspace(0.0, times.sum() + 1.0, 20001)
    tour = tr.minimum_snap(t, points, times)
    assert _speed(tour.velocity).max() == pytest.approx(2.5, rel=2e-3)
    np.testing.assert_allclose(tour.position[-1], points[-1], atol=1e-9)


def test_a_tangent_is_carried_over_where_the_reference_stands_still():
    v = np.zeros((6, 3))
    v[2] = (0.0, 2.0, 0.0)
    v[4] = (-1.0, 0.0, 0.0)
    np.testing.assert_array_equal(tr.tangent(v), [[0, 1], [0, 1], [0, 1], [0, 1], [-1, 0], [-1, 0]])
    np.testing.assert_array_equal(tr.tangent(np.zeros((2, 3))), [[1, 0], [1, 0]])


def _set(profile, **keys):
    return ScenarioSet({'seed': 4, 'n_scenarios': 2, 'profiles': [profile], 'initial_altitude': 0.0, **keys}, X500,
                       BASE)


@pytest.mark.parametrize('profile', ['position_hold', 'position_step', 'circle', 'lemniscate', 'waypoints',
                                     'takeoff_land'])
def test_every_mission_is_a_reference_from_rest_at_the_start_with_its_trajectory_and_tangent(profile):
    arrays = _set(profile, ramp_time=1.0, step_time=1.0, mission_speed=2.0).arrays()
    ref = arrays.references
    assert ref.shape == (2, BASE.steps + 1, NR) and np.all(ref[..., MISSION] == 1.0)
    np.testing.assert_array_equal(ref[:, 0, X:X + 2], 0.0)
    assert np.all(ref[:, 0, Z] == BASE.reference[3]) and np.all(ref[:, 0, VX:VX + 3] == 0.0)
    np.testing.assert_allclose(np.hypot(ref[..., TX], ref[..., TY]), 1.0, rtol=1e-12)
    moved = np.abs(ref[:, -1, X:X + 2]).max() + np.abs(ref[:, :, Z] - BASE.reference[3]).max()
    assert (moved == 0.0) == (profile == 'position_hold')
    assert np.all(ref[..., PSI] == BASE.reference[2])         # yaw_along 0: the start yaw held


@pytest.mark.parametrize('block, named', [
    ({'profiles': ['circle', 'roll_doublet']}, 'profiles mix missions (circle) with attitude profiles (roll_doublet)'),
    ({'profiles': ['circle'], 'mission_speed': -1.0}, 'scenarios.mission_speed must be a number > 0, got -1.0'),
    ({'profiles': ['waypoints'], 'waypoints': 0}, 'scenarios.waypoints must be an integer >= 1 and <= 20, got 0'),
    ({'profiles': ['circle'], 'yaw_along': 2}, 'scenarios.yaw_along must be an integer >= 0 and <= 1, got 2'),
    ({'profiles': ['lemniscate'], 'success': {'envelope': [1, 1, 1]}},
     'scenarios.success.envelope must be 4 numbers > 0 (along-track, cross-track in m, psi in rad, z in m)'),
])
def test_a_bad_mission_set_is_refused_in_one_line_naming_its_key(block, named):
    with pytest.raises(ValueError) as err:
        ScenarioSet(block, X500, BASE)
    assert named in str(err.value) and '\n' not in str(err.value)


def test_a_mission_needs_a_controller_with_a_position_loop():
    with pytest.raises(ValueError, match='mission circle needs a controller with a position loop .px4, ardupilot, se3., got '
                                         'controller luukkonen'):
        ScenarioSet({'profiles': ['circle']}, QuadrotorParams(), Scenario())


def test_a_bad_mission_file_stops_validate_with_exit_2_and_one_line_naming_the_key(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('/**:\n  ros__parameters:\n    vehicle: x500\n    controller: px4\n    rotor_model: true\n'
                   '    torque_input: body\n    scenarios:\n      profiles: [waypoints]\n      waypoint_spread: -2.0\n')
    run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'validate', '--params-file', str(bad),
                          '--gains', 'default'], capture_output=True, text=True, timeout=300)
    assert run.returncode == 2, run.stderr
    assert run.stderr.strip().count('\n') == 0 and 'waypoint_spread must be a number >= 0, got -2.0' in run.stderr


def test_mission_objectives_are_the_along_and_cross_track_errors_of_the_traces():
    from dronetune_ros.controllers.px4 import parameters as px4p
    from dronetune_ros.controllers.px4.rollout import rollout
    s = _set('circle', mission_speed=3.0, mission_radius=2.0, wind_speed=[1.0, 4.0])
    arrays = s.arrays()
    r = rollout(px4p.defaults(X500), scenarios=arrays, kinds='all', traces=True)
    assert not r.diverged.any()
    x, ref = r.traces.states, arrays.references
    ex, ey = x[..., 0] - ref[..., X], x[..., 1] - ref[..., X + 1]
    along, cross = ex * ref[..., TX] + ey * ref[..., TY], ey * ref[..., TX] - ex * ref[..., TY]
    errors = np.stack([along, cross, x[..., 8] - ref[..., PSI], x[..., 2] - ref[..., Z]], axis=-1)
    steps = BASE.steps
    iae = (np.abs(errors[:, :-1]) + np.abs(errors[:, 1:])).sum(axis=1) * 0.5 / steps
    ise = (errors[:, :-1] ** 2 + errors[:, 1:] ** 2).sum(axis=1) * 0.5 / steps
    np.testing.assert_allclose(r.metrics[:, 0], iae, rtol=1e-10)
    np.testing.assert_allclose(r.metrics[:, 2], ise, rtol=1e-10)
    np.testing.assert_allclose(r.metrics[:, 7], np.abs(errors).max(axis=1), rtol=1e-12)
    # the planar errors are the position error's: along^2 + cross^2 = ex^2 + ey^2
    np.testing.assert_allclose(along ** 2 + cross ** 2, ex ** 2 + ey ** 2, rtol=1e-9)


def test_a_diverged_mission_is_penalised_on_the_distance_limit_past_any_drone_that_stayed_within_it():
    from dronetune_ros.model import objectives
    from dronetune_ros.model.arrays import reference_rows
    lim, obj, want = np.array([1.4, 6.3, 20.0]), np.array([0.1] * 8 + [10.0, 0.0]), np.ones(objectives.ROWS, bool)
    state = np.zeros(12)
    for row, bound in ((_set('circle').arrays().references[0, 0], 20.0), (reference_rows(np.zeros(4)), 1.4)):
        a, out = np.zeros((objectives.ACC_ROWS, 4)), np.zeros((objectives.ROWS + 1, 4))
        objectives.start(tuple(state), tuple(row), obj, a)
        objectives.finish(a, np.array([0.0, 50.0]), lim, 0.01, 100, want, out)
        assert out[0, 0] == out[0, 1] == bound * 1.5 and out[0, 3] == 20.0 * 1.5


FAMILY_DT = {'px4': 0.004, 'ardupilot': 0.0025, 'se3': 0.005}
#: Each family's outer-loop gains other than its defaults: a faster position P, more velocity I, a lower lean limit.
OTHER = {'px4': {'MPC_XY_P': 1.5, 'MPC_XY_VEL_I_ACC': 1.0, 'MPC_TILTMAX_AIR': 30.0},
         'ardupilot': {'PSC_POSXY_P': 1.5, 'PSC_VELXY_I': 0.5, 'PSC_ANGLE_MAX': 30.0}}


def _family(name):
    from dronetune_ros.controllers import family
    return family(name), replace(BASE, dt=FAMILY_DT[name], controller=name)


@pytest.mark.parametrize('name', ['px4', 'ardupilot'])
def test_a_stacks_position_controller_flies_every_mission_fused_as_stepwise_bit_for_bit(name):
    from dronetune_ros.plants import plant_rollout
    stack, base = _family(name)
    s = ScenarioSet({'seed': 9, 'n_scenarios': 6, 'profiles': ['position_hold', 'position_step', 'circle',
                                                                 'lemniscate', 'waypoints', 'takeoff_land'],
                     'initial_altitude': [-0.3, 0.3], 'wind_speed': [0.0, 4.0], 'turbulence': [0.0, 5.0],
                     'noise_altitude': 0.05, 'measurement_delay': [0, 2], 'motor_time_constant': [0.0125, 0.025],
                     'mass': [0.8, 1.2], 'yaw_along': [0, 1], 'ramp_time': 1.0}, X500, base)
    arrays = s.arrays()
    default = stack.parameters.defaults(X500)
    gains = np.stack([default, stack.parameters.vector(OTHER[name], default)])
    fused = stack.rollout.rollout(gains, scenarios=arrays, kinds='all')
    stepwise = plant_rollout('model', gains, arrays, kinds='all')
    assert np.array_equal(fused.metrics, stepwise.metrics, equal_nan=True)
    assert not fused.diverged.any() and not np.array_equal(fused.metrics[:6], fused.metrics[6:])


@pytest.mark.parametrize('name, lean', [('px4', 'MPC_TILTMAX_AIR'), ('ardupilot', 'PSC_ANGLE_MAX')])
def test_the_position_loop_holds_a_point_in_steady_wind_by_its_integrator_and_never_leans_past_its_limit(name, lean):
    stack, base = _family(name)
    base = replace(base, duration=30.0)
    hold = ScenarioSet({'profiles': ['position_hold'], 'initial_altitude': 0.0, 'wind_speed': 6.0,
                        'wind_direction': 1.0}, X500, base)
    default = stack.parameters.defaults(X500)
    x = stack.rollout.rollout(default, scenarios=hold.arrays(), traces=True).traces.states[0]
    assert np.hypot(x[-1, 0], x[-1, 1]) < 0.02      # the velocity loop's I takes the wind's drag out
    far = ScenarioSet({'profiles': ['position_step'], 'initial_altitude': 0.0, 'position_step': [30.0, 0.0, 0.0],
                       'step_time': 0.5}, X500, base)
    for tilt in (20.0, 35.0):
        gains = stack.parameters.vector({lean: tilt}, default)
        x = stack.rollout.rollout(gains, scenarios=far.arrays(), traces=True).traces.states[0]
        tilted = np.degrees(np.arccos(np.cos(x[:, 6]) * np.cos(x[:, 7])))
        assert tilt - 3.0 < tilted.max() < tilt + 3.0, tilted.max()   # the limit, give or take the attitude loop's
        assert np.abs(x[-1, 0] - 30.0) < 0.1


def test_the_se3_law_is_rotorpys_se3control_to_rounding_and_flies_fused_as_stepwise():
    from dronetune_ros.controllers.se3 import law, parameters as sp, rotorpy as theirs
    from dronetune_ros.controllers.se3.rollout import rollout
    from dronetune_ros.plants import plant_rollout
    params = replace(QuadrotorParams(), rotor_model=True, torque_input='body')
    gains = sp.vector({'kp_pos_x': 3.0, 'kd_pos_z': 5.0, 'kd_att': 40.0})
    control, law_ = theirs.controller(params, gains), sp.law_vector(gains[None], params, 0.005)
    rng = np.random.default_rng(0)
    for _ in range(100):
        m = rng.normal(0.0, 1.0, 12)
        m[6:9] = rng.uniform(-0.8, 0.8, 3)
        ref = rng.normal(0.0, 1.0, NR)
        ref[MISSION] = 1.0
        ours = np.array(law.control(tuple(m), tuple(ref), law_, 0, np.zeros((1, law.NM)), 0, None, 0.005))
        np.testing.assert_allclose(ours, theirs.command(control, m, ref), rtol=1e-12, atol=1e-12)
    base = Scenario(dt=0.005, duration=6.0, controller='se3', max_distance=20.0, initial_attitude=(0.0, 0.0, 0.0),
                    initial_position=(0.0, 0.0, 0.0))
    s = ScenarioSet({'seed': 5, 'n_scenarios': 4, 'profiles': ['circle', 'lemniscate', 'waypoints', 'takeoff_land'],
                     'wind_speed': [0.0, 3.0], 'measurement_delay': [0, 2], 'noise_altitude': 0.05, 'yaw_along': [0, 1],
                     'initial_altitude': 0.0}, params, base)
    both = np.stack([sp.defaults(params), gains])
    fused = rollout(both, scenarios=s.arrays(), kinds='all')
    assert np.array_equal(fused.metrics, plant_rollout('model', both, s.arrays(), kinds='all').metrics, equal_nan=True)
    assert not fused.diverged.any()


def test_a_run_of_the_se3_family_writes_rotorpys_gains_and_reads_them_back(tmp_path):
    from dronetune_ros.controllers.se3 import parameters as sp
    params = replace(QuadrotorParams(), rotor_model=True, torque_input='body')
    gains = sp.vector({'kp_pos_z': 12.5, 'kd_att': 44.0})
    path = tmp_path / 'best_gains_se3.yaml'
    path.write_text(sp.text(dict(zip(sp.NAMES, gains)), ['a comment']))
    assert np.array_equal(sp.read(path, params), gains)
    path.write_text('kp_pos: [1, 2]\nkd_pos: [1, 2, 3]\nkp_att: 300\nkd_att: 50\n')
    with pytest.raises(ValueError, match='kp_pos must be 3 numbers, got \\[1, 2\\]'):
        sp.read(path, params)
    path.write_text('kp_pos: [1, 2, 3]\nkd_pos: [1, 2, 3]\nkp_att: -300\nkd_att: 50\n')
    with pytest.raises(ValueError, match='kp_att'):
        sp.read(path, params)


def _mission_file(tmp_path, name, profiles=('circle', 'waypoints', 'takeoff_land'), n=3, **extra):
    """A small mission set of the family ``name`` (the x500 for the stacks, the paper's drone for se3)."""
    import yaml
    model = {'controller': name, 'rotor_model': True, 'torque_input': 'body', 'dt': FAMILY_DT[name],
             'duration': 3.0, 'initial_attitude': [0.0, 0.0, 0.0], 'initial_position': [0.0, 0.0, 0.0],
             'max_distance': 20.0, **({'vehicle': 'x500'} if name != 'se3' else {}),
             'scenarios': {'seed': 3, 'n_scenarios': n, 'profiles': list(profiles), 'initial_altitude': [-0.2, 0.2],
                           'wind_speed': [0.0, 3.0], 'measurement_delay': [0, 1], 'yaw_along': [0, 1],
                           'step_time': 0.5, 'mission_speed': 1.5, **extra}}
    path = tmp_path / f'{name}_missions.yaml'
    path.write_text(yaml.safe_dump({'/**': {'ros__parameters': model}}))
    return path


@pytest.mark.parametrize('name, other', [('px4', 'MPC_XY_P=1.5,MPC_XY_VEL_I_ACC=1.0'),
                                         ('ardupilot', 'PSC_POSXY_P=1.5,PSC_VELXY_I=0.5'),
                                         ('se3', 'kp_pos_x=3.0,kd_att=40.0')])
def test_validate_of_missions_through_the_nodes_prints_the_inprocess_figures_per_mission_kind(tmp_path, name, other):
    import json
    from support import patience
    path = _mission_file(tmp_path, name)
    runs = {}
    for backend in ('inprocess', 'ros'):
        run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'validate', '--params-file', str(path),
                              '--gains', 'default', '--gains', other, '--json', '--backend', backend],
                             capture_output=True, text=True, timeout=patience(300))
        assert run.returncode == 0, run.stderr
        runs[backend] = json.loads(run.stdout)
    assert runs['ros'] == runs['inprocess']
    result = runs['ros']['results'][0]
    assert set(result['missions']) == {'circle', 'waypoints', 'takeoff_land'}
    assert set(result['objectives']['ise']) == {'along', 'cross', 'psi', 'z'}
    assert all(m['episodes'] == 1 and m['diverged'] == 0 for m in result['missions'].values())


def test_the_simulator_draws_each_drones_path_and_its_missions_reference_for_rviz(tmp_path, processes, probe):
    from geometry_msgs.msg import PoseArray
    from std_srvs.srv import Trigger
    from visualization_msgs.msg import MarkerArray
    from dronetune_ros.nodes.interface import SAMPLE_QOS
    from dronetune_ros.scenarios import load_scenario_set
    from support import start, write_params
    files = [_mission_file(tmp_path, 'px4', profiles=('circle', 'lemniscate'), n=2),
             write_params(tmp_path / 'nodes.yaml', {'/**/simulator': {'batch_size': 2, 'realtime_factor': 1.0},
                                                    '/**/controller': {'batch_size': 2}})]
    for node in ('simulator', 'controller'):
        start(processes, tmp_path, node, files, '/paths')
    p = probe('/paths')
    paths, poses = [], []
    p.node.create_subscription(MarkerArray, 'simulator/paths', paths.append, SAMPLE_QOS)
    p.node.create_subscription(PoseArray, 'simulator/poses', poses.append, SAMPLE_QOS)
    reset = p.node.create_client(Trigger, 'simulator/reset')
    p.spin_until(reset.service_is_ready, 120, 'the simulator to start')
    p.spin_until(lambda: p.call(reset, Trigger.Request()).success, 60, 'an episode to start')
    p.spin_until(lambda: len(paths) >= 4, 30, 'paths')
    arrays = load_scenario_set(files[0]).arrays()
    last = paths[-1].markers
    flown = [m for m in last if m.ns == 'paths']
    drawn = [m for m in last if m.ns == 'references']
    assert len(flown) == 4 and len(drawn) == 2 and {m.header.frame_id for m in last} == {'odom'}
    for j, line in enumerate(drawn):   # each scenario's reference positions, the whole episode
        got = np.array([[q.x, q.y, q.z] for q in line.points])
        stride = -(-arrays.references.shape[1] // 500)
        assert np.array_equal(got, arrays.references[j, ::stride][:, [X, X + 1, Z]])
    grown = [len(m.points) for m in flown]
    assert min(grown) >= 3 and all(len(m.points) > 0 for m in paths[0].markers if m.ns == 'paths')
    # a path's newest point is the drone's position in the poses of the same instant (both sent by one tick)
    def pair():
        return next(((m, q) for m in paths for q in poses if m.markers[0].header.stamp == q.header.stamp), None)
    p.spin_until(lambda: pair() is not None, 30, 'paths and poses of one instant')
    lines, same = pair()
    np.testing.assert_array_equal([[m.points[-1].x, m.points[-1].y, m.points[-1].z] for m in lines.markers[:4]],
                                  [[q.position.x, q.position.y, q.position.z] for q in same.poses])


def test_pxs_velocity_limit_keeps_the_position_loops_share_first_and_its_tilt_limit_turns_toward_up():
    from dronetune_ros.controllers.px4 import law
    assert law._constrain_xy((1.0, 0.0), (0.5, 0.0), 2.0) == (1.5, 0.0)           # within the limit: the sum
    assert law._constrain_xy((3.0, 4.0), (1.0, 0.0), 2.0) == pytest.approx((1.2, 1.6))   # v0 alone over: v0 cut
    assert law._constrain_xy((1.0, 1.0), (1.0005, 1.0), 2.0) == pytest.approx((2 ** 0.5, 2 ** 0.5))   # v1 = v0
    assert law._constrain_xy((0.0, 0.0), (0.0, 3.0), 2.0) == pytest.approx((0.0, 2.0))   # v0 = 0: v1's direction
    vx, vy = law._constrain_xy((1.0, 0.0), (0.0, 5.0), 2.0)                      # v0 kept, as much of v1 as fits
    assert vx == pytest.approx(1.0) and math.hypot(vx, vy) == pytest.approx(2.0)
    d = law._limit_tilt((math.sin(1.0), 0.0, math.cos(1.0)), 0.5)
    assert d == pytest.approx((math.sin(0.5), 0.0, math.cos(0.5)))
    assert law._limit_tilt((0.0, 0.0, 1.0), 0.5) == pytest.approx((0.0, 0.0, 1.0))


@pytest.mark.parametrize('name', ['px4', 'ardupilot', 'se3'])
def test_a_controller_given_a_reference_row_that_is_not_finite_keeps_its_command_and_state(name):
    from dronetune_ros.model.reference import OBSERVATION
    stack, base = _family(name)
    law_ = stack.rollout.BatchController(X500, base, stack.parameters.defaults(X500)[None], repeat=2)
    observed = np.zeros((2, OBSERVATION))
    observed[:, 12 + MISSION] = 1.0
    observed[:, 12 + TX] = 1.0
    observed[1, 12 + X] = np.inf                     # a garbled trajectory entry of drone 1
    out = np.full((2, 4), 7.0)
    law_.command(observed, out)
    assert np.all(out[1] == 7.0) and np.all(law_.mem[1] == 0.0) and out[0, 0] > 0.0
