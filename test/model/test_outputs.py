"""The outputs of a drop (docs/outputs.md), each against a value with its own source.

- the opening shock factor against the closed form at g = 0 (Pflanz's X1 there);
- the glide criterion against the steady glide angle from the area ratio;
- altitudes, times and the riser force against test/oracle.py, which shares no code with
  the package;
The batch's outputs: test_batch_outputs.py.
"""

from dataclasses import fields
import math

import numpy as np
import oracle
import pytest

from parafoil_sim.model.outputs import (
    DropOutputs,
    GLIDE_BAND_DEG,
    OUTPUT_NAMES,
    OUTPUT_SPECS,
    parse_output_names,
)
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.model.solver_outputs import solver_outputs
from parafoil_sim.offline.pflanz import pflanz_estimate

#: The steady glide angle of the validation case from its areas, tan = 12.6 / 34.8.
GLIDE_ANGLE_DEG = math.degrees(math.atan(12.6 / 34.8))


def _oracle_glide(trajectory, theta_s_deg, t_f2):
    """The oracle's glide time and the altitude there: last entry into the band after t_f2.

    Linear interpolation of theta between the oracle's 1 ms grid points.
    """
    band = GLIDE_BAND_DEG
    points = [(t, y) for t, y in zip(trajectory.t, trajectory.y, strict=True) if t >= t_f2]

    def excess(y):
        return abs(math.degrees(y[1]) - theta_s_deg) - band

    assert excess(points[-1][1]) <= 0.0
    outside = [k for k, (_, y) in enumerate(points) if excess(y) > 0.0]
    if not outside:
        return points[0][0], points[0][1][2]
    k = outside[-1]
    (t0, y0), (t1, y1) = points[k], points[k + 1]
    edge = theta_s_deg + (band if math.degrees(y0[1]) > theta_s_deg else -band)
    s = (math.degrees(y0[1]) - edge) / (math.degrees(y0[1]) - math.degrees(y1[1]))
    return t0 + s * (t1 - t0), y0[2] + s * (y1[2] - y0[2])


def test_the_list_is_one_typed_list():
    assert OUTPUT_NAMES == (
        'peak_force_n',
        'peak_time_s',
        'peak_load_factor',
        'peak_riser_force_n',
        'altitude_loss_opening_m',
        'altitude_loss_to_glide_m',
        'time_to_glide_s',
        'opening_shock_factor',
        'dynamic_pressure_at_line_stretch_pa',
        'peak_line_force_n',
        'snatch_force_n',
        'snatch_time_s',
        'snatch_duration_s',
        'reefed_peak_force_n',
        'reefed_peak_time_s',
        'disreef_peak_force_n',
        'disreef_peak_time_s',
    )
    assert [s.name for s in OUTPUT_SPECS] == [f.name for f in fields(DropOutputs)]
    units = {s.name: s.unit for s in OUTPUT_SPECS}
    for spec in OUTPUT_SPECS:  # the unit in the name, as everywhere in the package
        suffix = {'N': '_n', 's': '_s', 'm': '_m', 'Pa': '_pa', '1': ''}[units[spec.name]]
        assert spec.name.endswith(suffix) and spec.definition
    optional = {s.name for s in OUTPUT_SPECS if s.optional}
    assert optional == {
        'altitude_loss_opening_m',
        'altitude_loss_to_glide_m',
        'time_to_glide_s',
        'snatch_force_n',
        'snatch_time_s',
        'snatch_duration_s',
        'reefed_peak_force_n',
        'reefed_peak_time_s',
        'disreef_peak_force_n',
        'disreef_peak_time_s',
    }


def test_output_names_are_checked():
    assert parse_output_names('peak_force_n, time_to_glide_s') == (
        'peak_force_n',
        'time_to_glide_s',
    )
    for bad in ('peak_force', 'peak_force_n,,time_to_glide_s', 'peak_force_n,peak_force_n'):
        with pytest.raises(ValueError):
            parse_output_names(bad)


def closed_form_x1(inputs):
    """X1 at g = 0, (CA)_D,1 = 0, theta_k = 0, density constant, peak inside t_f1."""
    n = inputs.inflation_exponent
    rho = oracle.density(inputs.deploy_altitude_m)
    ballistic = (
        2.0
        * inputs.total_mass_kg
        / (rho * inputs.drag_area_spread_m2 * inputs.deploy_speed_mps * inputs.t_f1_s)
    )
    tau_power = ballistic * n * (n + 1) / (n + 2)
    assert tau_power < 1.0  # the peak lies inside the initial inflation
    return ((n + 2) / (2 * n + 2)) ** 2 * tau_power ** (n / (n + 1))


def closed_form_inputs(n):
    return OpeningInputs(
        deploy_angle_deg=0.0,
        drag_area_initial_ratio=1e-12,
        lambda_initial=40.0,
        inflation_exponent=n,
    )


@pytest.mark.parametrize('n', [1.0, 2.0])
def test_opening_shock_factor_is_the_closed_form_without_gravity(no_gravity, n):
    """g = 0, (CA)_D,1 = 0, theta_k = 0: X1 = ((n+2)/(2n+2))^2 (A n (n+1) / (n+2))^(n/(n+1)).

    From M d(1/v)/dt = rho (CA)_D,2 (t/t_f1)^n / 2 with A = 2 M / (rho (CA)_D,2 v_k t_f1),
    the peak of q (CA)_D inside the initial inflation; Pflanz's X1 is this very problem.
    """
    inputs = closed_form_inputs(n)
    expected = closed_form_x1(inputs)
    q_k = oracle.density(inputs.deploy_altitude_m) * inputs.deploy_speed_mps**2 / 2.0
    drop = simulate_drop(inputs, glide_duration_s=0.0, engine=no_gravity)
    outputs = solver_outputs(drop, glide_duration_s=0.0)
    assert outputs.opening_shock_factor == pytest.approx(expected, rel=1e-3)
    assert outputs.dynamic_pressure_at_line_stretch_pa == pytest.approx(q_k, rel=1e-12)
    assert outputs.opening_shock_factor == pytest.approx(pflanz_estimate(inputs).x1, rel=1e-3)


@pytest.fixture(scope='module')
def validation_case():
    inputs = OpeningInputs()
    result = simulate_drop(inputs)
    coarse, fine = oracle.simulate_pair({}, 0.002)
    return inputs, result, solver_outputs(result), fine


def test_glide_criterion_is_the_area_ratio_angle(validation_case):
    """At t_g the path angle is on the band's edge about atan((CA)_D,s / (CA)_L,s); after it,
    inside to the end of the window; just before, outside."""
    inputs, result, outputs, _ = validation_case
    t_g = outputs.time_to_glide_s
    assert inputs.t_f2_s < t_g < inputs.t_f2_s + 10.0
    theta = [math.degrees(result.state_at(t)[1]) for t in (t_g - 1e-3, t_g)]
    assert abs(theta[1] - GLIDE_ANGLE_DEG) == pytest.approx(1.0, abs=1e-6)
    assert abs(theta[0] - GLIDE_ANGLE_DEG) > 1.0
    after = np.linspace(t_g + 1e-6, result.time_s[-1], 4000)
    angles = np.degrees([result.state_at(t)[1] for t in after])
    assert np.all(np.abs(angles - GLIDE_ANGLE_DEG) <= 1.0)
    # the path angle passes through the band before it settles: a swing is not a glide
    swings = np.abs(np.degrees(result.path_angle_rad) - GLIDE_ANGLE_DEG) <= 1.0
    assert swings[(result.time_s > inputs.t_f2_s) & (result.time_s < t_g - 1.0)].any()


def test_altitudes_and_times_against_the_oracle(validation_case):
    inputs, result, outputs, fine = validation_case
    t_f2 = fine.drop.t_f2
    k = fine.t.index(t_f2)  # a kink is a grid point of the oracle
    assert outputs.altitude_loss_opening_m == pytest.approx(530.0 - fine.y[k][2], abs=1e-4)
    t_g, h_g = _oracle_glide(fine, GLIDE_ANGLE_DEG, t_f2)
    assert outputs.time_to_glide_s == pytest.approx(t_g, abs=1e-4)
    assert outputs.altitude_loss_to_glide_m == pytest.approx(530.0 - h_g, abs=1e-3)
    assert outputs.peak_force_n == pytest.approx(fine.peak()[0], rel=1e-4)
    assert outputs.peak_time_s == pytest.approx(fine.peak()[1], abs=1e-4)


def test_riser_force_against_the_oracle(validation_case):
    """m_w sqrt(D^2 + L^2) / M from the oracle's own areas and density, its 2 ms grid."""
    _, _, outputs, fine = validation_case
    d = fine.drop
    risers = []
    for stage, t, y in zip(fine.stage, fine.t, fine.y, strict=True):
        drag, lift = d.areas(stage, t)
        q = 0.5 * oracle.density(y[2]) * y[0] ** 2
        risers.append(d.m_w * q * math.hypot(drag, lift) / d.m)
    assert outputs.peak_riser_force_n == pytest.approx(max(risers), rel=1e-4)
    assert outputs.peak_riser_force_n >= max(risers) * (1 - 1e-9)  # the grid misses the top
    assert outputs.peak_riser_force_n < outputs.peak_force_n  # Eq. 2 adds g cos(theta)


def test_a_drop_that_lands_first_has_no_glide():
    """Deployed where it lands while its phugoid swings through the band: no glide time.

    The validation case's path angle passes through the band at about 5 s and settles in it
    at 6.5 s (from 20 m to 530 m); drops deployed at 14 to 22 m land between the two.
    """
    in_band_at_touchdown = 0
    for altitude in np.arange(14.0, 22.0, 0.5):
        low = simulate_drop(OpeningInputs(deploy_altitude_m=float(altitude)))
        assert low.summary.landed and low.summary.final_time_s < 6.0
        outputs = solver_outputs(low)
        assert outputs.time_to_glide_s is None and outputs.altitude_loss_to_glide_m is None
        assert outputs.altitude_loss_opening_m is not None
        in_band_at_touchdown += abs(low.summary.final_path_angle_deg - GLIDE_ANGLE_DEG) <= 1.0
    assert in_band_at_touchdown >= 2
    ground = solver_outputs(simulate_drop(OpeningInputs(deploy_altitude_m=3.0)))
    assert ground.altitude_loss_opening_m is None and ground.time_to_glide_s is None
    short = solver_outputs(simulate_drop(OpeningInputs(), glide_duration_s=2.0), 2.0)
    assert short.time_to_glide_s is None  # still swinging at the end of the window


def test_a_drop_that_lands_after_its_glide_keeps_it(validation_case):
    """The validation drop over a ground at 500 m: it lands at about 8 s, after its glide
    (t_g about 6.6 s) and before the end of its window (t_f2 + 10 s, about 11.5 s).

    Continued below the ground (the solver's own integrator, with no ground) its path angle
    stays in the band: the glide time is the oracle's, whose flight over a ground at 0 m is
    that continuation, and the altitude lost to it too.
    """
    landed = solver_outputs(simulate_drop(OpeningInputs(ground_altitude_m=500.0)))
    _, result, outputs, fine = validation_case
    assert not result.summary.landed
    t_g, h_g = _oracle_glide(fine, GLIDE_ANGLE_DEG, fine.drop.t_f2)
    assert landed.time_to_glide_s == pytest.approx(t_g, abs=1e-4)
    assert landed.altitude_loss_to_glide_m == pytest.approx(530.0 - h_g, abs=1e-3)
    assert landed.time_to_glide_s == pytest.approx(outputs.time_to_glide_s, abs=1e-8)


def test_simulate_opening_json_prints_every_output(venv_bin):
    """The installed executable: every output, null where the drop lands first."""
    import json
    import os
    import subprocess

    def run(*args):
        done = subprocess.run(
            [os.path.join(venv_bin, 'simulate_opening'), '--json', *args],
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    high = run()
    expected = solver_outputs(simulate_drop(OpeningInputs())).as_dict()
    for name in OUTPUT_NAMES:
        if expected[name] is None:  # the snatch's outputs, without a snatch
            assert high[name] is None, name
            continue
        assert high[name] == pytest.approx(expected[name], rel=1e-9), name
    snatch = run('--parafoil-mass-kg', '10', '--snatch-speed-mps', '8')
    expected = solver_outputs(
        simulate_drop(OpeningInputs(parafoil_mass_kg=10.0, snatch_speed_mps=8.0))
    ).as_dict()
    for name in ('peak_line_force_n', 'snatch_force_n', 'snatch_time_s', 'snatch_duration_s'):
        assert snatch[name] == pytest.approx(expected[name], rel=1e-9), name
    low = run('--deploy-altitude-m', '15')
    assert low['landed'] and low['altitude_loss_opening_m'] is not None
    assert low['time_to_glide_s'] is None and low['altitude_loss_to_glide_m'] is None
