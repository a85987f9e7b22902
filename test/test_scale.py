"""The ROS path at scale (issue 14): campaigns of runs sharing every lockstep episode, and a pool of
simulator/controller workers (one killed mid-run), give exactly the one-run, one-worker results."""
import os
import signal
from pathlib import Path

import pytest

from patience import patience
from support import expected_run, experiment, leftovers, wait_for


def tune(processes, exp, out, *extra):
    return processes.python('-m', 'dronetune_ros.cli', 'tune', '--params-file', str(exp), '--out', str(out), *extra)


def alone(tmp_path, exp, seed):
    """The evaluations of the run of ``exp`` with ``seed``, alone and in process."""
    text = exp.read_text().replace('seed: 1', f'seed: {seed}')
    single = tmp_path / f'alone{seed}.yaml'
    single.write_text(text)
    return (expected_run(single, tmp_path / f'alone{seed}').run_dir / 'evaluations.csv').read_text()


def test_a_campaign_on_a_pool_of_workers_gives_every_run_its_own_results(tmp_path, processes):
    exp = experiment(tmp_path, 'pool', 1)
    over_ros = tune(processes, exp, tmp_path / 'ros', '--namespace', '/pool', '--runs', '2', '--workers', '2')
    in_process = tune(processes, exp, tmp_path / 'inprocess', '--backend', 'inprocess', '--runs', '2')
    for proc in (over_ros, in_process):
        _, err = proc.communicate(timeout=patience(180))
        assert proc.returncode == 0, err
    for seed in (1, 2):
        want = alone(tmp_path, exp, seed)
        assert (tmp_path / 'ros' / f'pool_nsbbo_seed{seed}' / 'evaluations.csv').read_text() == want
        assert (tmp_path / 'inprocess' / f'nsbbo_seed{seed}' / 'evaluations.csv').read_text() == want
    logs = tmp_path / 'ros' / 'logs' / 'pool'
    episodes = {w: (logs / w / 'pair.log').read_text().count(' steps in ') for w in ('w0', 'w1')}
    # 3 generations of 2 x 10 candidates in batches of 4: 15 episodes, shared by the two workers
    assert sum(episodes.values()) == 15 and all(episodes.values()), episodes
    assert not leftovers(tmp_path)


@pytest.mark.parametrize('layout, victim_module', [((), b'nodes.pair'), (('--separate',), b'nodes.simulator')])
def test_a_worker_killed_mid_run_leaves_the_results_as_they_would_be(tmp_path, processes, layout, victim_module):
    exp = experiment(tmp_path, 'dying', 1, simulator={'realtime_factor': 4.0},
                     optimiser={'episode_timeout': 1.0, 'max_retries': 1, 'startup_timeout': 3.0})
    run = tune(processes, exp, tmp_path / 'ros', '--namespace', '/dying', '--workers', '2', *layout)
    wait_for(lambda: (tmp_path / 'ros' / 'dying_nsbbo_seed1' / 'history.csv').exists(), 90, 'the first generation')
    victim = [pid for pid in leftovers(tmp_path) if b'__ns:=/dying/w1' in Path(f'/proc/{pid}/cmdline').read_bytes()
              and victim_module in Path(f'/proc/{pid}/cmdline').read_bytes()]
    os.kill(victim[0], signal.SIGKILL)
    _, err = run.communicate(timeout=patience(180))
    assert run.returncode == 0, err
    got = (tmp_path / 'ros' / 'dying_nsbbo_seed1' / 'evaluations.csv').read_text()
    assert got == alone(tmp_path, exp, 1)
    log = (tmp_path / 'ros' / 'logs' / 'dying' / 'optimiser.log').read_text()
    assert '/dying/w1' in log and 'giving up after 2 attempts' in log  # w1 was given up, w0 did the rest
    assert not leftovers(tmp_path)


@pytest.mark.parametrize('workers, composed', [(0, True), (1.5, True), (2, False)])
def test_ros_backend_refuses_a_pool_it_cannot_start_before_any_process_starts(workers, composed, tmp_path):
    from dronetune_ros.nodes.ros_evaluator import ros_backend
    with pytest.raises(ValueError, match='workers'):
        with ros_backend(workers=workers, composed=composed, log_dir=tmp_path):
            pass
    assert leftovers(tmp_path) == [] and not any(tmp_path.iterdir())
