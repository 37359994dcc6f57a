"""The one distribution module: each kind's inverse CDF against its closed form, the
truncation at an input's bounds, the refusal beyond 1e-6 and the redraw of rare draws."""

import math

import numpy as np
import pytest

from parafoil_sim.cli import ConfigError
from parafoil_sim.distributions import InputDistribution, Kind, parse_input, parse_scatter

U = np.array([0.001, 0.1, 0.5, 0.9, 0.999])
# Standard normal quantiles of U (Abramowitz and Stegun, Table 26.5).
Z = np.array([-3.090232, -1.281552, 0.0, 1.281552, 3.090232])


@pytest.mark.parametrize(
    'name, entry, expected',
    [
        ('load_mass_kg', {'uniform': [1000.0, 4000.0]}, 1000.0 + 3000.0 * U),
        ('load_mass_kg', {'normal': [200.0, 4.0]}, 200.0 + 4.0 * Z),
        ('lambda_initial', {'lognormal': [math.log(5.0), 0.15]}, 5.0 * np.exp(0.15 * Z)),
        (
            'deploy_angle_deg',
            {'triangular': [0.0, 3.0, 10.0]},
            np.where(U < 0.3, np.sqrt(U * 10.0 * 3.0), 10.0 - np.sqrt((1 - U) * 10.0 * 7.0)),
        ),
    ],
)
def test_ppf_is_the_closed_form_inverse_cdf(name, entry, expected):
    item = parse_input(name, entry)
    np.testing.assert_allclose(item.ppf(U), expected, rtol=1e-6)


def test_truncnorm_ppf_stays_in_its_cut_and_is_symmetric():
    item = parse_input('deploy_speed_mps', {'truncnorm': [40.0, 2.0, 34.0, 46.0]})
    x = item.ppf(np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(x, [34.0, 40.0, 46.0], rtol=1e-12)
    # the cut at +-3 sigma: F(mean + 2 sigma) = (Phi(2) - Phi(-3)) / (Phi(3) - Phi(-3))
    phi = lambda z: 0.5 * math.erfc(-z / math.sqrt(2.0))  # noqa: E731
    u = (phi(2.0) - phi(-3.0)) / (phi(3.0) - phi(-3.0))
    assert item.ppf(np.array([u]))[0] == pytest.approx(44.0, rel=1e-9)


def test_refused_beyond_one_in_a_million_outside_and_accepted_below():
    # deploy speed >= 10 m/s: normal(15, 1) puts Phi(-5) = 2.9e-7 below, normal(14, 1) 3.2e-5
    parse_input('deploy_speed_mps', {'normal': [15.0, 1.0]})
    with pytest.raises(ConfigError, match=r'deploy_speed_mps: normal\(mean=14, std=1\) m/s puts'):
        parse_input('deploy_speed_mps', {'normal': [14.0, 1.0]})


def test_rare_draws_outside_are_drawn_again():
    item = parse_input('deploy_speed_mps', {'normal': [15.0, 1.0]})
    draws = item.sample(np.random.default_rng(1), 4_000_000)
    assert draws.min() >= 10.0  # about one of these four million falls below 10 m/s


def test_typed_distributions_and_the_held_base():
    scatter = parse_scatter(
        {'inputs': {'load_mass_kg': {'uniform': [150, 250]}}, 'fixed': {'canopy_area_m2': 80}}
    )
    assert scatter.inputs == (InputDistribution('load_mass_kg', Kind.UNIFORM, (150.0, 250.0)),)
    assert scatter.base.canopy_area_m2 == 80.0 and scatter.names == ('load_mass_kg',)
    assert scatter.inputs[0].yaml_text() == '{uniform: [150, 250]}'
    assert scatter.inputs[0].as_dict() == {
        'distribution': 'uniform',
        'low': 150.0,
        'high': 250.0,
        'unit': 'kg',
    }
