"""A drop deployed on the ground heading down ends at t = 0 (docs/model.md, touchdown).

The expected force is Eq. 2 at line stretch, computed here from the spec with the 1976
table's sea-level density (1.2250 kg/m^3): the drop has no time to do anything else. Without
this test a drop started at h = 0 heading down could fly on below the ground unseen
(``make mutate`` found that: no other test deploys at 0 m heading down).
"""

import math

import numpy as np
import pytest

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.batch import peak_forces

RHO_SEA_LEVEL_KGPM3 = 1.2250  # U.S. Standard Atmosphere 1976, table value
G_MPS2 = 9.80665


def line_stretch_force_n(inputs):
    theta = math.radians(inputs.deploy_angle_deg)
    v = inputs.deploy_speed_mps
    mass_kg = inputs.load_mass_kg + inputs.parafoil_mass_kg
    drag_n = (
        0.5 * RHO_SEA_LEVEL_KGPM3 * v * v * inputs.drag_area_initial_ratio * inputs.canopy_area_m2
    )
    accel = G_MPS2 * math.sin(theta) - drag_n / mass_kg
    return inputs.load_mass_kg * math.hypot(
        accel * math.cos(theta), G_MPS2 - accel * math.sin(theta)
    )


@pytest.mark.parametrize('angle_deg', [30.0, 90.0])
def test_solver_and_batch_end_a_drop_deployed_on_the_ground_at_t0(angle_deg):
    inputs = OpeningInputs(deploy_altitude_m=0.0, deploy_angle_deg=angle_deg)
    expected = line_stretch_force_n(inputs)
    result = simulate_drop(inputs)
    assert result.summary.landed
    assert result.time_s[-1] == 0.0
    assert result.summary.peak_time_s == 0.0
    assert result.summary.peak_force_n == pytest.approx(expected, rel=1e-4)
    batch = peak_forces(np.array([[200.0, 60.0, 40.0, 0.0, angle_deg]]))
    assert batch.peak_time_s[0] == 0.0
    assert batch.peak_force_n[0] == pytest.approx(expected, rel=1e-4)
