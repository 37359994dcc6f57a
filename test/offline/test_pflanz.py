"""Pflanz's opening-load factor: closed form, the model with gravity off, the inputs' route."""

import math

import pytest

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.atmosphere import density_kgpm3
from parafoil_sim.offline.pflanz import pflanz_estimate, pflanz_x1


def closed_form_x1(ballistic, n):
    """X_1 for S_1 = 0 from the g = 0 identities of docs/model.md check 1.

    With m dv/dt = -q S_2 (t/t_f)^n the peak has v* = v_k (n+2)/(2n+2) and
    F* t* = m v_k n (n+2) / (4 (n+1)); with F* = q_k S_2 (v*/v_k)^2 tau*^n these give
    tau*^(n+1) = n (n+1) A / (n+2). When tau* >= 1 the force still rises at t_f and the
    peak is at t_f, where 1/v = 1/v_k + rho S_2 t_f / (2 m (n+1)).
    """
    tau = (n * (n + 1.0) * ballistic / (n + 2.0)) ** (1.0 / (n + 1.0))
    if tau < 1.0:
        return tau**n * ((n + 2.0) / (2.0 * n + 2.0)) ** 2
    return 1.0 / (1.0 + 1.0 / ((n + 1.0) * ballistic)) ** 2


@pytest.mark.parametrize('n', [1.0, 2.0])
@pytest.mark.parametrize('ballistic', [0.02, 0.1, 0.5, 1.0, 2.0, 10.0])
def test_x1_against_the_closed_form(n, ballistic):
    x1, tau = pflanz_x1(ballistic, n)
    assert x1 == pytest.approx(closed_form_x1(ballistic, n), rel=1e-9)
    assert 0.0 < tau <= 1.0


def test_x1_large_ballistic_parameter_tends_to_one():
    """A heavy, fast system hardly slows down: the force is q_k S_2 at t_f (X_1 -> 1)."""
    assert pflanz_x1(1e6, 1.0)[0] == pytest.approx(1.0, rel=1e-5)


def test_initial_drag_area_raises_the_early_force():
    # With S_1 = S_2 the area is constant and the largest force is at t = 0: X_1 = 1.
    assert pflanz_x1(0.1, 1.0, initial_ratio=1.0) == pytest.approx((1.0, 0.0))


def test_ballistic_parameter_of_the_validation_case():
    inputs = OpeningInputs()
    rho = density_kgpm3(inputs.deploy_altitude_m)
    t_f1 = 5.0 * math.sqrt(4.0 * 60.0 / math.pi) / 40.0
    expected = 2.0 * 200.0 / (rho * 48.0 * 40.0 * t_f1)
    estimate = pflanz_estimate(inputs)
    assert estimate.ballistic_parameter == pytest.approx(expected, rel=1e-12)
    q_k = 0.5 * rho * 40.0**2
    assert estimate.peak_force_n == pytest.approx(estimate.x1 * q_k * 48.0, rel=1e-12)


@pytest.mark.parametrize('n', [1.0, 2.0])
@pytest.mark.parametrize('lambda_initial', [0.5, 3.0, 10.0, 40.0])  # 0.5: peak at t_f1
def test_x1_against_the_model_without_gravity(no_gravity, n, lambda_initial):
    """The full model with g = 0, theta_k = 0 and (almost) no initial drag area is Pflanz.

    With g = 0 and theta = 0 the path stays horizontal in the initial inflation (no lift),
    so the density is constant: the model's equations are Pflanz's. The model has no
    gravity switch; as in check 1 the test sets its g to zero (fixture no_gravity).
    m_s = 0, so F_k = M |dv/dt|.
    """
    inputs = OpeningInputs(
        deploy_angle_deg=0.0,
        drag_area_initial_ratio=1e-12,
        lambda_initial=lambda_initial,
        inflation_exponent=n,
    )
    summary = simulate_drop(inputs, glide_duration_s=0.0, engine=no_gravity).summary
    estimate = pflanz_estimate(inputs)
    assert summary.peak_force_n == pytest.approx(estimate.peak_force_n, rel=1e-3)
    assert summary.peak_time_s == pytest.approx(estimate.peak_time_s, rel=1e-3, abs=1e-3)
    # and the model's X_1 against the closed form, which shares no code with either
    rho = density_kgpm3(inputs.deploy_altitude_m)
    x1_model = summary.peak_force_n / (0.5 * rho * 40.0**2 * inputs.drag_area_spread_m2)
    assert x1_model == pytest.approx(closed_form_x1(estimate.ballistic_parameter, n), rel=1e-3)


@pytest.mark.parametrize('bad', [(0.0, 1.0), (1.0, 0.0), (math.nan, 1.0), (1.0, math.inf)])
def test_bad_arguments_are_refused(bad):
    with pytest.raises(ValueError):
        pflanz_x1(*bad)
