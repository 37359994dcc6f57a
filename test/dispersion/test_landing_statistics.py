"""Landing statistics against hand-counted cases and the circular normal's closed forms."""

import math

import numpy as np
import pytest

from parafoil_sim.dispersion.statistics import landing_statistics


def test_four_landings_counted_by_hand():
    # misses 5, 0, 5, 10; mean point (1.5, 2), scatter radii 2.5, 2.5, 7.5, 7.5
    s = landing_statistics(np.array([3.0, 0.0, -3.0, 6.0]), np.array([4.0, 0.0, -4.0, 8.0]),
                           radii_m=(4, 5, 25))  # fmt: skip
    assert s.samples == 4
    assert (s.miss_median_m, s.miss_p90_m, s.miss_max_m) == (5.0, 10.0, 10.0)
    assert (s.mean_east_m, s.mean_north_m) == (1.5, 2.0)
    assert (s.cep50_m, s.cep90_m) == (2.5, 7.5)
    assert s.fraction_within_m == {4: 0.25, 5: 0.75, 25: 1.0}
    assert s.as_dict()['fraction_within_m'] == {'4': 0.25, '5': 0.75, '25': 1.0}


def test_circular_normal_closed_forms():
    """CEP50 = sigma sqrt(2 ln 2), CEP90 = sigma sqrt(2 ln 10) about the mean point, and
    P(miss <= R) = 1 - exp(-R^2 / (2 sigma^2)) about a target at the centre."""
    rng = np.random.default_rng(7)
    n, sigma = 200_000, 20.0
    east, north = rng.normal(0.0, sigma, n), rng.normal(0.0, sigma, n)
    centred = landing_statistics(east, north)
    biased = landing_statistics(east + 30.0, north - 10.0)
    for s in (centred, biased):
        assert s.cep50_m == pytest.approx(sigma * math.sqrt(2 * math.log(2)), rel=0.01)
        assert s.cep90_m == pytest.approx(sigma * math.sqrt(2 * math.log(10)), rel=0.01)
    assert biased.mean_east_m == pytest.approx(30.0, abs=0.3)
    assert biased.mean_north_m == pytest.approx(-10.0, abs=0.3)
    assert centred.miss_median_m == pytest.approx(centred.cep50_m, rel=0.01)
    assert biased.miss_median_m > 1.3 * biased.cep50_m  # the bias shows in the miss only
    for radius, share in centred.fraction_within_m.items():
        expected = 1.0 - math.exp(-(radius**2) / (2 * sigma**2))
        assert share == pytest.approx(expected, abs=0.005), radius  # 4 sigma of binomial noise


@pytest.mark.parametrize(
    'east,north', [([], []), ([1.0, 2.0], [1.0]), ([math.nan], [0.0]), ([[1.0]], [[1.0]])]
)
def test_bad_landings_refused(east, north):
    with pytest.raises(ValueError):
        landing_statistics(np.array(east), np.array(north))
