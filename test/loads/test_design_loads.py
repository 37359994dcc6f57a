"""design_loads: statistics against known answers, the 95/95 order statistic, exceedance
coverage, refusals; in process and as the installed executable."""

import csv
from fractions import Fraction
import json
import math
import os
import subprocess

from design_loads_refusals import assert_config_refused
import numpy as np
from paths import REPO
import pytest
from scipy import stats

from parafoil_sim.loads import design_loads
from parafoil_sim.loads.config import config_from_mapping, ConfigError, load_config
from parafoil_sim.loads.statistics import exceedance, percentile, tolerance_rank
from parafoil_sim.model.batch import peak_forces


def mass_study(mean, std):
    return config_from_mapping({'inputs': {'load_mass_kg': {'normal': [mean, std]}}})


def force_at_mass(mass_kg):
    return float(peak_forces(np.array([[mass_kg]]), names=['load_mass_kg']).peak_force_n[0])


def test_percentiles_of_a_normal_input_against_the_exact_quantile():
    """Only the mass varies, normal(200, 4): the force rises monotonically (and nearly
    linearly) with it, so its p-quantile is exactly F(200 + z_p 4)."""
    result = design_loads.run_design_loads(mass_study(200.0, 4.0), samples=20000, seed=7)
    slope = (force_at_mass(201.0) - force_at_mass(199.0)) / 2.0
    for key, p in (('50', 0.5), ('90', 0.9), ('99', 0.99)):
        z = stats.norm.ppf(p)
        exact = force_at_mass(200.0 + z * 4.0)
        linear = force_at_mass(200.0) + slope * z * 4.0
        assert linear == pytest.approx(exact, rel=2e-3)  # "nearly linear"
        iv = result.percentiles[key]
        assert iv.ci95_low < iv.value < iv.ci95_high
        half_width = 0.5 * (iv.ci95_high - iv.ci95_low)
        assert abs(iv.value - exact) < 4.0 * half_width, (key, iv, exact)
        assert iv.value == pytest.approx(exact, rel=5e-3)
    assert np.mean(result.peak_force_n) == pytest.approx(force_at_mass(200.0), rel=1e-3)


@pytest.mark.parametrize('n,rank', [(59, 59), (92, 92), (93, 92), (124, 122), (153, 150)])
def test_tolerance_rank_is_wilks_order_statistic(n, rank):
    """Wilks' one-sided 95/95 sample sizes: 59 (largest), 93 (2nd), 124 (3rd), 153 (4th)."""
    assert tolerance_rank(n) == rank
    assert stats.binom.cdf(rank - 1, n, 0.95) >= 0.95
    assert stats.binom.cdf(rank - 2, n, 0.95) < 0.95


def test_tolerance_rank_needs_59_samples():
    with pytest.raises(ValueError, match='59'):
        tolerance_rank(58)


def test_tolerance_bound_covers_the_95th_percentile_in_95_percent_of_samples():
    rng = np.random.default_rng(11)
    n, runs = 100, 4000
    k = tolerance_rank(n)
    draws = np.sort(rng.uniform(size=(runs, n)), axis=1)
    covered = np.mean(draws[:, k - 1] >= 0.95)
    exact = 1.0 - stats.binom.cdf(k - 1, n, 0.95)  # P(x_(k) < q95) = P(Bin(n, .95) >= k)
    assert covered == pytest.approx(1.0 - exact, abs=0.015)
    assert covered > 0.94


def test_exact_bootstrap_interval_matches_resampling():
    """The closed-form bootstrap interval is what many resamples give (ranks to +-1)."""
    rng = np.random.default_rng(5)
    n, k = 400, math.ceil(0.9 * 400)
    x = np.sort(rng.lognormal(size=n))
    iv = percentile(x, Fraction(9, 10))
    resampled_ranks = np.sort(rng.integers(0, n, size=(20000, n)), axis=1)[:, k - 1]
    low, high = np.quantile(resampled_ranks, [0.025, 0.975], method='inverted_cdf')
    assert abs(np.searchsorted(x, iv.ci95_low) - low) <= 1
    assert abs(np.searchsorted(x, iv.ci95_high) - high) <= 1
    assert iv.value == x[k - 1]


def test_exceedance_interval_covers_the_true_probability():
    """Mass normal(200, 4); the limit is the force at 204 kg, so P(exceed) = 1 - Phi(1)."""
    config = mass_study(200.0, 4.0)
    limit = force_at_mass(204.0)
    truth = stats.norm.sf(1.0)
    runs, covered = 40, 0
    for seed in range(runs):
        result = design_loads.run_design_loads(config, samples=300, seed=seed, limit_load_n=limit)
        p = result.exceedance_probability
        covered += p.ci95_low <= truth <= p.ci95_high
    # Clopper-Pearson covers with at least 95 %: fewer than this happens with p < 0.001
    assert covered >= stats.binom.ppf(0.001, runs, 0.95)


def test_exceedance_at_the_edges():
    values = np.arange(100.0)
    assert exceedance(values, 1000.0).value == 0.0 and exceedance(values, 1000.0).ci95_low == 0
    top = exceedance(values, -1.0)
    assert top.value == 1.0 and top.ci95_high == 1.0
    assert exceedance(values, 1000.0).ci95_high == pytest.approx(1 - 0.025 ** (1 / 100))


# --- the intervals against their definitions, computed independently ----------------------
# Exact integer arithmetic (math.comb) or scipy's binomtest root finder, never beta.ppf or
# binom.sf as statistics.py uses them, so a wrong level (alpha for alpha / 2) or an order
# statistic one rank off fails at the printed digit.


def _binomial_tail_at_least(k, n, j):
    """P(Binomial(n, j / n) >= k) as an exact fraction, numerator over n^n."""
    return Fraction(
        sum(math.comb(n, i) * j**i * (n - j) ** (n - i) for i in range(k, n + 1)), n**n
    )


def _smallest(condition, n):
    """Smallest j in 1..n with condition(j), condition increasing in j (bisection)."""
    lo, hi = 1, n
    while lo < hi:
        mid = (lo + hi) // 2
        lo, hi = (lo, mid) if condition(mid) else (mid + 1, hi)
    return lo


@pytest.mark.parametrize('n', [60, 100, 257, 1000])
@pytest.mark.parametrize('key', ['50', '90', '99', '99.9'])
def test_percentile_and_its_interval_are_their_order_statistic_definitions(n, key):
    """The value is numpy's inverse empirical CDF; the interval the 2.5 % and 97.5 % points of
    the bootstrap distribution of x*_(k), P*(x*_(k) <= x_(j)) = P(Bin(N, j / N) >= k), in
    exact arithmetic."""
    x = np.sort(np.random.default_rng(n).lognormal(size=n))
    p = Fraction(key) / 100
    iv = percentile(x, p)
    assert iv.value == np.quantile(x, float(p), method='inverted_cdf')
    k = math.ceil(p * n)
    low = _smallest(lambda j: _binomial_tail_at_least(k, n, j) >= Fraction(1, 40), n)
    high = _smallest(lambda j: _binomial_tail_at_least(k, n, j) >= Fraction(39, 40), n)
    assert (iv.ci95_low, iv.ci95_high) == (x[low - 1], x[high - 1]), (k, low, high)


@pytest.mark.parametrize('n', [59, 60, 92, 93, 100, 123, 124, 153, 300, 400, 1000])
def test_tolerance_rank_is_its_definition_in_exact_arithmetic(n):
    """k the smallest with P(Bin(N, 0.95) <= k - 1) >= 0.95: sum C(N, i) 19^i / 20^N."""

    def covered(k):
        return Fraction(sum(math.comb(n, i) * 19**i for i in range(k)), 20**n) >= Fraction(19, 20)

    assert tolerance_rank(n) == _smallest(covered, n)


def test_the_95_95_bound_is_the_order_statistic_of_that_rank():
    result = design_loads.run_design_loads(mass_study(200.0, 4.0), samples=400, seed=2)
    k = tolerance_rank(400)
    assert result.tolerance_rank == k == 388  # in exact arithmetic, as the test above
    assert result.tolerance_bound_95_95_n == np.sort(result.peak_force_n)[k - 1]


@pytest.mark.parametrize(
    'exceeding, n',
    [(0, 100), (1, 100), (5, 300), (150, 300), (299, 300), (300, 300), (5780, 100_000)],
)
def test_exceedance_interval_is_the_exact_clopper_pearson_interval(exceeding, n):
    """Against scipy's binomtest (roots of the binomial tails by brentq), not beta.ppf."""
    values = np.where(np.arange(n) < exceeding, 2.0, 0.0)
    iv = exceedance(values, 1.0)
    expected = stats.binomtest(exceeding, n).proportion_ci(0.95, method='exact')
    assert iv.value == exceeding / n
    assert iv.ci95_low == pytest.approx(expected.low, rel=1e-9, abs=1e-12)
    assert iv.ci95_high == pytest.approx(expected.high, rel=1e-9, abs=1e-12)


def test_same_seed_same_sample():
    config = mass_study(200.0, 4.0)
    a = design_loads.run_design_loads(config, samples=500, seed=3)
    b = design_loads.run_design_loads(config, samples=500, seed=3)
    np.testing.assert_array_equal(a.peak_force_n, b.peak_force_n)


@pytest.mark.parametrize(
    'document,needle',
    [
        ({'inputs': {'wing_span_m': {'normal': [1, 1]}}}, 'wing_span_m'),
        ({'inputs': {'load_mass_kg': {'gauss': [200, 1]}}}, 'gauss'),
        ({'inputs': {'load_mass_kg': {'normal': [200]}}}, 'load_mass_kg'),
        ({'inputs': {'load_mass_kg': {'normal': [200, 0]}}}, 'std'),
        ({'inputs': {'load_mass_kg': {'normal': [200, 'x']}}}, 'load_mass_kg'),
        ({'inputs': {'load_mass_kg': {'uniform': [300, 200]}}}, 'low'),
        ({'inputs': {'load_mass_kg': {'triangular': [1, 5, 4]}}}, 'mode'),
        ({'inputs': {'load_mass_kg': {'lognormal': [5, -1]}}}, 'sigma'),
        ({'inputs': {'deploy_angle_deg': {'normal': [80, 5]}}}, '0.0228'),
        ({'inputs': {'load_mass_kg': {'normal': [200, 4]}}, 'fixed': {'load_mass_kg': 3}}, 'both'),
        (
            {'inputs': {'load_mass_kg': {'normal': [200, 4]}}, 'fixed': {'canopy_area_m2': -1}},
            'canopy_area_m2',
        ),
        ({'inputs': {'load_mass_kg': {'normal': [200, 4]}}, 'fixd': {}}, 'fixd'),
        ({'inputs': {}}, 'inputs'),
        ({'inputs': {'load_mass_kg': {'normal': [200, 4]}}, 'samples': 10.5}, 'samples'),
        ({'inputs': {'load_mass_kg': {'normal': [200, 4]}}, 'limit_load_n': -3}, 'limit_load_n'),
    ],
)
def test_bad_config_is_refused_with_exit_2_and_nothing_written(tmp_path, capsys, document, needle):
    assert_config_refused(tmp_path, capsys, document, needle)


def test_outside_probability_is_named():
    # angle bound is [-90, 90] deg: normal(80, 5) puts P(Z > 2) = 0.02275 above 90
    with pytest.raises(ConfigError, match=r'deploy_angle_deg.*0\.0228'):
        config_from_mapping({'inputs': {'deploy_angle_deg': {'normal': [80.0, 5.0]}}})
    # truncated inside the bound it is accepted
    config_from_mapping({'inputs': {'deploy_angle_deg': {'truncnorm': [80.0, 5.0, 60.0, 90.0]}}})


@pytest.mark.parametrize(
    'options,needle',
    [
        (['--samples', '58'], '59'),
        (['--samples', 'many'], '--samples'),
        (['--seed', '-1'], '--seed'),
        (['--limit-load-n', '-5'], '--limit-load-n'),
        (['--limit-load-n', 'nan'], '--limit-load-n'),
        (['--config', 'no/such.yaml'], 'no/such.yaml'),
    ],
)
def test_bad_options_are_refused(tmp_path, capsys, options, needle):
    out = tmp_path / 'out'
    assert design_loads.main([*options, '--out', str(out)]) == 2
    assert needle in capsys.readouterr().err
    assert not out.exists()


def test_yaml_syntax_error_is_one_line(tmp_path, capsys):
    config = tmp_path / 'bad.yaml'
    config.write_text('inputs: {load_mass_kg: [\n')
    assert design_loads.main(['--config', str(config), '--out', str(tmp_path / 'o')]) == 2
    assert 'bad.yaml' in capsys.readouterr().err
    assert not (tmp_path / 'o').exists()


# --- the installed executable -------------------------------------------------------------


def run(venv_bin, *args):
    return subprocess.run(
        [os.path.join(venv_bin, 'design_loads'), *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
    )


def test_installed_design_loads_writes_its_results_once(venv_bin, tmp_path):
    out = tmp_path / 'loads'
    done = run(venv_bin, '--samples', '300', '--seed', '4', '--out', str(out), '--json')
    assert done.returncode == 0, done.stderr
    record = json.loads(done.stdout)
    assert record == json.loads((out / 'loads.json').read_text())
    for key in (
        'samples',
        'seed',
        'mean_n',
        'std_n',
        'percentiles',
        'tolerance_bound_95_95_n',
        'limit_load_n',
        'exceedance_probability',
        'evaluations',
        'seconds',
    ):
        assert key in record, key
    assert set(record['percentiles']) == {'50', '90', '99', '99.9'}
    k = next(k for k in range(1, 301) if stats.binom.cdf(k - 1, 300, 0.95) >= 0.95)
    assert record['samples'] == 300 and record['tolerance_bound_order_statistic'] == k
    rows = list(csv.DictReader((out / 'loads.csv').open()))
    assert len(rows) == 300
    assert set(rows[0]) >= {'load_mass_kg', 'deploy_speed_mps', 'peak_force_n'}
    peaks = sorted(float(r['peak_force_n']) for r in rows)
    assert record['tolerance_bound_95_95_n'] == pytest.approx(peaks[k - 1], rel=1e-8)
    assert (out / 'loads.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    again = run(venv_bin, '--samples', '300', '--out', str(out))
    assert again.returncode == 2 and 'already holds results' in again.stderr
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before


def test_installed_bad_config_exit_2(venv_bin, tmp_path):
    config = tmp_path / 'c.yaml'
    # P(load < 1 kg, its lower bound) = Phi(-1) = 0.159; on a 0.5 m^2 canopy (wing loading)
    config.write_text(
        'inputs:\n  load_mass_kg: {normal: [2.0, 1.0]}\nfixed:\n  canopy_area_m2: 0.5\n'
    )
    done = run(venv_bin, '--config', str(config), '--out', str(tmp_path / 'o'))
    assert done.returncode == 2 and 'load_mass_kg' in done.stderr and '0.159' in done.stderr
    assert 'Traceback' not in done.stderr and not (tmp_path / 'o').exists()


# --- the shipped case, as docs/design_loads.md prints it ----------------------------------


def _grouped(value: float) -> str:
    """``10 640.8``: one decimal, thousands grouped by a space from five digits on."""
    text = f'{value:,.1f}' if abs(value) >= 10_000 else f'{value:.1f}'
    return text.replace(',', ' ')


def test_docs_table_of_the_shipped_case_to_the_printed_digit():
    docs = (REPO / 'docs' / 'design_loads.md').read_text(encoding='utf-8')
    config = load_config(REPO / 'config' / 'design_loads.yaml')
    result = design_loads.run_design_loads(
        config, config.samples, config.seed, config.limit_load_n
    )
    for key, iv in result.percentiles.items():
        row = (
            f'| {key} % | {_grouped(iv.value)} N | {_grouped(iv.ci95_low)} to '
            f'{_grouped(iv.ci95_high)} N |'
        )
        assert row in docs, row
    p = result.exceedance_probability
    peaks = result.peak_force_n
    text = ' '.join(docs.split())  # the paragraph, line breaks as spaces
    for phrase in (
        f'95/95 upper tolerance bound {_grouped(result.tolerance_bound_95_95_n)} N',
        f'(order statistic {result.tolerance_rank:,} of {result.samples:,})'.replace(',', ' '),
        f'P(peak > {result.limit_load_n / 1000:g} kN) = {p.value:.3g}',
        f'({p.ci95_low:.3g} to {p.ci95_high:.3g}, Clopper-Pearson)',
        f'mean {np.mean(peaks):.1f} N, std {np.std(peaks, ddof=1):.1f} N',
    ):
        assert phrase in text, phrase
