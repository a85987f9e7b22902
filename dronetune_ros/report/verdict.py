"""The one rule that decides every claim of the report: margin, seed spread, a test, Holm's correction.

Each claim is put as **evidence**: a ``margin`` (how far our runs land on the claim's side of its
threshold, in the claim's unit; negative = on the other side), its ``spread`` (the standard deviation
the margin shows across seeds) and, where a test applies, the p-value of the claim's test. All
p-values of the report are Holm-corrected together, then:

- ``difference`` ("A is better / faster / lower than B [by more than r]"): **holds** when the test of
  "the effect equals r" is significant and margin > spread; **does not hold** when it is significant
  and margin < -spread; otherwise **inconclusive**.
- ``sameness`` ("about the same", "insensitive", within r): **does not hold** when the test finds a
  difference (a significant spread is never "the same"); **holds** when it does not and
  margin > spread (the runs could have shown a difference of size r and did not); otherwise
  **inconclusive**.
- ``margin`` (no test applies: a single run, or a property of one set of runs): **holds** when
  margin > spread, **does not hold** when margin < -spread, **inconclusive** in between, where a single
  run's spread is the standard deviation of the same margin over the seeds.
- evidence that its own measurement disqualifies (``void``: a timing that is not comparable) is
  **inconclusive**, whatever its numbers.
- ``all of`` (a claim made of parts): holds when every part holds, does not hold when any part does
  not hold, inconclusive otherwise; its p is the largest of its parts' (an intersection-union test).

Locations are medians. Two groups are compared with the two-sided Mann-Whitney U test (one group shifted
by r for a difference claim), several settings with Kruskal-Wallis, paired runs with the Wilcoxon
signed-rank test, one group against a constant with the Wilcoxon signed-rank test, and any other statistic (a difference of
ranges) with the seed bootstrap, which also gives every spread.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from scipy.stats import kruskal, mannwhitneyu, wilcoxon

HOLDS, FAILS, INCONCLUSIVE = 'holds', 'does not hold', 'inconclusive'
VERDICTS = (HOLDS, FAILS, INCONCLUSIVE)
DIFFERENCE, SAMENESS, MARGIN, ALL = 'difference', 'sameness', 'margin', 'all of'
#: Family-wise error rate of the report (Holm).
ALPHA = 0.05
#: Reading resolution of every response claim: overshoot (m or rad) and times (s).
OVERSHOOT_RESOLUTION, TIME_RESOLUTION = 0.05, 0.5
#: "The same" for costs: within this share of the cost (the paper calls 2.1 % "almost the same").
COST_TOLERANCE = 0.05
#: Bootstrap resamples (the smallest bootstrap p is 1 / (BOOTSTRAP + 1)) and their seed.
BOOTSTRAP, BOOTSTRAP_SEED = 10_000, 12345


@dataclass(frozen=True)
class Evidence:
    """One claim (or part of one) put for the rule; ``p_holm`` and ``verdict`` are set by :func:`decide_all`."""

    claim: str
    kind: str
    rule: str                  # the threshold and the test, in words
    margin: float = math.nan
    spread: float = math.nan
    p: float | None = None     # the claim's test, uncorrected; None where no test applies
    statistic: str = ''
    seeds: str = ''
    unit: str = ''
    parts: tuple = ()
    void: str = ''             # why the measurement cannot decide the claim at all (e.g. a timing on a busy machine)
    p_holm: float = math.nan
    verdict: str = ''


def holm(p) -> np.ndarray:
    """Holm-Bonferroni adjusted p-values (step-down, monotone, capped at 1), in the input order."""
    p = np.asarray(p, dtype=float)
    order = np.argsort(p, kind='stable')
    scaled = (len(p) - np.arange(len(p))) * p[order]
    adjusted = np.empty_like(p)
    adjusted[order] = np.minimum(1.0, np.maximum.accumulate(scaled))
    return adjusted


def decide(e: Evidence) -> str:
    """The verdict of one piece of evidence whose ``p_holm`` (and parts' verdicts) are set."""
    if e.void:
        return INCONCLUSIVE
    if e.kind == ALL:
        verdicts = [part.verdict for part in e.parts]
        return HOLDS if all(v == HOLDS for v in verdicts) else FAILS if FAILS in verdicts else INCONCLUSIVE
    above, below = e.margin > e.spread, e.margin < -e.spread
    if e.kind == MARGIN:
        return HOLDS if above else FAILS if below else INCONCLUSIVE
    significant = e.p_holm < ALPHA
    if e.kind == DIFFERENCE:
        return (HOLDS if above else FAILS if below else INCONCLUSIVE) if significant else INCONCLUSIVE
    if e.kind == SAMENESS:
        return FAILS if significant else HOLDS if above else INCONCLUSIVE
    raise ValueError(f'unknown kind of claim {e.kind!r}')


def _tested(evidence) -> list:
    """Every piece of evidence with a test that can decide, parts included, in order (void evidence is not in
    the Holm family: it decides nothing)."""
    out = []
    for e in evidence:
        out += _tested(e.parts)
        if e.p is not None and e.kind != ALL and not e.void:
            out.append(e)
    return out


def decide_all(evidence: list) -> list:
    """Holm-correct every test of the report together, then decide parts and claims."""
    tested = _tested(evidence)
    adjusted = dict(zip(map(id, tested), holm([e.p for e in tested]))) if tested else {}

    def settle(e):
        parts = tuple(settle(part) for part in e.parts)
        p_holm = adjusted.get(id(e), math.nan)
        if e.kind == ALL:
            tested_parts = [part.p_holm for part in parts if not math.isnan(part.p_holm)]
            p_holm = max(tested_parts) if tested_parts else math.nan
        done = replace(e, parts=parts, p_holm=p_holm)
        return replace(done, verdict=decide(done))

    return [settle(e) for e in evidence]


# -- evidence builders ---------------------------------------------------------------------------

def _resample(groups, rng, n: int):
    """n bootstrap resamples of each group (seeds drawn with replacement within the group)."""
    return [np.asarray(g, dtype=float)[rng.integers(0, len(g), (n, len(g)))] for g in groups]


def bootstrap(groups, margin, n: int = BOOTSTRAP) -> tuple[float, float]:
    """(spread, p) of ``margin(*groups)`` under the seed bootstrap.

    ``margin`` takes one array per group, shaped [..., seeds], and reduces the last axis. The spread
    is the standard deviation of the resampled margins; p is twice the smaller share of resamples on
    either side of zero (at least 1 / (n + 1)): the test of "margin = 0".
    """
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    draws = np.asarray(margin(*_resample(groups, rng, n)), dtype=float)
    low, high = (np.sum(draws <= 0.0) + 1) / (n + 1), (np.sum(draws >= 0.0) + 1) / (n + 1)
    return float(draws.std(ddof=1)), float(min(1.0, 2.0 * min(low, high)))


def _median(x):
    return np.median(x, axis=-1)


def _seeds(*groups) -> str:
    sizes = sorted({len(g) for g in groups})
    return ' / '.join(map(str, sizes))


def _p(test) -> float:
    p = float(test.pvalue)
    return 1.0 if math.isnan(p) else p


def lower(claim: str, better, worse, threshold: float = 0.0, unit: str = '', scale: float = 1.0,
          what: str = '') -> Evidence:
    """Difference claim: ``better`` is lower than ``worse`` by more than ``threshold`` (in ``unit``).

    Values are per seed, lower is better; ``scale`` divides every difference (e.g. the pooled median,
    for a margin as a share of the cost). The test is Mann-Whitney U of ``better + threshold * scale``
    against ``worse``: "the effect equals the threshold".
    """
    a, b = np.asarray(better, dtype=float), np.asarray(worse, dtype=float)

    def margin(x, y):
        return (_median(y) - _median(x)) / scale - threshold

    spread, _ = bootstrap((a, b), margin)
    test = mannwhitneyu(a + threshold * scale, b, alternative='two-sided')
    return Evidence(claim, DIFFERENCE, f'lower by more than {threshold:g}{unit and " " + unit}{what}',
                    float(margin(a, b)), spread, _p(test), f'Mann-Whitney U = {float(test.statistic):g}',
                    _seeds(a, b), unit)


def same(claim: str, groups, tolerance: float, unit: str = '', scale: float = 1.0) -> Evidence:
    """Sameness claim: the groups' medians span at most ``tolerance`` (after dividing by ``scale``).

    Two groups are tested with Mann-Whitney U, more with Kruskal-Wallis.
    """
    groups = [np.asarray(g, dtype=float) for g in groups]

    def margin(*xs):
        medians = np.stack([_median(x) for x in xs])
        return tolerance - np.ptp(medians, axis=0) / scale

    spread, _ = bootstrap(groups, margin)
    pooled = np.concatenate(groups)
    if np.ptp(pooled) == 0.0:
        p, stat = 1.0, 'all values equal'
    elif len(groups) == 2:
        test = mannwhitneyu(*groups, alternative='two-sided')
        p, stat = _p(test), f'Mann-Whitney U = {float(test.statistic):g}'
    else:
        test = kruskal(*groups)
        p, stat = _p(test), f'Kruskal-Wallis H = {float(test.statistic):.3g}'
    return Evidence(claim, SAMENESS, f'medians within {tolerance:g}{unit and " " + unit}', float(margin(*groups)),
                    spread, p, stat, _seeds(*groups), unit)


def above(claim: str, values, threshold: float = 0.0, unit: str = '', what: str = '') -> Evidence:
    """Difference claim on one group: the per-seed ``values`` exceed ``threshold``; two-sided Wilcoxon
    signed-rank test of ``values - threshold`` (exact for few seeds)."""
    x = np.asarray(values, dtype=float)

    def margin(v):
        return _median(v) - threshold

    spread, _ = bootstrap((x,), margin)
    d = x - threshold
    test = wilcoxon(d) if np.any(d != 0) else None
    return Evidence(claim, DIFFERENCE, f'above {threshold:g}{unit and " " + unit}{what} (Wilcoxon signed-rank)',
                    float(margin(x)), spread, 1.0 if test is None else _p(test),
                    'all values on the threshold' if test is None else f'Wilcoxon W = {float(test.statistic):g}',
                    str(len(x)), unit)


def statistic_above(claim: str, groups, statistic, threshold: float = 0.0, unit: str = '',
                    what: str = '') -> Evidence:
    """Difference claim on any statistic of per-seed groups: ``statistic(*groups) > threshold``, seed bootstrap."""
    groups = [np.asarray(g, dtype=float) for g in groups]

    def margin(*xs):
        return statistic(*xs) - threshold

    spread, p = bootstrap(groups, margin)
    return Evidence(claim, DIFFERENCE, f'above {threshold:g}{unit and " " + unit}{what} (seed bootstrap)',
                    float(margin(*groups)), spread, p, f'bootstrap of {BOOTSTRAP:,} resamples',
                    _seeds(*groups), unit)


def statistic_within(claim: str, groups, statistic, tolerance: float, unit: str = '', what: str = '') -> Evidence:
    """Margin claim with no test: ``statistic(*groups) <= tolerance``, spread by the seed bootstrap."""
    groups = [np.asarray(g, dtype=float) for g in groups]

    def margin(*xs):
        return tolerance - statistic(*xs)

    spread, _ = bootstrap(groups, margin)
    return Evidence(claim, MARGIN, f'at most {tolerance:g}{unit and " " + unit}{what} (no test applies)',
                    float(margin(*groups)), spread, None, 'none', _seeds(*groups), unit)


def paired_faster(claim: str, slow, fast, unit: str = 'share', void: str = '') -> Evidence:
    """Difference claim on paired runs: ``fast`` takes less than ``slow``; margin = median ratio - 1."""
    a, b = np.asarray(slow, dtype=float), np.asarray(fast, dtype=float)

    def margin(x, y):  # resample pairs together: x and y are drawn with the same indices
        return _median(x / y) - 1.0

    rng = np.random.default_rng(BOOTSTRAP_SEED)
    idx = rng.integers(0, len(a), (BOOTSTRAP, len(a)))
    spread = float(np.std(margin(a[idx], b[idx]), ddof=1))
    test = wilcoxon(a, b) if np.any(a != b) else None
    return Evidence(claim, DIFFERENCE, 'ratio above 1 (Wilcoxon signed-rank, paired)', float(margin(a, b)), spread,
                    1.0 if test is None else _p(test),
                    'no difference' if test is None else f'Wilcoxon W = {float(test.statistic):g}',
                    str(len(a)), unit, void=void)


def single_run(claim: str, margin: float, per_seed, unit: str = '') -> Evidence:
    """Margin claim made on one run: its margin against the standard deviation of the same margin over the seeds."""
    per_seed = np.asarray(per_seed, dtype=float)
    spread = float(per_seed.std(ddof=1)) if per_seed.size > 1 else math.inf
    return Evidence(claim, MARGIN, 'one run (seed 0); spread = std of the margin over the seeds', float(margin),
                    spread, None, 'none', f'1 (spread from {per_seed.size})', unit)


def all_of(claim: str, parts) -> Evidence:
    """A claim made of parts."""
    parts = tuple(parts)
    return Evidence(claim, ALL, f'{len(parts)} parts', parts=parts,
                    seeds=_seeds_of(parts), statistic=f'{len(parts)} parts')


def _seeds_of(parts) -> str:
    return ' / '.join(dict.fromkeys(p.seeds for p in parts))


def rule_text() -> str:
    """The rule as REPORT.md states it, once, with its constants."""
    return '\n'.join([
        'Every claim below is decided by this one rule; no claim has a rule of its own.',
        '',
        f'- **Margin**: how far our runs land on the claim\'s side of its threshold, in the claim\'s unit '
        f'(negative: the other side). The threshold is the size the claim states (e.g. "more than 30 %"), '
        f'else the reading resolution: {OVERSHOOT_RESOLUTION} m or rad of overshoot and {TIME_RESOLUTION} s for '
        f'every response claim, 0 for "better" costs, {COST_TOLERANCE:.0%} of the cost for "the same" or '
        '"insensitive" costs. Locations are medians over the seeds.',
        f'- **Spread**: the standard deviation of the margin over {BOOTSTRAP:,} bootstrap resamples of the seeds; '
        'for a claim the paper made on one run, the standard deviation of the same margin over the seeds.',
        '- **Test**: two groups, two-sided Mann-Whitney U (for a difference claim, of "the effect equals the '
        'threshold"); several settings, Kruskal-Wallis; paired runs and one group against a constant, Wilcoxon '
        'signed-rank; any other statistic (a difference of ranges), the seed bootstrap. All p-values of the report form one family, **Holm-corrected** '
        f'(family-wise {ALPHA:.0%}).',
        '- A **difference** claim ("better", "faster", "more") **holds** when its test is significant and '
        'margin > spread, **does not hold** when its test is significant and margin < -spread, and is '
        '**inconclusive** otherwise.',
        '- A **sameness** claim ("about the same", "insensitive") **does not hold** when its test is significant '
        '(a significant spread is never "the same"), **holds** when it is not and margin > spread, and is '
        '**inconclusive** otherwise.',
        '- A **margin** claim (no test applies: a single run, or one set of runs against a bound) **holds** when '
        'margin > spread, **does not hold** when margin < -spread, and is **inconclusive** in between — so a '
        'single-run margin inside the seed spread is inconclusive.',
        '- Evidence its own measurement disqualifies (a timing marked not comparable under Run time) is '
        '**inconclusive**, whatever its numbers.',
        '- A claim made of parts holds when every part holds, does not hold when any part does not, and is '
        'inconclusive otherwise (its p is the largest of its parts\').',
    ])
