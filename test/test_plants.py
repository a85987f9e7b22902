"""Plants behind the simulator node: the model, MuJoCo and RotorPy against the model, their switches, the
registry (entry points), the frames, and ``dronetune validate --plant`` as users run it."""
import json
import signal
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from rcl_interfaces.srv import GetParameters
from scipy.spatial.transform import Rotation
from patience import patience
from support import QUADROTOR, model_of, objectives, wait_for, write_params

from dronetune_ros import cli
from dronetune_ros.model import CONVENTIONAL_GAINS, BatchController, QuadrotorParams, Scenario, ScenarioArrays, rollout
from dronetune_ros.model.reference import NR
from dronetune_ros.model.params import load_config
from dronetune_ros.plants import Plant, fly, frames, make_plant, names, options_table, plant_class, plant_rollout
from dronetune_ros.plants.compare import compare
from dronetune_ros.nodes.processes import node_command
from dronetune_ros.tuning.files import GainSet, atomic_write, points_csv, read_gain_rows
from dronetune_ros.scenarios import ScenarioSet
from test_model import euler_to_body, random_gains

ROOT = Path(__file__).resolve().parents[1]
CHECK = ROOT / 'config' / 'plant_check.yaml'
#: Disturbances every plant honours through the core (wind enters MuJoCo through the model's drag).
DISTURBED = {'seed': 3, 'n_scenarios': 4, 'initial_attitude': [-0.5, 0.5], 'initial_rate': [-0.3, 0.3],
             'profiles': ['hover', 'altitude_step', 'yaw_step', 'roll_doublet'], 'mass': [0.9, 1.1],
             'inertia': [0.97, 1.03], 'noise_attitude': 0.005, 'noise_rate': 0.02, 'measurement_delay': [0, 2],
             'actuation_delay': [0, 1]}


def check_model(torque_input=None):
    """config/plant_check.yaml's model (on config/quadrotor.yaml), optionally with the other torque convention."""
    import yaml
    params, scenario = load_config(ROOT / 'config' / 'quadrotor.yaml')
    block = yaml.safe_load(CHECK.read_text())['/**']['ros__parameters']
    params = replace(params, **{k: (tuple(v) if isinstance(v, list) else v) for k, v in block.items()
                                if k in ('torque_input', 'drag')})
    if torque_input:
        params = replace(params, torque_input=torque_input)
    return params, replace(scenario, max_distance=block['max_distance'])


def validate_json(capsys, *argv):
    code = cli.main(['validate', *argv, '--json'])
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


# -- frames -------------------------------------------------------------------------------------------

def test_frames_match_scipy_and_luukkonen_s_w():
    rng = np.random.default_rng(1)
    eta = rng.uniform(-1.3, 1.3, (50, 3)) * [1, 1, 2.4]
    q = frames.quaternion(eta)
    ref = Rotation.from_euler('ZYX', eta[:, ::-1]).as_quat()
    np.testing.assert_allclose(np.abs(np.sum(q * ref, axis=1)), 1.0, atol=1e-14)   # same rotation (q or -q)
    np.testing.assert_allclose(frames.euler(q, eta[:, 2]), eta, atol=1e-12)
    np.testing.assert_allclose(frames.euler(-q, eta[:, 2] + 4 * np.pi)[:, 2], eta[:, 2] + 4 * np.pi, atol=1e-12)
    rates, tau = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    omega = frames.body_rates(eta, rates)
    for k in range(50):
        W = euler_to_body(eta[k])
        np.testing.assert_allclose(omega[k], W @ rates[k], atol=1e-14)
        np.testing.assert_allclose(frames.body_torques(eta[k], tau[k], False), np.linalg.solve(W.T, tau[k]),
                                   rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(frames.euler_rates(eta, omega), rates, rtol=1e-10, atol=1e-12)
    # Virtual work: the body torque W^-T tau does on omega what tau does on the Euler rates.
    np.testing.assert_allclose(np.sum(frames.body_torques(eta, tau, False) * omega, axis=1),
                               np.sum(tau * rates, axis=1), rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(frames.body_torques(eta, tau, True), tau)


def test_a_state_survives_the_round_trip_through_a_rigid_body():
    s = np.zeros((3, 12))
    s[:, 0:6] = np.random.default_rng(2).normal(size=(3, 6))
    s[:, 6:9] = [[-0.7, -0.7, -0.7], [0.3, 1.2, 3.0], [1.0, -0.2, -3.1]]
    s[:, 9:12] = [[0.1, -0.2, 0.3], [1.0, 2.0, -1.0], [0.0, 0.0, 5.0]]
    np.testing.assert_allclose(frames.model_states(*frames.rigid_body(s), psi_near=s[:, 8]), s, atol=1e-12)


# -- the registry ----------------------------------------------------------------------------------------

def test_every_plant_is_found_by_name_and_offers_the_node_s_interface():
    assert {'model', 'mujoco', 'rotorpy'} <= set(names())
    for name in ('model', 'mujoco', 'rotorpy'):
        plant = make_plant(name, QuadrotorParams(), Scenario(duration=0.05), 2)
        assert isinstance(plant, Plant) and plant.n_drones == 2 and plant.step_index == 0 and not plant.done
        np.testing.assert_allclose(plant.states, np.tile(Scenario().initial_state(), (2, 1)), atol=1e-15)
        plant.step(np.tile([4.6, 0.0, 0.0, 0.0], (2, 1)))
        assert plant.step_index == 1 and plant.running_cost().shape == (2,) and plant.references.shape == (2, NR)
    assert options_table('model') == {} and 'aero' in options_table('rotorpy')


def test_bad_plants_and_options_are_refused_naming_them(monkeypatch):
    with pytest.raises(ValueError, match="plant must be one of .*rotorpy.*, got 'gazebo'"):
        plant_class('gazebo')
    with pytest.raises(ValueError, match=r"rotorpy\.aerox: unknown option of plant 'rotorpy' \(known: aero,"):
        make_plant('rotorpy', QuadrotorParams(), Scenario(), 1, options={'aerox': False})
    with pytest.raises(ValueError, match=r"rotorpy\.aero must be like its default True"):
        make_plant('rotorpy', QuadrotorParams(), Scenario(), 1, options={'aero': 'no'})
    with pytest.raises(ValueError, match=r"mujoco\.integrator must be like its default 'RK4'"):
        make_plant('mujoco', QuadrotorParams(), Scenario(), 1, options={'integrator': 'rk4'})
    with pytest.raises(ValueError, match="rotor_model must be false"):
        make_plant('mujoco', QuadrotorParams(rotor_model=True), Scenario(), 1)
    flat = ScenarioSet({'n_scenarios': 3, 'inertia': [0.5, 0.5, 1.0]}, QuadrotorParams(), Scenario())
    with pytest.raises(ValueError, match="scenario 0: hover: inertia .* is no rigid body.s"):
        make_plant('mujoco', None, None, 1, scenarios=flat.arrays())
    for module in [m for m in sys.modules if m == 'rotorpy' or m.startswith('rotorpy.')] + ['rotorpy']:
        monkeypatch.setitem(sys.modules, module, None)   # as if RotorPy were not installed
    monkeypatch.delitem(sys.modules, 'dronetune_ros.plants.rotorpy', raising=False)
    with pytest.raises(ValueError, match=r"plant 'rotorpy' needs the rotorpy package .*dronetune_ros\[plants\]"):
        plant_class('rotorpy')


def test_a_third_party_plant_is_found_through_its_entry_point(tmp_path, monkeypatch):
    (tmp_path / 'gust_plant.py').write_text(
        'from dronetune_ros.plants.model import ModelPlant\n\n\nclass GustPlant(ModelPlant):\n    NAME = "gusty"\n')
    info = tmp_path / 'gust_plant-1.0.dist-info'
    info.mkdir()
    (info / 'METADATA').write_text('Metadata-Version: 2.1\nName: gust-plant\nVersion: 1.0\n')
    (info / 'entry_points.txt').write_text('[dronetune_ros.plants]\ngusty = gust_plant:GustPlant\n')
    monkeypatch.syspath_prepend(str(tmp_path))
    assert 'gusty' in names()
    plant = make_plant('gusty', QuadrotorParams(), Scenario(duration=0.1), 1)
    assert type(plant).__name__ == 'GustPlant'
    assert fly(plant, BatchController(QuadrotorParams(), Scenario(duration=0.1), CONVENTIONAL_GAINS)).cost[0] == \
        rollout(CONVENTIONAL_GAINS, scenario=Scenario(duration=0.1)).cost[0]


# -- the plants against the model -------------------------------------------------------------------------

def test_the_model_plant_is_the_fused_rollout_bitwise_with_disturbances():
    arrays = ScenarioSet({**DISTURBED, 'wind_speed': [0.0, 4.0], 'turbulence': 1.0}, QuadrotorParams(),
                         Scenario(duration=3.0)).arrays()
    gains = np.vstack([CONVENTIONAL_GAINS, random_gains(3, seed=1)])
    fused, flown = rollout(gains, scenarios=arrays, kinds='all'), plant_rollout('model', gains, arrays, kinds='all')
    for field in ('objectives', 'metrics', 'diverged', 'divergence_time'):
        np.testing.assert_array_equal(getattr(flown, field), getattr(fused, field))


@pytest.mark.parametrize('torque_input', ['euler', 'body'])
def test_mujoco_flies_the_model_s_rigid_body_in_wind_noise_and_delay(torque_input):
    """A drone in MuJoCo with the model's drag in the wind, sensor noise, delays and uncertain mass and inertia
    scores as the model's; the only difference is the integration (quaternion RK4, drag held per step)."""
    arrays = ScenarioSet({**DISTURBED, 'drag': [0.5, 1.5], 'wind_speed': [0.0, 4.0], 'turbulence': 1.0, 'gusts': 1},
                         QuadrotorParams(torque_input=torque_input), Scenario(duration=5.0)).arrays()
    gains = np.vstack([CONVENTIONAL_GAINS, random_gains(2, seed=1)])
    model, flown = rollout(gains, scenarios=arrays), plant_rollout('mujoco', gains, arrays)
    assert not model.diverged.any() and not flown.diverged.any()
    np.testing.assert_allclose(flown.objectives, model.objectives, rtol=5e-3 if torque_input == 'euler' else 2e-3)
    off = plant_rollout('mujoco', gains, arrays, options={'drag': False})
    assert np.abs(off.objectives / model.objectives - 1).max() > 0.01   # the drag switch acts


def test_rotorpy_without_aero_or_lag_flies_the_model_s_body_with_noise_and_delay():
    params, scenario = check_model()
    arrays = ScenarioSet(DISTURBED, params, replace(scenario, duration=3.0)).arrays()
    gains = np.vstack([CONVENTIONAL_GAINS, random_gains(1, seed=1)])
    model = rollout(gains, scenarios=arrays)
    flown = plant_rollout('rotorpy', gains, arrays, options={'aero': False, 'motor_lag': False, 'wind': False})
    np.testing.assert_allclose(flown.objectives, model.objectives, rtol=1e-4)


def test_rotorpy_s_physics_switches_each_change_the_flight():
    params, scenario = check_model()
    arrays = ScenarioSet({'n_scenarios': 1, 'wind_speed': 4.0}, replace(params, drag=(0.25, 0.25, 0.25)),
                         replace(scenario, duration=3.0)).arrays()
    off = {'aero': False, 'motor_lag': False, 'wind': False}
    base = plant_rollout('rotorpy', CONVENTIONAL_GAINS, arrays, options=off).objectives[0]
    for switch in ('aero', 'motor_lag'):
        changed = plant_rollout('rotorpy', CONVENTIONAL_GAINS, arrays, options={**off, switch: True}).objectives[0]
        assert np.abs(changed / base - 1).max() > 1e-3, switch
    aero = plant_rollout('rotorpy', CONVENTIONAL_GAINS, arrays, options={**off, 'aero': True}).objectives[0]
    windy = plant_rollout('rotorpy', CONVENTIONAL_GAINS, arrays, options={**off, 'aero': True, 'wind': True})
    assert np.abs(windy.objectives[0] / aero - 1).max() > 1e-3
    # Without aerodynamics the air does not touch a RotorPy body (to the solver's rounding: the wind is in its state).
    still = plant_rollout('rotorpy', CONVENTIONAL_GAINS, arrays, options={**off, 'wind': True}).objectives[0]
    np.testing.assert_allclose(still, base, rtol=1e-12)


def test_rotorpy_s_rotor_limits_saturate_and_are_reported():
    params = QuadrotorParams(rotor_model=True, rotor_speed_min=100.0, rotor_speed_max=850.0, torque_input="body")
    arrays = ScenarioArrays.nominal(params, Scenario(duration=2.0))
    model = rollout(CONVENTIONAL_GAINS, scenarios=arrays, kinds='all')
    flown = plant_rollout('rotorpy', CONVENTIONAL_GAINS, arrays, kinds='all',
                          options={'aero': False, 'motor_lag': False})
    assert model.saturation[0] > 0.05 and flown.saturation[0] > 0.05
    assert (flown.kind('rotor_saturation')[0] > 0).any()
    assert np.abs(flown.objectives / model.objectives - 1).max() < 0.05   # the same "+" mixer and clipping


# -- the acceptance checks (config/plant_check.yaml) ----------------------------------------------------------

@pytest.mark.parametrize('plant,tolerance', [('rotorpy', 0.02), ('mujoco', 0.005)])
def test_plant_check_body_torques_agree_with_the_model(capsys, plant, tolerance):
    """torque_input: body, no drag, RotorPy's aerodynamics, motor lag and wind off: the conventional gains'
    four objectives on the plant within 2 % (RotorPy) and 0.5 % (MuJoCo) of the model's."""
    data = validate_json(capsys, '--plant', plant, '--params-file', str(CHECK), '--gains', 'conventional')
    assert {'gains', 'episodes', 'success_rate', 'cost', 'objectives', 'margins', 'model', 'difference'} <= set(data)
    assert data['plant'] == plant and data['episodes'] == 1 and data['success_rate'] == 1.0
    params, scenario = check_model()
    expected = rollout(CONVENTIONAL_GAINS, params, scenario).objectives[0]
    got = [data['objectives']['iae'][a]['mean'] for a in ('phi', 'theta', 'psi', 'z')]
    assert [data['model']['objectives']['iae'][a]['mean'] for a in ('phi', 'theta', 'psi', 'z')] == list(expected)
    np.testing.assert_allclose(got, expected, rtol=tolerance)
    assert max(abs(v) for v in data['difference'].values()) <= tolerance


def test_mujoco_with_the_w_minus_t_mapping_agrees_with_the_euler_model():
    params, scenario = check_model('euler')
    document = compare([GainSet.conventional()], ScenarioSet.nominal(params, scenario), 'mujoco')
    row = document['results'][0]
    expected = rollout(CONVENTIONAL_GAINS, params, scenario).objectives[0]
    np.testing.assert_allclose([row['objectives']['iae'][a]['mean'] for a in ('phi', 'theta', 'psi', 'z')], expected,
                               rtol=0.005)
    # ... and the body-torque model is 15-23 % away on phi and psi: the mapping is what makes them agree.
    body = rollout(CONVENTIONAL_GAINS, replace(params, torque_input='body'), scenario).objectives[0]
    assert abs(body[0] / expected[0] - 1) > 0.1 and abs(body[2] / expected[2] - 1) > 0.1


# -- dronetune validate --plant ----------------------------------------------------------------------------

def test_validate_rescores_a_front_with_the_rank_correlation(tmp_path, capsys):
    gains = np.vstack([CONVENTIONAL_GAINS, [6.0, 3.0, 6.0, 3.0, 6.0, 3.0, 2.0, 2.5], [10.0, 2.5, 8.0, 2.5, 4.0, 2.0,
                                                                                          1.0, 2.0],
                       [3.0, 1.0, 3.0, 1.0, 3.0, 1.0, 1.0, 1.5]])
    front = atomic_write(tmp_path / 'run' / 'front.csv', points_csv(gains, np.zeros((4, 4)), [1, 1, 1, 1]))
    out = tmp_path / 'out'
    data = validate_json(capsys, '--plant', 'mujoco', '--params-file', str(CHECK), '--gains', str(front),
                         '--out', str(out))
    assert [r['gains'] for r in data['results']] == [f'{front}#{i}' for i in range(4)]
    rc = data['rank_correlation']
    assert rc['gain_sets'] == 4 and rc['cost'] == 1.0 and set(rc) == {'gain_sets', 'cost', 'phi', 'theta', 'psi', 'z'}
    assert sorted(p.name for p in out.iterdir()) == ['validation.json', 'validation.md']
    text = (out / 'validation.md').read_text()
    assert f'| {front}#3 |' in text and 'Spearman rank correlation, model vs mujoco, over 4 gain sets: cost 1.000' in text


def test_validate_refuses_bad_plant_options_before_flying(tmp_path, capsys):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(CHECK.read_text().replace('aero: false', 'aero: 0'))
    code = cli.main(['validate', '--plant', 'rotorpy', '--params-file', str(bad), '--gains', 'conventional'])
    out, err = capsys.readouterr()
    assert code == 2 and out == '' and 'rotorpy.aero must be like its default True' in err and err.count('\n') == 1
    code = cli.main(['validate', '--plant', 'mujoco', '--params-file', str(CHECK), '--scenarios',
                     str(ROOT / 'config' / 'holdout.yaml'), '--gains', 'conventional'])
    assert code == 2 and 'both give the model' in capsys.readouterr()[1]
    front = tmp_path / 'front.csv'
    front.write_text('kp_phi,kd_phi\n1.0,2.0\n')
    code = cli.main(['validate', '--plant', 'mujoco', '--gains', str(front)])
    out, err = capsys.readouterr()
    assert code == 2 and out == '' and f'{front}: no kp_theta column' in err


def test_bench_plants_rescores_gains_on_rotorpy_with_its_physics_in_both_conventions():
    from dronetune_ros.bench.plants import rescore
    cases = rescore(['conventional'])
    assert [(c['set'], c['torque_input']) for c in cases] == [('paper scenario', 'euler'), ('paper scenario', 'body')]
    assert all(c['plant'] == 'rotorpy' and c['options']['aero'] and c['options']['motor_lag'] for c in cases)
    models = [c['results'][0]['model']['cost']['mean'] for c in cases]
    assert models[0] == rollout(CONVENTIONAL_GAINS).cost[0] and models[1] == rollout(
        CONVENTIONAL_GAINS, QuadrotorParams(torque_input='body')).cost[0]
    assert all(0.0 < abs(c['results'][0]['difference']['cost']) < 0.5 for c in cases)


# -- a plant behind the simulator node (over ROS, as users run it) -----------------------------------------------

def rotorpy_experiment(tmp_path, simulator):
    """A short NSBBO tuning (8 candidates x 3 generations, episodes of 2 s) on the simulator block ``simulator``."""
    return write_params(tmp_path / 'rotorpy.yaml', {
        '/**': {'duration': 2.0},
        '/**/simulator': {'batch_size': 8, 'publish_clock': False, **simulator},
        '/**/controller': {'batch_size': 8},
        '/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 8, 'iterations': 3, 'seed': 5, 'run_id': 'rp'}})


def test_a_tuning_through_a_rotorpy_simulator_node_scores_as_the_plant_in_process(tmp_path):
    """The optimiser is plant-agnostic: the lockstep through a RotorPy-backed simulator node gives every
    candidate the objectives the RotorPy plant gives it in process (its aerodynamics and motor lag on)."""
    options = {'aero': True, 'motor_lag': True, 'wind': False}
    exp = rotorpy_experiment(tmp_path, {'plant': 'rotorpy', 'rotorpy': options})
    run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'tune', '--params-file', str(exp), '--out',
                          str(tmp_path / 'out'), '--namespace', '/rotorpy'], capture_output=True, text=True, timeout=patience(300))
    assert run.returncode == 0, run.stderr
    got = tmp_path / 'out' / 'rp'
    assert json.loads((got / 'summary.json').read_text())['evaluator']['plant'] == 'rotorpy'
    rows = read_gain_rows(got / 'evaluations.csv')
    assert len(rows) == 24
    params, scenario = model_of(QUADROTOR, exp)
    flown = plant_rollout('rotorpy', np.array([r.gains for r in rows]), ScenarioArrays.nominal(params, scenario),
                          options=options)
    np.testing.assert_array_equal(objectives(got), flown.objectives)
    # ... and not the model's numbers: the plant really is RotorPy
    assert np.abs(objectives(got) / rollout(np.array([r.gains for r in rows]), params, scenario).objectives - 1).max() > 0.01
    assert 'plant rotorpy: 8 candidates x 1 scenarios' in (tmp_path / 'out' / 'logs' / 'rotorpy' / 'pair.log').read_text()
    # the conventional reference (hypervolume, "conventional" figures) is flown on RotorPy too, not on the model
    summary = json.loads((got / 'summary.json').read_text())
    reference = plant_rollout('rotorpy', CONVENTIONAL_GAINS, ScenarioArrays.nominal(params, scenario), options=options)
    assert list(summary['reference_point'].values()) == list(reference.objectives[0])
    assert summary['reference_cost'] == pytest.approx(float(reference.cost[0]), rel=1e-12)
    assert f'(conventional {summary["reference_cost"]:.6g})' in run.stdout
    assert rollout(CONVENTIONAL_GAINS, params, scenario).cost[0] != pytest.approx(summary['reference_cost'], rel=1e-3)


def test_a_simulator_node_refuses_an_unknown_plant_or_option_naming_it(tmp_path, processes):
    """Before any node starts (``dronetune tune``) and in the node itself (``ros2 run ... -p plant:=...``)."""
    for simulator, said in (({'plant': 'xplane'}, "plant must be one of model, mujoco, rotorpy, got 'xplane'"),
                            ({'plant': 'rotorpy', 'rotorpy': {'aero': 1}}, 'rotorpy.aero must be like its default True'),
                            ({'plant': 'rotorpy', 'rotorpy': {'lag': True}}, "rotorpy.lag: unknown option of plant 'rotorpy'")):
        exp = rotorpy_experiment(tmp_path, simulator)
        run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'tune', '--params-file', str(exp), '--out',
                              str(tmp_path / 'out')], capture_output=True, text=True, timeout=patience(60))
        assert run.returncode == 2 and said in run.stderr and not (tmp_path / 'out').exists(), run.stderr
    node = processes.start(node_command('simulator', [QUADROTOR], '/bad') + ['-p', 'plant:=xplane'],
                           stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    out, _ = node.communicate(timeout=patience(60))
    assert node.returncode != 0 and "plant must be one of model, mujoco, rotorpy, got 'xplane'" in out


def test_a_simulator_node_runs_the_options_of_its_own_plant_and_names_the_others_unused(tmp_path, processes, probe):
    """config/plant_check.yaml holds the options of two plants; a MuJoCo simulator takes its own, says
    which it leaves unused, and answers ``ros2 param get`` for them."""
    log = tmp_path / 'simulator.log'
    with open(log, 'ab') as stream:
        proc = processes.start(node_command('simulator', [QUADROTOR, CHECK], '/mj') + ['-p', 'plant:=mujoco'],
                               stdout=stream, stderr=subprocess.STDOUT)
    p = probe('/mj')
    client = p.node.create_client(GetParameters, 'simulator/get_parameters')
    reply = p.call(client, GetParameters.Request(names=['plant', 'mujoco.integrator', 'mujoco.drag', 'rotorpy.aero']),
                   timeout=patience(60))
    assert [v.string_value for v in reply.values[:2]] == ['mujoco', 'RK4']
    assert reply.values[2].bool_value is False and reply.values[3].bool_value is False
    assert proc.poll() is None
    assert 'plant mujoco: ignoring the options of other plants (rotorpy.aero, rotorpy.motor_lag, rotorpy.wind)' \
        in log.read_text()


def test_validate_on_a_plant_through_the_nodes_prints_the_inprocess_figures():
    """``dronetune validate --plant rotorpy --backend ros``: the plant's episodes on a RotorPy simulator node."""
    runs = {}
    for backend in ('inprocess', 'ros'):
        run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'validate', '--plant', 'rotorpy',
                              '--params-file', str(CHECK), '--gains', 'conventional', '--json', '--backend', backend],
                             capture_output=True, text=True, timeout=patience(180))
        assert run.returncode == 0, run.stderr
        runs[backend] = json.loads(run.stdout)
    assert runs['ros'] == runs['inprocess'] and runs['ros']['plant'] == 'rotorpy'


def test_a_run_interrupted_on_one_plant_is_refused_to_resume_on_another(tmp_path, processes):
    """Issue 27: resuming with plant: mujoco a run interrupted on the model mixed the two (generations
    0-7 on the model, 8-23 on MuJoCo) and exited 0. The plant and its options are in the checkpoint's
    fingerprint: the resume is refused naming the plant, and the checkpoint is left as it was."""
    blocks = {'/**': {'duration': 1.0},
              '/**/simulator': {'batch_size': 4, 'publish_clock': False, 'realtime_factor': 2.5},
              '/**/controller': {'batch_size': 4},
              '/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 4, 'iterations': 30, 'seed': 3,
                                'run_id': 'mixed'}}
    model = write_params(tmp_path / 'model.yaml', blocks)
    out, run_dir = tmp_path / 'out', tmp_path / 'out' / 'mixed'
    tune = processes.python('-m', 'dronetune_ros.cli', 'tune', '--params-file', str(model), '--out', str(out),
                            '--namespace', '/mixed')
    wait_for(lambda: (run_dir / 'history.csv').exists(), 90, 'the first generation')
    tune.send_signal(signal.SIGINT)
    _, err = tune.communicate(timeout=patience(30))
    assert tune.returncode == 130, err
    kept = (run_dir / 'checkpoint.npz').read_bytes()
    blocks['/**/simulator']['plant'] = 'mujoco'
    mujoco = write_params(tmp_path / 'mujoco.yaml', blocks)
    resumed = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'tune', '--params-file', str(mujoco), '--out',
                              str(out), '--namespace', '/mixed', '--resume'], capture_output=True, text=True,
                             timeout=patience(120))
    assert resumed.returncode == 2, resumed.stderr
    assert "it was written with plant = None, these settings have 'mujoco'" in resumed.stderr, resumed.stderr
    assert (run_dir / 'checkpoint.npz').read_bytes() == kept and not (run_dir / 'summary.json').exists()
