"""The system mass M = m_w + m_s (spec, "The model"), wherever the model divides by it.

The equations of motion carry 1 / (2 M) in their own constant, so a wrong ``total_mass_kg``
would reach only its other users (the telemetry's specific force, the Pflanz estimate, the
batch's glide step) and no trajectory test would see it (``make mutate`` found that).
The expected values come from the spec's definition, computed here from the inputs.
"""

import math

import pytest

from parafoil_sim.model import OpeningInputs
from parafoil_sim.model.atmosphere import G0_MPS2
from parafoil_sim.model.stepper import OpeningStepper


@pytest.mark.parametrize('load_kg, parafoil_kg', [(200.0, 50.0), (2500.0, 0.0), (20.0, 2000.0)])
def test_total_mass_is_load_plus_parafoil(load_kg, parafoil_kg):
    inputs = OpeningInputs(load_mass_kg=load_kg, parafoil_mass_kg=parafoil_kg)
    assert inputs.total_mass_kg == load_kg + parafoil_kg


def test_drag_decelerates_the_whole_system():
    """Along the path dv/dt = g sin(theta) - D / (m_w + m_s), with a parafoil of 50 kg."""
    inputs = OpeningInputs(parafoil_mass_kg=50.0)
    mass_kg = inputs.load_mass_kg + inputs.parafoil_mass_kg
    stepper = OpeningStepper(inputs)
    for t in (0.2, 1.3, 3.0):
        sample = stepper.advance_to(t)
        drag, _ = stepper.aero_forces_n()
        expected = G0_MPS2 * math.sin(sample.path_angle_rad) - drag / mass_kg
        assert sample.acceleration_mps2 == pytest.approx(expected, rel=1e-12, abs=1e-12)
