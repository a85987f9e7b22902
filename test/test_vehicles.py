"""Vehicles: presets with their sources' figures, allocation from geometry, bad vehicle files, the same
vehicle through the commands and the nodes."""
import json
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from dronetune_ros.model import QuadrotorParams, Scenario, kernel, rollout
from dronetune_ros.model.arrays import pack_params
from dronetune_ros.model.params import with_vehicle
from dronetune_ros.tuning.files import read_csv
from dronetune_ros.vehicles import allocation, load_vehicle, presets
from patience import patience
from support import experiment, objectives

ROOT = Path(__file__).resolve().parents[1]
#: A long-arm "H" frame: front rotors far out, rear ones close in, all of them off the axes.
H_FRAME = {'name': 'h_frame', 'mass': 1.2, 'inertia': [0.012, 0.02, 0.03], 'drag': [0.1, 0.1, 0.05],
           'thrust_coefficient': 6e-6, 'torque_coefficient': 1e-7, 'rotor_speed_min': 0.0, 'rotor_speed_max': 900.0,
           'rotors': [{'position': [0.30, -0.12, 0.0], 'spin': 'ccw'}, {'position': [-0.15, 0.12, 0.0], 'spin': 'ccw'},
                      {'position': [0.30, 0.12, 0.0], 'spin': 'cw'}, {'position': [-0.15, -0.12, 0.0], 'spin': 'cw'}]}


def dronetune(*args):
    return subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', *args], capture_output=True, text=True,
                          timeout=600, env=dict(os.environ))


def vehicle_file(tmp_path, data, name='vehicle.yaml') -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data))
    return path


def test_the_presets_are_listed_with_the_figures_of_their_sources_and_each_hovers():
    run = dronetune('vehicles', '--json')
    assert run.returncode == 0, run.stderr
    rows = {r['name']: r for r in json.loads(run.stdout)['vehicles']}
    assert {'paper', 'crazyflie', 'x500'} <= set(rows) == set(presets())
    x500 = rows['x500']   # PX4-gazebo-models x500_base: mass and inertia
    assert x500['mass'] == 2.0 and x500['inertia'] == [0.02166666666666667, 0.02166666666666667, 0.04000000000000001]
    assert rows['crazyflie']['motor_time_constants'] == [0.072, 0.072]
    for row in rows.values():
        assert row['thrust_to_weight'] > 1.5 and 0 < row['hover_share_of_max_speed'] < 1, row['name']


def test_the_paper_preset_is_today_s_drone_and_flies_today_s_numbers_bit_for_bit():
    paper = load_vehicle('paper')
    assert paper.is_plus and with_vehicle(QuadrotorParams(), 'paper') == QuadrotorParams()
    assert rollout(np.array([6.0, 1.75, 6.0, 1.75, 6.0, 1.75, 1.5, 2.5]), with_vehicle(QuadrotorParams(), 'paper'),
                   Scenario()).cost[0] == 0.39309815289721106


def _wrench(params, u):
    """The squared speeds the mixer commands for u, and the wrench the plant's rotors then make."""
    P = pack_params(params)
    w2, clipped = kernel.mix(tuple(u), P)
    return np.array(w2), np.array(kernel.true_forces(w2, P)), clipped


@pytest.mark.parametrize('axis', range(4))
def test_an_asymmetric_h_frame_allocates_pure_thrust_roll_pitch_and_yaw(tmp_path, axis):
    v = load_vehicle(str(vehicle_file(tmp_path, H_FRAME)))
    assert not v.is_plus
    params = QuadrotorParams(**v.model_keys(), rotor_model=True)
    hover = params.mass * params.gravity
    u = np.array([hover, 0.0, 0.0, 0.0])
    u[axis] += (0.2 * hover) if axis == 0 else (0.05, 0.05, 0.01)[axis - 1]   # N, N m
    w2, wrench, clipped = _wrench(params, u)
    assert not clipped and (w2 > 0).all()
    np.testing.assert_allclose(wrench, u, rtol=1e-12, atol=1e-12)
    # the rotors far out work less than the near ones for the same thrust: not a uniform share
    share = allocation.mixer(allocation.matrix(v.rotors, 6e-6, 1e-7))[:, 0]
    assert share[0] < share[1]


def test_the_geometric_path_on_the_paper_s_layout_gives_the_plus_path_s_episode():
    """The paper's rotors listed in another order take the geometric mixer: the same episode to rounding."""
    plus = QuadrotorParams(rotor_model=True)
    reordered = replace(plus, rotors=tuple(v for i in (1, 2, 3, 0) for v in allocation.plus_layout(0.225)[3 * i:3 * i + 3]))
    gains = np.array([[6.0, 1.75, 6.0, 1.75, 6.0, 1.75, 1.5, 2.5], [12.0, 4.0, 8.0, 3.0, 5.0, 2.0, 2.0, 2.0]])
    a, b = rollout(gains, plus, Scenario(), kinds='all'), rollout(gains, reordered, Scenario(), kinds='all')
    np.testing.assert_allclose(b.objectives, a.objectives, rtol=1e-9)
    np.testing.assert_array_equal(b.saturation > 0, a.saturation > 0)


def test_torque_priority_keeps_the_torques_of_a_geometric_layout_when_thrust_saturates():
    params = QuadrotorParams(**load_vehicle('x500').model_keys(), rotor_model=True)
    P = pack_params(params, torque_priority=True)
    u = (4 * params.thrust_coefficient * params.rotor_speed_max ** 2, 0.3, 0.0, 0.0)   # full thrust and a roll
    w2, clipped = kernel.mix(u, P)
    wrench = kernel.true_forces(w2, P)
    assert clipped and wrench[1] == pytest.approx(0.3, rel=1e-9) and wrench[0] < u[0]


@pytest.mark.parametrize('vehicle', ['x500', 'crazyflie'])
def test_a_preset_hovers_level_on_the_model_with_its_rotors(vehicle):
    params = with_vehicle(QuadrotorParams(rotor_model=True), vehicle)
    level = Scenario(initial_position=(0.0, 0.0, 0.0), initial_attitude=(0.0, 0.0, 0.0), duration=2.0)
    result = rollout(np.array([6.0, 1.75, 6.0, 1.75, 6.0, 1.75, 1.5, 2.5]), params, level, kinds='all')
    assert not result.diverged[0] and result.saturation[0] == 0.0
    assert np.abs(result.objectives[0]).max() < 1e-9


BAD = {
    'missing mass': ({k: v for k, v in H_FRAME.items() if k != 'mass'}, 'mass is missing'),
    'negative inertia': ({**H_FRAME, 'inertia': [0.01, -0.02, 0.03]}, 'inertia must be > 0'),
    'not a rigid body': ({**H_FRAME, 'inertia': [0.01, 0.01, 0.05]}, "inertia [0.01, 0.01, 0.05] is not a rigid body's"),
    'products': ({**H_FRAME, 'inertia_products': [0.001, 0.0, 0.0]}, 'inertia_products must be 0'),
    'no yaw': ({**H_FRAME, 'rotors': [{**r, 'spin': 'ccw'} for r in H_FRAME['rotors']]},
               'cannot produce yaw torque independently'),
    'three rotors': ({**H_FRAME, 'rotors': H_FRAME['rotors'][:3]}, 'rotors must be a list of 4 rotors'),
    'tilted rotor': ({**H_FRAME, 'rotors': [{**H_FRAME['rotors'][0], 'axis': [0.1, 0.0, 1.0]}, *H_FRAME['rotors'][1:]]},
                     'rotors[0].axis must be [0, 0, 1]'),
    'unknown key': ({**H_FRAME, 'masss': 1.0}, "unknown key 'masss'"),
    'bad spin': ({**H_FRAME, 'rotors': [{**H_FRAME['rotors'][0], 'spin': 'left'}, *H_FRAME['rotors'][1:]]},
                 'rotors[0].spin must be one of ccw, cw'),
}


@pytest.mark.parametrize('case', BAD)
def test_a_bad_vehicle_file_is_one_line_naming_the_key_and_exit_2(tmp_path, case):
    data, said = BAD[case]
    path = vehicle_file(tmp_path, data)
    for command in (['simulate', '--vehicle', str(path)], ['vehicles', str(path)]):
        run = dronetune(*command)
        assert run.returncode == 2 and run.stdout == '', (case, run.stdout)
        assert said in run.stderr and run.stderr.count('\n') == 1, (case, run.stderr)


def test_tune_with_a_vehicle_refuses_a_bad_one_before_any_node_starts(tmp_path):
    path = vehicle_file(tmp_path, BAD['no yaw'][0])
    run = dronetune('tune', '--vehicle', str(path), '--params-file', str(experiment(tmp_path, 'exp', 1)),
                    '--out', str(tmp_path / 'out'))
    assert run.returncode == 2 and 'cannot produce yaw torque' in run.stderr and run.stderr.count('\n') == 1
    assert not (tmp_path / 'out' / 'logs' / 'root' / 'simulator.log').exists()


def test_a_tuning_of_the_x500_through_the_nodes_equals_the_one_in_process(tmp_path):
    """The simulator and the controller declare the vehicle's figures and its rotors; the optimiser
    checks they fly what it does; every evaluation equals the in-process run's."""
    exp = experiment(tmp_path, 'exp', 3, simulator={'namespace_guard': 0.0}, optimiser={
        'population_size': 6, 'iterations': 2, 'startup_timeout': patience(120)})   # a first start compiles
    data = yaml.safe_load(exp.read_text())
    data['/**']['ros__parameters'].update({'rotor_model': True, 'torque_input': 'body'})
    exp.write_text(yaml.safe_dump(data))
    runs = {}
    for backend in ('ros', 'inprocess'):
        out = tmp_path / backend
        run = dronetune('tune', '--vehicle', 'x500', '--params-file', str(exp), '--backend', backend, '--out', str(out),
                        '--namespace', f'/veh_{os.getpid()}')
        assert run.returncode == 0, run.stderr[-2000:]
        run_dir = next(d for d in out.iterdir() if (d / 'summary.json').exists())
        runs[backend] = objectives(run_dir)
        params = yaml.safe_load((run_dir / 'parameters.yaml').read_text())['/**']['ros__parameters']
        assert params['vehicle'] == 'x500' and params['mass'] == 2.0 and len(params['rotors']) == 12
    np.testing.assert_array_equal(runs['ros'], runs['inprocess'])
    assert len(read_csv(next((tmp_path / 'ros').glob('*/evaluations.csv')))['F_phi']) == 12


@pytest.mark.parametrize('vehicle', ['paper', 'crazyflie', 'x500'])
@pytest.mark.parametrize('plant, within', [('mujoco', 0.005), ('rotorpy', 0.02)])
def test_each_preset_flies_on_the_independent_plants_as_on_the_model(vehicle, plant, within):
    """The plant_check idea per vehicle: the model with body torques against MuJoCo and RotorPy, built from
    the same description."""
    run = dronetune('validate', '--vehicle', vehicle, '--plant', plant, '--params-file',
                    str(ROOT / 'config' / 'plant_check.yaml'), '--gains', 'default', '--json')
    assert run.returncode == 0, run.stderr
    difference = json.loads(run.stdout)['difference']
    assert max(abs(v) for v in difference.values()) < within, difference


def test_rotorpy_allocates_the_x500_s_rotors_as_the_model_s_geometric_mixer_does(tmp_path):
    """Rotor limits on: the model's mixer from geometry and RotorPy's own allocation (from the same rotor
    positions and spins) clip the same rotors in the same steps and fly the same episode."""
    check = yaml.safe_load((ROOT / 'config' / 'plant_check.yaml').read_text())
    check['/**']['ros__parameters']['rotor_model'] = True
    path = tmp_path / 'rotors.yaml'
    path.write_text(yaml.safe_dump(check))
    run = dronetune('validate', '--vehicle', 'x500', '--plant', 'rotorpy', '--params-file', str(path), '--gains',
                    'conventional', '--json')
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result['saturation']['mean'] > 0.01   # the limits act
    assert max(abs(v) for v in result['difference'].values()) < 1e-6, result['difference']


@pytest.mark.parametrize('vehicle', ['crazyflie', 'x500'])
def test_the_default_gains_give_every_vehicle_the_paper_drone_s_closed_loop_poles(vehicle):
    """The rule of --gains default for Luukkonen's law: the same gains, the same poles about hover on the
    attitude axes (the law commands angular accelerations); on z the vehicle's drag per mass adds damping."""
    from dronetune_ros.stability.poles import axis_poles
    from dronetune_ros.tuning.files import GainSet
    gains = GainSet.default().gains
    paper = axis_poles(gains, QuadrotorParams(), Scenario())
    other = axis_poles(gains, with_vehicle(QuadrotorParams(), vehicle), Scenario())
    for axis in ('phi', 'theta', 'psi'):
        np.testing.assert_allclose(np.sort_complex(np.asarray(other[axis].poles)),
                                   np.sort_complex(np.asarray(paper[axis].poles)), rtol=1e-5)
    mine, theirs = with_vehicle(QuadrotorParams(), vehicle), QuadrotorParams()
    extra = mine.drag[2] / mine.mass - theirs.drag[2] / theirs.mass   # s^2 + (Kd + A_z / m) s + Kp
    assert sum(np.asarray(other['z'].poles).real) == pytest.approx(sum(np.asarray(paper['z'].poles).real) - extra,
                                                                   abs=0.03)


def test_the_asymmetric_h_frame_flies_on_rotorpy_as_on_the_model(tmp_path):
    """The H frame's rotors (not a uniform thrust share) through RotorPy's allocation and the model's mixer
    from geometry, rotor limits on, from a tilted start: the same episode."""
    check = yaml.safe_load((ROOT / 'config' / 'plant_check.yaml').read_text())
    check['/**']['ros__parameters'].update({'rotor_model': True, 'initial_attitude': [-0.3, 0.2, -0.3]})
    path = tmp_path / 'rotors.yaml'
    path.write_text(yaml.safe_dump(check))
    frame = vehicle_file(tmp_path, H_FRAME, 'h_frame.yaml')
    run = dronetune('validate', '--vehicle', str(frame), '--plant', 'rotorpy', '--params-file', str(path), '--gains',
                    'default', '--json')
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout)
    assert result['diverged'] == 0 and max(abs(v) for v in result['difference'].values()) < 1e-6, result


def test_the_optimiser_refuses_nodes_that_fly_another_vehicle_or_another_rotor_layout(tmp_path, processes, probe):
    """Nodes started with vehicle x500: an optimiser of the paper's drone is refused naming a figure, and one
    of an x500 whose rotors spin the other way is refused naming the rotors."""
    from dronetune_ros.nodes.ros_evaluator import RosEvaluator
    from dronetune_ros.nodes.runtime import Spinner
    from support import QUADROTOR, start, write_params
    files = [QUADROTOR, write_params(tmp_path / 'x500.yaml', {'/**': {'vehicle': 'x500', 'rotor_model': True}})]
    for node in ('simulator', 'controller'):
        start(processes, tmp_path, node, files, '/x5')
    p = probe('/x5')
    spinner = Spinner(p.executor)
    x500 = with_vehicle(QuadrotorParams(rotor_model=True), 'x500')
    mirrored = replace(x500, rotors=tuple(-v if i % 3 == 2 else v for i, v in enumerate(x500.rotors)))
    try:
        for params, said in ((QuadrotorParams(rotor_model=True), r'the simulator node has mass = 2.0, the optimiser 0.468'),
                             (mirrored, r'the simulator node has rotors = \[0.174, -0.174, 1.0')):
            with pytest.raises(ValueError, match=said):
                RosEvaluator(p.node, startup_timeout=patience(60.0)).connect(params, Scenario())
    finally:
        spinner.stop()
