"""The guided descent's engines against the oracle (test/oracle.py, solve_ivp at rtol 1e-12,
sharing no code with the package), and at zero brakes against today's model.

The contract (issue 18): over an open-loop brake schedule to touchdown, after a flight of two
minutes or more, the landing point within 0.5 m of the oracle's. The oracle's own error is
far below that (rtol 1e-12; its landing moves by about a micrometre from rtol 1e-10 to
1e-12, checked below against 0.1 mm), so the bound is the engines' contract, not the
oracle's slack.
"""

import math
import re

import numpy as np
import oracle
import pytest

from parafoil_sim.model import guided, guided_solver, guided_stepper, OpeningInputs, simulate_drop
from parafoil_sim.model.guided_solver import solve_guided
from parafoil_sim.model.parameters import SPECS_BY_NAME
from parafoil_sim.model.solver import SolverError
from parafoil_sim.model.stepper import OpeningStepper

LANDING_M = 0.5
#: Brakes: a right turn, a symmetric pull, a hard left turn, a flare-like pull, released.
SCHEDULE = [(0.0, 0.0, 0.6), (30.0, 0.5, 0.5), (45.0, 0.9, 0.1), (80.0, 0.7, 0.8), (95, 0, 0)]
#: A wind that backs and grows with height (rows below, inside and above the flight).
PROFILE = ([0.0, 150.0, 300.0, 500.0], [1.0, 3.0, 7.0, 8.0], [0.0, -2.0, -6.0, -3.0])

CASES = {
    'calm': ({}, None),
    'constant-wind': ({'wind_east_mps': 5.0, 'wind_north_mps': -2.0}, None),
    'profile': ({'track_heading_deg': 250.0}, PROFILE),
    'high-ground': ({'ground_altitude_m': 120.0, 'deploy_altitude_m': 560.0}, PROFILE),
    'slow-bank-big-gains': (
        {
            'bank_time_constant_s': 4.0,
            'max_bank_deg': 35.0,
            'brake_drag_gain': 2.5,
            'deploy_altitude_m': 600.0,
        },
        None,
    ),
}


def _split(values):
    opening = {k: v for k, v in values.items() if k in SPECS_BY_NAME}
    extra = {k: v for k, v in values.items() if k not in SPECS_BY_NAME}
    return opening, extra


def _package_inputs(values, profile):
    opening, extra = _split({'deploy_altitude_m': 440.0, **values})
    wind = guided.WindProfile(*profile) if profile else guided.WindProfile()
    return OpeningInputs(**opening), guided.GuidedInputs(**extra, wind_profile=wind)


def _schedule():
    return guided.BrakeSchedule(*zip(*SCHEDULE, strict=True))


def _oracle(values, profile, rtol=oracle.GUIDED_RTOL):
    wind = oracle.WindProfile(*profile) if profile else None
    return oracle.simulate_guided(
        {'deploy_altitude_m': 440.0, **values}, SCHEDULE, wind, 600.0, rtol=rtol
    )


@pytest.fixture(scope='module', params=list(CASES))
def case(request):
    values, profile = CASES[request.param]
    reference = _oracle(values, profile)
    assert reference.landed and reference.end_s > 120.0  # to touchdown, two minutes or more
    return values, profile, reference


def test_the_oracle_has_converged():
    values, profile = CASES['profile']
    fine, coarse = _oracle(values, profile), _oracle(values, profile, rtol=1e-10)
    assert math.dist(fine.final()[4:6], coarse.final()[4:6]) < 1e-4  # m, 5000 x under 0.5 m
    assert fine.end_s == pytest.approx(coarse.end_s, abs=1e-7)


def _check_flight(state_at, end_s, reference):
    assert end_s == pytest.approx(reference.end_s, abs=1e-3)
    landing = state_at(end_s)
    assert math.dist(landing[4:6], reference.final()[4:6]) < LANDING_M
    for t in np.linspace(0.0, reference.end_s, 41)[:-1]:
        y, ref = state_at(t), reference.state(t)
        assert y[0] == pytest.approx(ref[0], rel=1e-6), t  # speed
        assert y[1] == pytest.approx(ref[1], abs=1e-6), t  # path angle
        assert y[2] == pytest.approx(ref[2], abs=1e-6), t  # heading
        assert y[3] == pytest.approx(ref[3], abs=1e-3), t  # altitude
        assert y[6] == pytest.approx(ref[6], abs=1e-6), t  # bank
        assert math.dist(y[4:6], ref[4:6]) < LANDING_M, t


def test_solver_flies_the_oracles_flight(case):
    values, profile, reference = case
    flight = solve_guided(*_package_inputs(values, profile), _schedule(), 600.0)
    assert flight.landed
    _check_flight(flight.state, flight.end_s, reference)


def test_solver_holds_its_accuracy_against_the_oracle(case):
    """The compiled Dormand-Prince 5(4) at rtol 1e-10 (docs/steering.md): speed to 1e-8
    relative, angles to 1e-8 rad, altitude to 1e-6 m, the ground position to 1e-5 m on the
    dense output at any time, touchdown to 1e-8 s and 1e-6 m (measured: 2e-10, 2e-10 rad,
    2e-9 m, 4e-7 m between steps, 2e-10 s and 3e-9 m); the oracle's own error is below
    them (rtol 1e-12)."""
    values, profile, reference = case
    flight = solve_guided(*_package_inputs(values, profile), _schedule(), 600.0)
    assert flight.landed
    assert flight.end_s == pytest.approx(reference.end_s, abs=1e-8)
    assert math.dist(flight.state(flight.end_s)[4:6], reference.final()[4:6]) < 1e-6
    for t in np.linspace(0.0, reference.end_s, 201)[:-1]:
        y, ref = flight.state(t), reference.state(t)
        assert y[0] == pytest.approx(ref[0], rel=1e-8), t
        assert (y[1], y[2], y[6]) == pytest.approx((ref[1], ref[2], ref[6]), abs=1e-8), t
        assert y[3] == pytest.approx(ref[3], abs=1e-6), t
        assert math.dist(y[4:6], ref[4:6]) < 1e-5, t


def test_a_failed_integration_is_a_solver_error(monkeypatch):
    """The integrator's failure (here: its step budget spent) stops the flight, named."""
    monkeypatch.setattr(guided_solver, '_MAX_STEPS', 5)
    with pytest.raises(SolverError, match=r'integration failed at t = 0\.000000 s: too many'):
        solve_guided(*_package_inputs({}, None), _schedule(), 600.0)


def test_stepper_flies_the_oracles_flight(case):
    values, profile, reference = case
    inputs, extra = _package_inputs(values, profile)
    samples = guided_stepper.fly(inputs, extra, _schedule(), 600.0, output_step_s=0.05)
    assert samples[-1].landed
    by_time = {}
    stepper = guided_stepper.GuidedStepper(inputs, extra, glide_step_s=0.02)
    rows = {t: (left, right) for t, left, right in SCHEDULE}
    grid = sorted({*np.linspace(0.0, reference.end_s, 41)[:-1].tolist(), *rows})
    for t in grid:
        stepper.advance_to(t)
        by_time[t] = stepper.state
        if t in rows:
            stepper.set_command(*rows[t])
    last = samples[-1]
    by_time[last.time_s] = (0, 0, 0, last.altitude_m, last.east_m, last.north_m, 0, 0)

    def state_at(t):
        return by_time[t]

    assert last.time_s == pytest.approx(reference.end_s, abs=1e-3)
    assert math.dist((last.east_m, last.north_m), reference.final()[4:6]) < LANDING_M
    for t in np.linspace(0.0, reference.end_s, 41)[:-1]:
        y, ref = state_at(t), reference.state(t)
        assert y[0] == pytest.approx(ref[0], rel=1e-6), t
        assert y[2] == pytest.approx(ref[2], abs=1e-6), t
        assert y[6] == pytest.approx(ref[6], abs=1e-6), t
        assert math.dist(y[4:6], ref[4:6]) < LANDING_M, t


def test_zero_brakes_and_a_constant_wind_are_todays_model():
    """The guided engines at zero brakes fly exactly today's drop: speed, path angle,
    altitude, downrange and force of ``simulate_drop`` and ``OpeningStepper``, the ground
    position the air track along the heading plus wind x t."""
    inputs = OpeningInputs()
    extra = guided.GuidedInputs(track_heading_deg=30.0, wind_east_mps=4.0, wind_north_mps=1.0)
    today = simulate_drop(inputs)
    flight = solve_guided(inputs, extra, None, 10.0)
    stepper = guided_stepper.GuidedStepper(inputs, extra, step_s=5e-3)
    old = OpeningStepper(inputs, step_s=5e-3)
    assert flight.end_s == pytest.approx(today.summary.final_time_s, abs=1e-9)
    heading = math.radians(30.0)
    for t in np.linspace(0.0, today.summary.final_time_s, 60):
        v, theta, h, x = today.state_at(t)
        y = flight.state(t)
        assert (y[0], y[1], y[3], y[7]) == pytest.approx((v, theta, h, x), rel=1e-8, abs=1e-8)
        assert y[2] == heading and y[6] == 0.0
        assert y[4] == pytest.approx(x * math.sin(heading) + 4.0 * t, abs=1e-7)
        assert y[5] == pytest.approx(x * math.cos(heading) + 1.0 * t, abs=1e-7)
        assert flight.force(t)[1] == pytest.approx(today.force_at(t), rel=1e-8)
        a, b = stepper.advance_to(t), old.advance_to(t)
        assert a.velocity_mps == pytest.approx(b.velocity_mps, rel=1e-9)
        assert a.path_angle_rad == pytest.approx(b.path_angle_rad, abs=1e-9)
        assert a.altitude_m == pytest.approx(b.altitude_m, abs=1e-8)
        assert a.downrange_m == pytest.approx(b.downrange_m, abs=1e-8)
        assert a.opening_force_n == pytest.approx(b.opening_force_n, rel=1e-9)


def test_brakes_act_only_once_fully_open():
    """A command from t = 0 changes nothing before t_f2; then the bank starts from zero."""
    inputs = OpeningInputs()
    free = guided_stepper.GuidedStepper(inputs)
    pulled = guided_stepper.GuidedStepper(inputs)
    pulled.set_command(0.2, 1.0)
    a, b = free.advance_to(inputs.t_f2_s), pulled.advance_to(inputs.t_f2_s)
    assert a == b  # also brakes in effect: (0, 0) at t_f2, which belongs to filling
    b = pulled.advance_to(inputs.t_f2_s + 1.0)
    assert (b.left_brake, b.right_brake) == (0.2, 1.0)
    # the lag: phi = phi_cmd (1 - exp(-t / tau)) (exactly, while phi_cmd holds)
    expected = math.radians(20.0 * 0.8) * (1.0 - math.exp(-1.0))
    assert b.bank_rad == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize(
    'values, message',
    [
        ({'max_bank_deg': 46.0}, 'max_bank_deg = 46 deg is outside [0, 45] deg'),
        ({'bank_time_constant_s': 0.0}, 'bank_time_constant_s'),
        ({'brake_drag_gain': -1.0}, 'brake_drag_gain'),
        ({'ground_altitude_m': float('nan')}, 'ground_altitude_m'),
    ],
)
def test_bad_guided_inputs_are_refused_by_name(values, message):
    with pytest.raises(guided.InputError, match=re.escape(message)):
        OpeningInputs(**values)


def test_ground_above_the_deploy_altitude_is_refused():
    with pytest.raises(guided.InputError, match='above deploy_altitude_m'):
        OpeningInputs(ground_altitude_m=600.0)


@pytest.mark.parametrize(
    'profile, message',
    [
        (([0.0, 100.0], [1.0], [1.0, 2.0]), 'one length'),
        (([100.0, 100.0], [1.0, 2.0], [1.0, 2.0]), 'increase strictly'),
        (([0.0], [float('inf')], [0.0]), 'not finite'),
    ],
)
def test_bad_wind_profiles_are_refused(profile, message):
    with pytest.raises(guided.InputError, match=message):
        guided.WindProfile(*profile)
