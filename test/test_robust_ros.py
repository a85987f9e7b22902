"""Robust tuning over ROS (issue 10): the simulator owns the scenario set, the controller sees only
measured states; with wind, noise, delay, rotor limits, uncertainty and PID the nodes give the
in-process numbers bit for bit, and validate runs through them too.
"""
import json
import subprocess
import sys

import numpy as np
import yaml
from rcl_interfaces.srv import GetParameters
from patience import patience
from support import QUADROTOR, objectives, start, write_params

from dronetune_ros.model import GAIN_NAMES, KI_NAMES, read_param_file

ROBUST = QUADROTOR.parent / 'robust.yaml'


def small_robust(tmp_path):
    """config/robust.yaml cut down: 4 scenarios of 6 s, 5 candidates x 2 generations, batches of 3."""
    blocks = read_param_file(ROBUST)
    blocks['/**'].update({'duration': 6.0})
    blocks['/**']['scenarios'] = {**blocks['/**']['scenarios'], 'n_scenarios': 4}
    blocks['/**/optimiser'].update({'population_size': 5, 'iterations': 2, 'run_id': 'robust'})
    blocks['/**/simulator'] = {'batch_size': 3, 'publish_clock': False}
    blocks['/**/controller'] = {'batch_size': 3}
    path = tmp_path / 'robust_small.yaml'
    path.write_text(yaml.safe_dump({node: {'ros__parameters': values} for node, values in blocks.items()},
                                   sort_keys=False))
    return path


def tune(tmp_path, exp, out, *extra):
    return subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'tune', '--params-file', str(exp), '--out',
                           str(out), *extra], capture_output=True, text=True, timeout=patience(180))


def test_a_robust_pid_tuning_through_the_nodes_equals_the_inprocess_one(tmp_path, processes, probe):
    exp = small_robust(tmp_path)
    over_ros = tune(tmp_path, exp, tmp_path / 'ros', '--namespace', '/robust')
    assert over_ros.returncode == 0, over_ros.stderr
    in_process = tune(tmp_path, exp, tmp_path / 'inprocess', '--backend', 'inprocess')
    assert in_process.returncode == 0, in_process.stderr
    got, want = tmp_path / 'ros' / 'robust', tmp_path / 'inprocess' / 'robust'
    assert np.max(np.abs(objectives(got) - objectives(want))) <= 1e-12
    assert (got / 'evaluations.csv').read_text() == (want / 'evaluations.csv').read_text()  # in fact bit for bit
    summary = json.loads((got / 'summary.json').read_text())
    assert summary['evaluator']['backend'] == 'ros' and summary['evaluator']['episodes'] == 4  # 2 x ceil(5 / 3)
    best = read_param_file(got / 'best_gains.yaml')['/**/controller']
    assert set(best) == {*GAIN_NAMES, *KI_NAMES, 'integral_limit', 'integral_gate'}

    # the PID gains file is a parameter file the controller node loads as it is
    files = [QUADROTOR, exp, got / 'best_gains.yaml']
    start(processes, tmp_path, 'controller', files, '/loaded')
    p = probe('/loaded')
    names = [*GAIN_NAMES, *KI_NAMES, 'integral_limit', 'integral_gate']
    reply = p.call(p.node.create_client(GetParameters, 'controller/get_parameters'), GetParameters.Request(names=names))
    assert {n: list(v.double_array_value) for n, v in zip(names, reply.values)} == best


def test_validate_through_the_nodes_prints_the_inprocess_figures(tmp_path):
    gains = write_params(tmp_path / 'pid.yaml', {'/**/controller': {
        **{n: [v] for n, v in zip(GAIN_NAMES, (8.0, 2.0, 8.0, 2.0, 6.0, 2.0, 2.0, 2.5))},
        **{n: [0.5] for n in KI_NAMES}, 'integral_limit': [1.0, 1.0, 1.0, 4.0], 'integral_gate': [0.5, 0.5, 0.5, 0.2]}})
    runs = {}
    for backend in ('inprocess', 'ros'):
        run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'validate', '--gains', 'conventional',
                              '--gains', str(gains), '--scenarios', str(QUADROTOR.parent / 'holdout.yaml'), '--n', '12',
                              '--json', '--backend', backend], capture_output=True, text=True, timeout=patience(180))
        assert run.returncode == 0, run.stderr
        runs[backend] = json.loads(run.stdout)
    assert runs['ros'] == runs['inprocess']
    assert [r['episodes'] for r in runs['ros']['results']] == [12, 12]


def test_a_pid_tuning_without_bounds_or_seeds_runs_on_their_12_gain_defaults(tmp_path):
    """``tune_integral: true`` alone: the bounds and initial gains default to the 12 of a PID tuning in the
    node as in the command's pre-flight (the node once refused it: 8 defaults for 12 gains)."""
    from dronetune_ros.optim.drone import conventional, default_bounds
    exp = write_params(tmp_path / 'pid.yaml', {
        '/**': {'duration': 2.0},
        '/**/optimiser': {'algorithm': 'nsbbo', 'population_size': 4, 'iterations': 2, 'tune_integral': True,
                          'run_id': 'pid'}})
    run = tune(tmp_path, exp, tmp_path / 'out', '--backend', 'inprocess')
    assert run.returncode == 0, run.stderr
    values = read_param_file(tmp_path / 'out' / 'pid' / 'parameters.yaml')['/**/optimiser']
    lower, upper = default_bounds(True)
    assert (values['lower_bounds'], values['upper_bounds']) == (list(lower), list(upper))
    assert values['initial_gains'] == list(conventional(True))
    assert set(read_param_file(tmp_path / 'out' / 'pid' / 'best_gains.yaml')['/**/controller']) >= set(KI_NAMES)
