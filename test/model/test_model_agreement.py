"""Solver, stepper and batch compute one function: they agree on the peak."""

import numpy as np
import pytest

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.batch import peak_forces
from parafoil_sim.model.stepper import OpeningStepper


@pytest.mark.parametrize(
    'inputs',
    [
        OpeningInputs(),
        OpeningInputs(inflation_exponent=3.0, lambda_initial=2.5),
        OpeningInputs(
            load_mass_kg=2500.0,
            canopy_area_m2=325.0,
            deploy_speed_mps=65.0,
            deploy_altitude_m=3550.0,
            deploy_angle_deg=67.5,
        ),
    ],
    ids=['validation', 'steep-law', 'table3-base'],
)
def test_stepper_agrees_with_solver(inputs):
    result = simulate_drop(inputs, glide_duration_s=2.0)
    s = result.summary
    stepper = OpeningStepper(inputs)
    at_peak = stepper.advance_to(s.peak_time_s)
    assert at_peak.opening_force_n == pytest.approx(s.peak_force_n, rel=1e-3)
    # the fixed-step trajectory is the model's trajectory at arbitrary times
    stepper = OpeningStepper(inputs)
    for t in (0.05, s.t_f1_s, 0.5 * (s.t_f1_s + s.t_f2_s), s.t_f2_s + 1.0):
        sample = stepper.advance_to(t)
        assert sample.time_s == t
        assert sample.velocity_mps == pytest.approx(result.state_at(t)[0], rel=1e-6)
        assert sample.opening_force_n == pytest.approx(result.force_at(t), rel=1e-5)
    # sampled on a 1 ms grid, the largest force is the peak to 0.1 %
    fresh = OpeningStepper(inputs)
    grid_max = max(fresh.advance_to(k * 1e-3).opening_force_n for k in range(1, 1500))
    assert grid_max == pytest.approx(s.peak_force_n, rel=1e-3)
    assert grid_max <= s.peak_force_n * (1 + 1e-9)


def test_batch_other_columns_and_base():
    """Any subset of inputs may be columns; the rest come from base."""
    base = OpeningInputs(deploy_altitude_m=2000.0)
    names = ('inflation_exponent', 'lambda_initial', 'parafoil_mass_kg')
    x = np.array([[1.0, 5.0, 0.0], [2.0, 3.0, 20.0], [3.0, 2.0, 50.0], [6.0, 8.0, 5.0]])
    batch = peak_forces(x, names=names, base=base, chunk_size=3)
    for row, force, time in zip(x, batch.peak_force_n, batch.peak_time_s, strict=True):
        s = simulate_drop(base.replace(**dict(zip(names, row, strict=True)))).summary
        assert force == pytest.approx(s.peak_force_n, rel=1e-3)
        assert time == pytest.approx(s.peak_time_s, abs=1e-3)


def test_stepper_aero_forces_are_the_drag_and_lift_of_the_state():
    """D = q (CA)_D and L = q (CA)_L; along the path, dv/dt = g sin(theta) - D / M."""
    import math

    from parafoil_sim.model.atmosphere import G0_MPS2

    inputs = OpeningInputs()
    stepper = OpeningStepper(inputs)
    for t in (0.2, 1.3, 3.0):  # one time in each stage
        sample = stepper.advance_to(t)
        drag, lift = stepper.aero_forces_n()
        assert drag > 0.0 and (lift > 0.0) == (t > inputs.t_f1_s)
        expected = G0_MPS2 * math.sin(sample.path_angle_rad) - drag / inputs.total_mass_kg
        assert sample.acceleration_mps2 == pytest.approx(expected, rel=1e-12, abs=1e-12)
