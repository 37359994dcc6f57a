"""The rank of the order statistic that estimates a percentile: one rule for every study.

``design_loads`` (percentiles, the 95/95 bound) and ``landing_dispersion`` (CEP, miss
percentiles) estimate percentile p of N values by the order statistic ``x_(ceil(p N))``.
"""

from fractions import Fraction
import math


def order_index(fraction: Fraction, n: int) -> int:
    """1-based rank ``k = ceil(p N)`` of the order statistic that estimates percentile p.

    ``fraction`` is exact (a :class:`~fractions.Fraction`, e.g. ``Fraction('99.9') / 100``),
    so ``ceil`` never lands one rank off through rounding.
    """
    return min(max(math.ceil(Fraction(fraction) * n), 1), n)
