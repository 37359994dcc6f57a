"""The batch meets its contract (0.1 %, 1 ms) when the maximum force lies in the glide.

Every other batch check has its peak in the initial inflation. Here a heavy load deployed
slowly in a climb opens gently and then dives to its glide speed, so the largest force of the
window comes in the fully open stage, after t_f2, where the batch's glide step rule sets the
accuracy. Over 600 s the drop lands (from 5000 m) in that stage: a stage that ends at
touchdown is refined as any other (it was not, and the peak time came 23 ms late). The
reference is the adaptive Dormand-Prince solver (another integrator, its own step control).
"""

import numpy as np
import pytest

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.batch import peak_forces
from parafoil_sim.model.dynamics import Stage

GLIDE_PEAK = {
    'load_mass_kg': 2500.0,
    'canopy_area_m2': 50.0,
    'deploy_speed_mps': 10.0,
    'deploy_angle_deg': -60.0,
    'deploy_altitude_m': 5000.0,
}


@pytest.mark.parametrize('glide_duration_s', [20.0, 60.0, 600.0])
def test_a_peak_in_the_glide_meets_the_contract(glide_duration_s):
    inputs = OpeningInputs(**GLIDE_PEAK)
    reference = simulate_drop(inputs, glide_duration_s=glide_duration_s).summary
    assert reference.peak_stage == Stage.FULLY_OPEN  # the case does what it is here for
    assert reference.peak_time_s > reference.t_f2_s
    assert reference.landed == (glide_duration_s == 600.0)  # the long glide ends on the ground
    names = list(GLIDE_PEAK)
    x = np.array([[GLIDE_PEAK[name] for name in names]])
    peaks = peak_forces(x, names=names, base=inputs, glide_duration_s=glide_duration_s)
    assert peaks.peak_force_n[0] == pytest.approx(reference.peak_force_n, rel=1e-3)
    assert peaks.peak_time_s[0] == pytest.approx(reference.peak_time_s, abs=1e-3)
