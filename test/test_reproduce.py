"""`dronetune reproduce --quick`: every table and figure exists, parses and holds plausible numbers; the claims
follow from the one verdict rule; the paper's gains, the configuration and the baseline are in the report."""
import csv
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from dronetune_ros.cli import main
from dronetune_ros.model import CONVENTIONAL_GAINS, GAIN_NAMES, GAIN_UPPER
from dronetune_ros.report.experiments import BASELINE, MOO, POPULATION_SIZES, Plan
from dronetune_ros.report.response import step_metrics
from dronetune_ros.report.verdict import ALPHA, VERDICTS
from patience import patience

TABLES = ('configuration', 'cost_vs_duration', 'paper_gains', 'paper_gains_response', 'gains', 'final_cost',
          'convergence', 'trajectories', 'response', 'response_runs', 'runtime', 'repeatability', 'population',
          'emigration', 'pso_c1c2', 'pso_w', 'coverage', 'hypervolume', 'moo_runs', 'moo_seeds', 'coverage_seeds',
          'moo_ranksum', 'fronts', 'knee', 'knee_response', 'baselines', 'claims', 'claim_parts')
FIGURES = ('cost_vs_duration', 'paper_gains_response', 'convergence', 'trajectory_z', 'trajectory_theta',
           'trajectory_phi', 'thrust', 'front_parallel', 'front_projection', 'knee_response', 'moo_seeds')
CLAIM_COLUMNS = ['claim', 'verdict', 'rule', 'statistic', 'p_holm', 'margin', 'seeds']


@pytest.fixture(scope='module')
def out(tmp_path_factory):
    directory = tmp_path_factory.mktemp('repro')
    assert main(['reproduce', '--quick', '--out', str(directory)]) == 0
    return directory


def read(out, name):
    """CSV rows as dicts; numeric-looking cells as floats, empty cells as NaN."""
    with open(out / f'{name}.csv', newline='') as fh:
        rows = list(csv.DictReader(fh))
    assert rows, f'{name}.csv is empty'

    def cell(v):
        if v == '':
            return math.nan
        try:
            return float(v)
        except ValueError:
            return v
    return [{k: cell(v) for k, v in r.items()} for r in rows]


def test_every_file_exists_and_parses(out):
    import matplotlib.image

    for name in TABLES:
        read(out, name)
    for name in FIGURES:
        image = matplotlib.image.imread(out / f'{name}.png')
        assert image.shape[0] > 300 and image.shape[1] > 500, name
        assert image[..., :3].std() > 0.05, f'{name}.png looks blank'
    assert not (out / 'pareto.png').exists()


def test_aggregate_numbers_are_plausible(out):
    final = {r['controller']: r for r in read(out, 'final_cost')}
    conv = final['conventional']['mean']
    assert conv == pytest.approx(0.3931, abs=2e-3) and final['conventional']['paper'] == 0.3911
    for a in ('bbo', 'pso'):
        assert 0.15 < final[a]['mean'] < conv          # tuned beats the conventional gains
        assert final[a]['paper_gains_in_our_model'] > 0
    assert 0.15 < final[BASELINE]['mean'] < conv and math.isnan(final[BASELINE]['paper'])
    gains = read(out, 'gains')
    assert [r['gain'] for r in gains] == list(GAIN_NAMES)
    for r, hi, pd in zip(gains, GAIN_UPPER, CONVENTIONAL_GAINS):
        assert r['conventional'] == pd and r['max'] == hi
        assert 0 <= r['bbo_mean'] <= hi and 0 <= r['pso_mean'] <= hi
    curve = read(out, 'convergence')
    for a in ('bbo', 'pso', BASELINE):
        best = [r[f'{a}_mean'] for r in curve]
        assert all(x >= y - 1e-12 for x, y in zip(best, best[1:])), 'best cost so far must not rise'
        assert best[0] <= conv + 1e-9                  # the conventional gains are in generation 0
    for table in ('repeatability', 'population', 'emigration', 'pso_c1c2', 'pso_w'):
        for r in read(out, table):
            for k, v in r.items():
                if isinstance(v, float) and ('mean' in k or k in ('min', 'max', 'avg')) and not k.startswith('paper'):
                    assert 0.15 < v < conv, (table, k, v)


def test_trajectories_and_responses(out):
    traj = read(out, 'trajectories')
    assert traj[0]['time_s'] == 0.0 and traj[-1]['time_s'] == pytest.approx(10.0)
    assert traj[0]['bbo_z_mean'] == pytest.approx(-1.0) and traj[0]['pso_phi_mean'] == pytest.approx(-0.7)
    assert all(np.isfinite(r['pso_log10_thrust']) for r in traj)
    for r in read(out, 'response'):
        assert r['overshoot'] >= 0 and 0 < r['rise_time_s'] <= r['settling_time_s'] <= 10
    runtime = {r['mode']: r for r in read(out, 'runtime')}
    assert runtime['sequential']['threads'] == 1 and runtime['sequential']['total_seconds'] > 0
    assert runtime['sequential']['others_cores'] >= 0 and runtime['parallel']['runs'] == Plan.quick().timing_pairs
    assert runtime['ratio sequential/parallel']['paper_seconds'] == pytest.approx(1505 / 930)
    # The smoke plan's timing is far too short to stand beside the paper's: the report says so.
    assert 'not comparable' in (out / 'REPORT.md').read_text().lower()
    per_run = read(out, 'response_runs')
    assert {r['algorithm'] for r in per_run} == {'bbo', 'pso', BASELINE}
    assert all(0 <= r['settling_time_s'] <= 10 for r in per_run)


def test_moo_numbers_are_plausible(out):
    for r in read(out, 'coverage') + read(out, 'coverage_seeds'):
        for k in ('coverage', 'paper_coverage', 'median', 'q1', 'q3'):
            if k in r:
                assert 0 <= r[k] <= 1, (k, r)
    hv = {r['algorithm']: r for r in read(out, 'hypervolume')}
    assert set(hv) == set(MOO)
    for r in hv.values():
        assert r['normalized_hv'] > 0 and r['hypervolume'] >= 0 and r['pareto_points'] >= 1
    for r in read(out, 'moo_ranksum'):
        assert 0 <= r['p_value'] <= r['p_holm'] <= 1 and r['better_holm'] in ('none', '–', r['a'], r['b'])
    knee = {r['quantity']: r for r in read(out, 'knee')}
    assert knee['cost']['conventional'] == pytest.approx(0.3931, abs=2e-3)
    assert knee['cost']['knee'] == pytest.approx(sum(knee[f'F_{n}']['knee'] for n in ('phi', 'theta', 'psi', 'z')))


def test_report_cites_every_file_and_gives_verdicts(out):
    text = (out / 'REPORT.md').read_text()
    for name in TABLES:
        assert f'({name}.csv)' in text, name
    for name in FIGURES:
        assert f'({name}.png)' in text, name
    for number in ('0.3911', '0.2701', '0.2646', '1505', '930', '0.0016'):
        assert number in text, number
    verdicts = re.findall(r'\| \*\*(holds|does not hold|inconclusive)\*\* \|', text)
    assert len(verdicts) == len(read(out, 'claims')) >= 15
    assert not re.search(r'\bnan\b', text, re.IGNORECASE)


def test_step_metrics_of_a_first_order_response():
    tau = 0.5
    t = np.linspace(0, 10, 100001)
    m = step_metrics(t, -np.exp(-t / tau))
    assert m.overshoot == 0.0
    assert m.rise_time == pytest.approx(tau * np.log(9), abs=1e-3)
    assert m.settling_time == pytest.approx(tau * np.log(50), abs=1e-3)
    under = step_metrics(t, -np.exp(-t) * np.cos(3 * t))
    assert under.overshoot == pytest.approx(np.max(-np.exp(-t) * np.cos(3 * t)), rel=1e-6)


def test_plan_shares_runs_and_counts_episodes():
    plan = Plan.full()
    runs = plan.runs()
    assert len(runs) == len(set(runs))
    assert plan.emigration_runs('linear') == plan.repeat_runs('bbo') == plan.population_runs('bbo', 50)
    assert plan.c1c2_runs(2.0, 2.0) == plan.inertia_runs(0.5) == plan.repeat_runs('pso')
    assert plan.trial_runs('bbo') == plan.repeat_runs('bbo')[:plan.trials]
    assert [r.seed for r in plan.moo_runs('nsbbo')] == list(range(plan.repeats))
    assert plan.episodes() == sum(r.budget for r in runs) + 2 * plan.timing_pairs * 32 * 30
    assert plan.baseline_runs() == [plan.run(BASELINE, i) for i in range(plan.repeats)]
    assert all(r in runs for size in POPULATION_SIZES for r in plan.baseline_population_runs(size))


def _rule(row, parts):
    """The verdict of a claims.csv row recomputed from its own columns (and its parts')."""
    kind = row['rule'].split(':')[0]
    if '[void: ' in row['rule']:
        return 'inconclusive'
    if kind == 'all of':
        mine = [p['verdict'] for p in parts if p['part_of'] == row['claim']]
        return 'holds' if all(v == 'holds' for v in mine) else 'does not hold' if 'does not hold' in mine \
            else 'inconclusive'
    above, below = row['margin'] > row['spread'], row['margin'] < -row['spread']
    significant = row['p_holm'] < ALPHA
    if kind == 'margin':
        return 'holds' if above else 'does not hold' if below else 'inconclusive'
    if kind == 'difference':
        return ('holds' if above else 'does not hold' if below else 'inconclusive') if significant else 'inconclusive'
    assert kind == 'sameness'
    return 'does not hold' if significant else 'holds' if above else 'inconclusive'


def test_claims_follow_the_one_rule_and_the_headline_counts_them(out):
    rows, parts = read(out, 'claims'), read(out, 'claim_parts')
    with open(out / 'claims.csv') as fh:
        assert fh.readline().strip().split(',')[:7] == CLAIM_COLUMNS
    for r in parts:
        assert r['verdict'] == _rule(r, []), r
    for r in rows:
        assert r['verdict'] in VERDICTS and r['verdict'] == _rule(r, parts), r
    text = (out / 'REPORT.md').read_text()
    counts = {v: sum(r['verdict'] == v for r in rows) for v in VERDICTS}
    assert (f'Of the paper\'s {len(rows)} claims, **{counts["holds"]} hold**, **{counts["does not hold"]} do not '
            f'hold** and **{counts["inconclusive"]} are inconclusive**') in text
    assert text.count('## The verdict rule') == 1


def test_baselines_paper_gains_and_configuration(out):
    baselines = read(out, 'baselines')
    assert {r['experiment'] for r in baselines} >= {'final_cost', 'repeatability', 'population', 'moo_runs'}
    plan = Plan.quick()
    assert {r['budget'] for r in baselines if r['experiment'] == 'population'} == \
        {size * plan.iterations for size in POPULATION_SIZES}
    assert all(r['seeds'] >= 2 for r in baselines)
    gains = {(r['gains'], r['axis']): r for r in read(out, 'paper_gains')}
    theta = gains[('paper_pso', 'theta')]
    assert theta['kp'] == 2.7624 and theta['kd'] == 10.0
    assert theta['slow_pole'] == pytest.approx(-0.284, abs=0.003) and theta['damping'] == 1.0
    assert theta['cost'] == pytest.approx(0.5095, abs=2e-3)            # worse than the conventional 0.393
    assert gains[('paper_bbo', 'z')]['cost'] == pytest.approx(0.734, abs=3e-3)
    assert math.isnan(theta['settling_time_s']) and theta['paper_settling_time_s'] == 1.5
    assert gains[('conventional', 'theta')]['pole_imag'] > 2.0
    config = read(out, 'configuration')
    sources = {(r['group'], r['item']): r['source'] for r in config}
    assert sources[('simulation', 'T (duration, s)')] == 'ours' and sources[('plant (Table II)', 'mass')] == 'paper'
    assert sources[('algorithm aggregate_bbo', 'population_size')] == 'ours (paper: 50)'   # the smoke plan
    assert all(s in ('paper', 'ours') or s.startswith('ours (paper: ') for s in sources.values())
    curve = read(out, 'cost_vs_duration')
    late = [r for r in curve if r['duration_s'] >= 8]
    assert max(r['conventional_integral'] for r in late) - min(r['conventional_integral'] for r in late) < 0.02
    text = (out / 'REPORT.md').read_text()
    assert '## Configuration' in text and 'the match is what fixes T' in text
    assert 'cannot both be right' in text


def test_the_reproduction_through_the_nodes_gives_the_same_tables(out, tmp_path):
    # As a user runs it: the command in a process of its own, its episodes on two pair processes.
    ros = tmp_path / 'ros'
    run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'reproduce', '--quick', '--backend', 'ros',
                          '--workers', '2', '--out', str(ros)], capture_output=True, text=True, timeout=patience(300))
    assert run.returncode == 0, run.stderr
    assert '10 lockstep episodes of 1170 drones through the simulator and controller nodes (2 pair processes' in \
        (ros / 'REPORT.md').read_text()
    timed = {'runtime.csv', 'claims.csv', 'claim_parts.csv'}   # the thread-timing experiment and its claim
    tables = sorted(p.name for p in out.glob('*.csv') if p.name not in timed)
    assert len(tables) > 20 and [n for n in tables if (ros / n).read_bytes() != (out / n).read_bytes()] == []


def test_a_reproduction_needs_at_least_one_worker(tmp_path):
    run = subprocess.run([sys.executable, '-m', 'dronetune_ros.cli', 'reproduce', '--quick', '--backend', 'ros',
                          '--workers', '0', '--out', str(tmp_path / 'r')], capture_output=True, text=True, timeout=patience(60))
    assert run.returncode == 2 and '--workers must be at least 1, got 0' in run.stderr
    assert not (tmp_path / 'r').exists()
