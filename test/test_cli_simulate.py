"""``dronetune simulate`` (objectives of one episode; bad input exits 2 in one line) and ``bench sim``."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

from dronetune_ros import cli
from patience import patience

UPPER = '20,10,10,10,10,10,3,3'


def run(capsys, *argv):
    code = cli.main(['simulate', *argv])
    out, err = capsys.readouterr()
    return code, out, err


def test_json_output_for_the_conventional_gains(capsys):
    code, out, err = run(capsys, '--json')
    assert code == 0 and err == ''
    data = json.loads(out)
    assert set(data) == {'objectives', 'cost', 'diverged'}
    assert set(data['objectives']) == {'phi', 'theta', 'psi', 'z'}
    assert data['cost'] == pytest.approx(0.3911, rel=0.015)
    assert data['cost'] == pytest.approx(sum(data['objectives'].values()), rel=1e-12)
    assert data['diverged'] is False


def test_text_output_with_given_gains(capsys):
    code, out, _ = run(capsys, '--gains', UPPER)
    assert code == 0
    lines = out.splitlines()
    assert [line.split()[0] for line in lines] == ['F_phi', 'F_theta', 'F_psi', 'F_z', 'cost', 'diverged']
    assert lines[-1].split()[1] == 'no'


def test_diverging_gains_report_divergence_without_warnings(capsys):
    code, out, err = run(capsys, '--json', '--gains', '0,0,0,0,0,0,0,0')
    assert code == 0 and err == ''
    assert json.loads(out)['diverged'] is True


def test_params_file_changes_the_plant(tmp_path, capsys):
    path = tmp_path / 'heavy.yaml'
    path.write_text('/**:\n  ros__parameters:\n    mass: 0.6\n')
    _, out, _ = run(capsys, '--json', '--params-file', str(path))
    assert json.loads(out)['cost'] != pytest.approx(json.loads(run(capsys, '--json')[1])['cost'])


def test_a_block_the_nodes_accept_is_accepted_here_too(tmp_path, capsys):
    """The ROS parameters every node takes (one list: model.params.ROS_STANDARD_KEYS) stand in ``/**``."""
    from dronetune_ros.model.params import ROS_STANDARD_KEYS
    from dronetune_ros.nodes.specs import SIMULATOR, check_block
    path = tmp_path / 'standard.yaml'
    path.write_text('/**:\n  ros__parameters:\n    use_sim_time: false\n    start_type_description_service: true\n'
                    '    qos_overrides./parameter_events.publisher.depth: 10\n')
    code, out, err = run(capsys, '--json', '--params-file', str(path))
    assert (code, err) == (0, '')
    assert json.loads(out)['cost'] == json.loads(run(capsys, '--json')[1])['cost']
    check_block('simulator', {k: True for k in ROS_STANDARD_KEYS}, SIMULATOR)


@pytest.mark.parametrize('argv,fragment', [
    (['--gains', '1,2,3'], 'needs 8 comma-separated values'),
    (['--gains', '6,1.75,6,1.75,6,1.75,1.5,fast'], "kd_z is not a number: 'fast'"),
    (['--gains', '6,1.75,6,-1.75,6,1.75,1.5,2.5'], 'kd_theta of drone 0 must be finite and >= 0, got -1.75'),
    (['--gains', '6,1.75,6,1.75,nan,1.75,1.5,2.5'], 'kp_psi of drone 0 must be finite and >= 0, got nan'),
    (['--params-file', 'MALFORMED'], 'malformed YAML at line'),
    (['--params-file', 'UNKNOWN'], "unknown parameter 'drag_coefficient'"),
    (['--params-file', 'ZEROMASS'], 'mass must be a finite number > 0, got 0.0'),
    (['--params-file', 'MISSING'], 'cannot read parameter file'),
])
def test_bad_input_exits_2_with_one_line(tmp_path, capsys, argv, fragment):
    files = {'MALFORMED': '/**:\n  ros__parameters:\n    mass: [0.4\n',
             'UNKNOWN': '/**:\n  ros__parameters:\n    drag_coefficient: 0.3\n',
             'ZEROMASS': '/**:\n  ros__parameters:\n    mass: 0\n'}
    if argv[-1] in files:
        path = tmp_path / 'p.yaml'
        path.write_text(files[argv[-1]])
        argv = [*argv[:-1], str(path)]
    elif argv[-1] == 'MISSING':
        argv = [*argv[:-1], str(tmp_path / 'missing.yaml')]
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ''
    assert err.count('\n') == 1 and err.startswith('dronetune: error: ') and fragment in err


def test_console_script_exit_code():
    exe = Path(sys.executable).with_name('dronetune')
    proc = subprocess.run([str(exe), 'simulate', '--gains', '1,2'], capture_output=True, text=True, timeout=patience(120))
    assert proc.returncode == 2 and proc.stdout == ''
    assert proc.stderr.count('\n') == 1 and 'needs 8 comma-separated values' in proc.stderr


def test_bench_sim_json_has_the_documented_keys(capsys):
    """A short run (1 batch per size, 1 repeat); the figures themselves belong to the benchmark."""
    assert cli.main(['bench', 'sim', '--json', '--batches', '1', '--repeats', '1']) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ('episodes_per_s_1core', 'episodes_per_s_all_cores', 'seconds_960_episodes',
                'peak_rss_mb_10000_drones'):
        assert data[key] > 0
    assert set(data['batch_sizes']) == {'32', '50'}
    assert data['paper_seconds_960_episodes'] == {'sequential': 1505.0, 'parallel': 930.0}
    # Round 1's kernel from the history, timed beside today's: the paper's episode gives the same objectives.
    versus = data['round1']
    here = subprocess.run(['git', '-C', str(Path(cli.__file__).parents[1]), 'cat-file', '-e', f'{versus["commit"]}^{{commit}}'],
                          capture_output=True).returncode == 0
    if here:
        assert versus['same_objectives'] is True and versus['ratio_1core'] > 0, versus
    else:
        assert versus['commit'] in versus['missing'], versus
    assert 0 < data['fraction_of_peak_1core'] < 1
    # The fast path in the same turns: within its tolerance of today's (test_lanes.py), the same divergences.
    fast = data['lanes']
    assert fast['same_divergences'] is True and fast['max_relative_difference'] < 1e-8, fast
    assert fast['ratio_1core'] > 0 and 0 < fast['fraction_of_peak_1core'] < 1


def test_the_flops_of_a_paper_step_are_counted_on_the_kernel_s_own_source():
    """Four RK4 stages each take sin and cos of the three angles, the thrust divides by cos(phi) cos(theta): the
    counter sees exactly those calls, and a few hundred flops of arithmetic beside them."""
    from dronetune_ros.bench import flops
    ops = flops.per_step(10)
    assert ops['counts']['sin'] == 12 and ops['counts']['cos'] == 14, ops
    assert 300 < ops['arithmetic'] < 2000, ops
    assert ops['flop_equivalent'] == ops['arithmetic'] + 26 * flops.ELEMENTARY_FLOPS
