"""The one verdict rule on constructed cases: Holm, margins against the seed spread, sameness, parts."""
import inspect

import numpy as np
import pytest

from dronetune_ros.report import claims
from dronetune_ros.report.verdict import (ALPHA, DIFFERENCE, FAILS, HOLDS, INCONCLUSIVE, MARGIN, SAMENESS, VERDICTS,
                                          Evidence, above, all_of, decide, decide_all, holm, lower, paired_faster,
                                          same, single_run, statistic_above)

rng = np.random.default_rng(7)


def noisy(centre, n=10, sd=1e-4):
    return centre + sd * rng.standard_normal(n)


def verdict(e):
    return decide_all([e])[0].verdict


def test_holm_matches_a_hand_computed_example():
    # sorted: 0.005*4 = 0.02, 0.01*3 = 0.03, 0.03*2 = 0.06, 0.04*1 = 0.04 -> monotone 0.06
    assert holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    assert holm([0.04, 0.3]) == pytest.approx([0.08, 0.3])
    assert holm([0.9, 0.8]) == pytest.approx([1.0, 1.0])
    assert holm([0.6, 0.7, 0.1]).max() <= 1.0


def test_a_significant_spread_is_never_insensitive():
    # Four settings 0.4 % apart, well inside the 5 % tolerance, but with a noise far smaller: significant.
    groups = [noisy(0.2645 + 0.001 * k) for k in range(4)]
    e = same('insensitive', groups, 0.05, 'share', scale=0.2645)
    assert e.margin > e.spread                 # the spread is small against the tolerance ...
    assert e.p < 1e-4                          # ... but it is real
    assert verdict(e) == FAILS
    # The same settings with a noise that hides the differences: no significant spread, margin clear -> holds.
    wide = [noisy(0.2645 + 0.001 * k, sd=0.003) for k in range(4)]
    assert verdict(same('insensitive', wide, 0.05, 'share', scale=0.2645)) == HOLDS


def test_never_insensitive_on_random_cases():
    for case in range(30):
        local = np.random.default_rng(case)
        groups = [0.26 + local.normal(0.002 * local.integers(0, 3), 0.001, 8) for _ in range(3)]
        e = decide_all([same('insensitive', groups, 0.05, 'share', scale=0.26)])[0]
        if e.p_holm < ALPHA:
            assert e.verdict == FAILS


def test_a_margin_inside_the_seed_spread_is_inconclusive():
    per_seed = np.array([0.02, -0.01, 0.015, -0.02, 0.005, 0.01, -0.015, 0.0, 0.02, -0.005])
    assert verdict(single_run('one run', 0.002, per_seed)) == INCONCLUSIVE
    assert verdict(single_run('one run', -0.01, per_seed)) == INCONCLUSIVE
    assert verdict(single_run('one run', 0.05, per_seed)) == HOLDS
    assert verdict(single_run('one run', -0.05, per_seed)) == FAILS
    # A difference inside the spread is inconclusive even where a test would call it significant.
    e = Evidence('d', DIFFERENCE, 'r', margin=0.001, spread=0.01, p=1e-9)
    assert verdict(e) == INCONCLUSIVE


def test_difference_needs_a_significant_test_and_a_clear_margin():
    assert verdict(lower('A better', noisy(0.20), noisy(0.25))) == HOLDS
    assert verdict(lower('A better', noisy(0.25), noisy(0.20))) == FAILS
    few = lower('A better', [0.20, 0.21], [0.25, 0.26])      # two seeds: no test can be significant
    assert few.margin > few.spread and verdict(few) == INCONCLUSIVE


def test_a_difference_below_the_resolution_does_not_hold():
    # Overshoots 0.007 m apart, measured precisely: the 0.05 m difference the claim reads is absent.
    e = lower('less overshoot', noisy(0.060, sd=0.001), noisy(0.067, sd=0.001), 0.05, 'm')
    assert e.margin == pytest.approx(-0.043, abs=2e-3)
    assert verdict(e) == FAILS


def test_holm_across_the_report_can_change_a_verdict():
    a, b = np.array([0.20, 0.21, 0.22, 0.23, 0.26]), np.array([0.24, 0.25, 0.27, 0.28, 0.29])
    alone = decide_all([lower('A better', a, b)])[0]
    assert alone.p < ALPHA and alone.verdict == HOLDS
    crowd = decide_all([lower('A better', a, b)] + [Evidence(f'other {i}', DIFFERENCE, 'r', 0.0, 1.0, p=0.5)
                                                      for i in range(10)])[0]
    assert crowd.p_holm > ALPHA and crowd.verdict == INCONCLUSIVE


def test_parts_combine_by_all_of():
    yes = Evidence('y', MARGIN, 'r', margin=1.0, spread=0.1)
    no = Evidence('n', MARGIN, 'r', margin=-1.0, spread=0.1)
    unsure = Evidence('u', MARGIN, 'r', margin=0.0, spread=0.1)
    assert verdict(all_of('all', [yes, yes])) == HOLDS
    assert verdict(all_of('all', [yes, no, unsure])) == FAILS
    assert verdict(all_of('all', [yes, unsure])) == INCONCLUSIVE
    tested = decide_all([all_of('all', [lower('p1', noisy(0.2), noisy(0.3)), lower('p2', noisy(0.2), noisy(0.3))])])[0]
    assert tested.p_holm == max(part.p_holm for part in tested.parts)


def test_one_group_paired_and_bootstrap_builders():
    assert verdict(above('30 % better', noisy(0.45), 0.30)) == HOLDS
    assert verdict(above('30 % better', noisy(0.25), 0.30)) == FAILS
    assert verdict(paired_faster('faster', noisy(1.0, 20, 0.01), noisy(0.6, 20, 0.01))) == HOLDS
    assert verdict(paired_faster('faster', noisy(1.0, 20, 0.01), noisy(1.4, 20, 0.01))) == FAILS
    wide, flat = [noisy(0.2), noisy(0.3)], [noisy(0.25), noisy(0.251)]
    e = statistic_above('affects A more', wide + flat,
                        lambda a, b, c, d: np.abs(np.median(a, -1) - np.median(b, -1))
                        - np.abs(np.median(c, -1) - np.median(d, -1)))
    assert verdict(e) == HOLDS


def test_verdicts_are_exactly_the_three_words_and_unknown_kinds_fail():
    assert VERDICTS == ('holds', 'does not hold', 'inconclusive')
    with pytest.raises(ValueError, match='unknown kind'):
        decide(Evidence('x', 'vibes', 'r', 0.0, 0.0, p=0.5, p_holm=0.5))
    assert {SAMENESS, DIFFERENCE, MARGIN} <= {'sameness', 'difference', 'margin'}


def test_no_claim_decides_its_own_verdict():
    source = inspect.getsource(claims)
    for word in VERDICTS:
        assert f"'{word}'" not in source and f'"{word}"' not in source


def test_void_evidence_is_inconclusive_and_outside_the_holm_family():
    timing = paired_faster('faster', noisy(1.0, 20, 0.01), noisy(0.6, 20, 0.01), void='a busy machine')
    a, b = np.array([0.20, 0.21, 0.22, 0.23, 0.26]), np.array([0.24, 0.25, 0.27, 0.28, 0.29])
    decided = decide_all([timing, lower('A better', a, b)])
    assert decided[0].verdict == INCONCLUSIVE and np.isnan(decided[0].p_holm)
    assert decided[1].p_holm == pytest.approx(decided[1].p) and decided[1].verdict == HOLDS
