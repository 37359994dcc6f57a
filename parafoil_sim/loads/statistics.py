"""The statistics of a design-load sample: percentiles, tolerance bound, exceedance.

All three are distribution-free: they use the order statistics of the sample only.

- **Percentile** ``p``: the order statistic ``x_(k)``, ``k = ceil(p N)`` (the inverse of the
  empirical distribution, numpy's ``inverted_cdf``).
- **Its 95 % interval: the exact bootstrap.** A bootstrap resample's k-th order statistic is
  at most ``x_(j)`` when at least k of its N draws are among the j smallest values, and that
  count is Binomial(N, j / N). So the bootstrap distribution of the percentile,
  ``P*(x*_(k) <= x_(j)) = P(Binomial(N, j / N) >= k)``, is known exactly: the interval is the
  2.5 % and 97.5 % points of it, what a percentile bootstrap gives with infinitely many
  resamples (no resampling noise, no N x B array for a million samples).
- **One-sided 95/95 tolerance bound** (Wilks): the k-th order statistic with k the smallest
  integer such that ``P(Binomial(N, 0.95) < k) >= 0.95``; then at least 95 % of the
  population lies below ``x_(k)`` with 95 % confidence, whatever the distribution. It needs
  N >= 59 (k = N = 59 there; k = N - 1 from N = 93, N - 2 from N = 124).
- **Exceedance probability** of a limit load: the fraction of peaks above it, with the
  Clopper-Pearson interval (exact, at least 95 % coverage for every true probability).
"""

from dataclasses import dataclass
from fractions import Fraction

import numpy as np
from scipy import stats

from ..order_statistics import order_index

#: The percentiles reported, as the keys of ``loads.json``.
PERCENTILES: tuple[str, ...] = ('50', '90', '99', '99.9')
CONFIDENCE = 0.95
TOLERANCE_COVERAGE = 0.95
#: Smallest sample for the one-sided 95/95 bound (1 - 0.95^N >= 0.95).
MIN_TOLERANCE_SAMPLES = 59


@dataclass(frozen=True)
class Interval:
    """An estimate with its 95 % interval."""

    value: float
    ci95_low: float
    ci95_high: float


def percentile_fraction(key: str) -> Fraction:
    """``'99.9'`` -> 999/1000."""
    return Fraction(key) / 100


def percentile(sorted_values: np.ndarray, fraction: Fraction) -> Interval:
    """Percentile ``fraction`` of a sorted sample with its exact-bootstrap 95 % interval."""
    n = len(sorted_values)
    k = order_index(fraction, n)
    alpha = 1.0 - CONFIDENCE

    def bootstrap_cdf(j: int) -> float:  # P*(x*_(k) <= x_(j))
        return float(stats.binom.sf(k - 1, n, j / n))

    low = _smallest_rank(bootstrap_cdf, 0.5 * alpha, n)
    high = _smallest_rank(bootstrap_cdf, 1.0 - 0.5 * alpha, n)
    return Interval(
        value=float(sorted_values[k - 1]),
        ci95_low=float(sorted_values[low - 1]),
        ci95_high=float(sorted_values[high - 1]),
    )


def _smallest_rank(cdf, level: float, n: int) -> int:
    """Smallest j in 1..N with ``cdf(j) >= level`` (cdf increasing in j), by bisection."""
    lo, hi = 1, n
    while lo < hi:
        mid = (lo + hi) // 2
        if cdf(mid) >= level:
            hi = mid
        else:
            lo = mid + 1
    return lo


def tolerance_rank(
    n: int, coverage: float = TOLERANCE_COVERAGE, confidence: float = CONFIDENCE
) -> int:
    """Rank k of the one-sided distribution-free upper tolerance bound ``x_(k)``.

    The smallest k with ``P(Binomial(n, coverage) < k) >= confidence``, i.e.
    ``binom.cdf(k - 1, n, coverage) >= confidence``. Raises ValueError when even k = n is
    not enough (n < 59 for 95/95).
    """
    if n < 1 or stats.binom.cdf(n - 1, n, coverage) < confidence:
        raise ValueError(
            f'{n} samples are too few for a {coverage:.0%}/{confidence:.0%} tolerance bound '
            f'(at least {MIN_TOLERANCE_SAMPLES} for 95/95)'
        )
    return _smallest_rank(lambda k: float(stats.binom.cdf(k - 1, n, coverage)), confidence, n)


def exceedance(values: np.ndarray, limit: float) -> Interval:
    """Fraction of ``values`` above ``limit`` with its Clopper-Pearson 95 % interval."""
    n = len(values)
    x = int(np.count_nonzero(values > limit))
    alpha = 1.0 - CONFIDENCE
    low = 0.0 if x == 0 else float(stats.beta.ppf(0.5 * alpha, x, n - x + 1))
    high = 1.0 if x == n else float(stats.beta.ppf(1.0 - 0.5 * alpha, x + 1, n - x))
    return Interval(value=x / n, ci95_low=low, ci95_high=high)
