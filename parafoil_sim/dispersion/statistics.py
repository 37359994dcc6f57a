"""The statistics an airdrop planner signs: where the loads land around the target.

Two families of radii, both distribution-free (order statistics only, the percentile rule of
:func:`parafoil_sim.order_statistics.order_index`: ``x_(ceil(p N))``):

- **Miss distance**: the distance of each landing from the target; ``miss_median_m``,
  ``miss_p90_m``, ``miss_max_m`` and ``fraction_within_m`` (the share of landings within each
  radius of the target) are of it. This is what a drop zone's accuracy requirement reads.
- **Circular error probable** about the mean point of impact (MPI, the mean landing point):
  ``cep50_m`` and ``cep90_m`` are the radii of the circles centred on the MPI that hold 50 %
  and 90 % of the landings. It measures the scatter alone; the MPI's offset from the target
  (``mean_east_m``, ``mean_north_m``) is the bias. A system with a small CEP and a large bias
  lands consistently in the wrong place, which the miss statistics show and the CEP does not.

For a circular normal scatter of standard deviation sigma per axis about the MPI, CEP50 =
sigma sqrt(2 ln 2) = 1.1774 sigma and CEP90 = sigma sqrt(2 ln 10) = 2.1460 sigma (the tests
hold the estimates to these).
"""

from dataclasses import asdict, dataclass
from fractions import Fraction

import numpy as np

from ..order_statistics import order_index

#: The radii of ``fraction_within_m``, m.
RADII_M: tuple[int, ...] = (25, 50, 100, 250)


@dataclass(frozen=True)
class LandingStatistics:
    """Miss and scatter of a set of landings around a target; every distance in metres."""

    samples: int
    cep50_m: float
    cep90_m: float
    miss_median_m: float
    miss_p90_m: float
    miss_max_m: float
    mean_east_m: float
    mean_north_m: float
    #: radius (m) -> share of the landings within it of the target (on the circle counts).
    fraction_within_m: dict[int, float]

    def as_dict(self) -> dict:
        """The JSON form: ``fraction_within_m`` keyed by the radius as a string."""
        return {
            **asdict(self),
            'fraction_within_m': {str(r): f for r, f in self.fraction_within_m.items()},
        }


def _quantile(sorted_values: np.ndarray, fraction: Fraction) -> float:
    return float(sorted_values[order_index(fraction, len(sorted_values)) - 1])


def landing_statistics(
    east_m: np.ndarray, north_m: np.ndarray, radii_m: tuple[int, ...] = RADII_M
) -> LandingStatistics:
    """Statistics of landings at ``(east_m, north_m)``, metres from the target."""
    east = np.asarray(east_m, dtype=float)
    north = np.asarray(north_m, dtype=float)
    if east.shape != north.shape or east.ndim != 1 or east.size == 0:
        raise ValueError(f'landings must be two equal 1-D arrays, got {east.shape}, {north.shape}')
    if not (np.isfinite(east).all() and np.isfinite(north).all()):
        raise ValueError('a landing point is not finite')
    miss = np.sort(np.hypot(east, north))
    mean_east, mean_north = float(east.mean()), float(north.mean())
    scatter = np.sort(np.hypot(east - mean_east, north - mean_north))
    return LandingStatistics(
        samples=int(east.size),
        cep50_m=_quantile(scatter, Fraction(1, 2)),
        cep90_m=_quantile(scatter, Fraction(9, 10)),
        miss_median_m=_quantile(miss, Fraction(1, 2)),
        miss_p90_m=_quantile(miss, Fraction(9, 10)),
        miss_max_m=float(miss[-1]),
        mean_east_m=mean_east,
        mean_north_m=mean_north,
        fraction_within_m={
            int(r): float(np.count_nonzero(miss <= r)) / miss.size for r in radii_m
        },
    )
