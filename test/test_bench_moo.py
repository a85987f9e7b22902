"""``dronetune bench moo``: a short run in worker processes has the documented rows, keys and goals."""
import json
import subprocess
import sys

import pytest

from dronetune_ros import cli
from patience import patience

ROW_KEYS = {'problem', 'algorithm', 'family', 'evaluations', 'hv_median', 'hv_iqr', 'igd_plus_median',
            'overhead_s_per_10k', 'overhead_ratio'}


def test_bench_moo_json_rows_families_and_drone_figures():
    """A tiny budget (the figures themselves belong to the benchmark, docs/algorithms.md)."""
    out = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'bench', 'moo', '--json', '--seeds', '2',
                          '--evaluations', '200,400', '--population', '20', '--problems', 'zdt4,drone',
                          '--algorithms', 'nsbbo,nsga2,moead_loopwise,random_search,cmaes', '--target-cap', '1000',
                          '--jobs', '2'], capture_output=True, text=True, timeout=patience(300))
    assert out.returncode == 0, out.stderr
    report = json.loads(out.stdout)
    rows = report['rows']
    assert {(r['key'], r['algorithm'], r['evaluations']) for r in rows} == {
        (k, a, e) for k in ('zdt4', 'drone') for a in ('nsbbo', 'nsga2', 'moead_loopwise', 'random_search')
        for e in (200, 400)} | {('drone', 'cmaes', e) for e in (200, 400)}
    for r in rows:
        assert ROW_KEYS <= set(r)
        assert r['family'] == {'nsbbo': 'ours', 'nsga2': 'pymoo', 'moead_loopwise': 'pymoo'}.get(r['algorithm'],
                                                                                                'baseline')
        assert r['hv_median'] >= 0 and r['overhead_s_per_10k'] > 0
        if r['algorithm'] == 'nsga2':
            assert r['overhead_ratio'] == 1.0
    drone = [r for r in rows if r['key'] == 'drone']
    assert all({'hv_loose_median', 'cost_median', 'evaluations_to_target', 'target_reached'} <= set(r) for r in drone)
    assert all(r['igd_plus_median'] is None for r in drone)
    assert all(r['igd_plus_median'] > 0 for r in rows if r['key'] == 'zdt4')
    assert set(report['aggregate_cost']) == {'aggregate_bbo', 'aggregate_pso'}
    assert report['target']['random_search_long_run']['cap'] == 1000
    assert set(report['goals']) == {'zdt4', 'drone'} and 'target' in report['goals']['drone']


@pytest.mark.parametrize('argv, word', [
    (['--evaluations', '150', '--population', '100'], 'multiple'),
    (['--problems', 'zdt9'], 'zdt9'),
    (['--algorithms', 'nsga7'], 'nsga7'),
    (['--seeds', '0'], 'seeds'),
])
def test_bench_moo_bad_arguments_exit_2_naming_them(argv, word, capsys):
    assert cli.main(['bench', 'moo', *argv]) == 2
    assert word in capsys.readouterr().err
