"""The one flight loop: the steppers' switch to the glide step, and a drop's constants once.

No ROS graph: the node's ``DropSession`` and the offline ``fly_guided`` are driven directly.
"""

from collections import Counter
import math
import sys

import pytest

from parafoil_sim.flight_loop import Flight
from parafoil_sim.guidance.flight import fly_guided
from parafoil_sim.guidance.homing import BrakeCommand
from parafoil_sim.model.dynamics import DropConstants, Stage
from parafoil_sim.model.guided import GuidedInputs
from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.stepper import GLIDE_STEP_S, OpeningStepper, Phase, phase_of
from parafoil_sim.node.drop_session import DropSession
from parafoil_sim.node.drop_settings import DropSettings
from parafoil_sim.sensors.settings import TelemetrySettings

INPUTS = OpeningInputs()


@pytest.mark.parametrize('stepper_class', [OpeningStepper, GuidedStepper])
def test_the_glide_step_applies_from_full_opening_on(stepper_class):
    """Steps counted: 1 ms to t_f2, then 20 ms; without a glide step 1 ms throughout."""
    glide = stepper_class(INPUTS, step_s=1e-3, glide_step_s=GLIDE_STEP_S)
    plain = stepper_class(INPUTS, step_s=1e-3)
    for stepper in (glide, plain):
        stepper.advance_to(INPUTS.t_f2_s)
    opening_steps = glide.steps_taken
    assert opening_steps == plain.steps_taken >= math.floor(INPUTS.t_f2_s / 1e-3)
    for stepper in (glide, plain):
        stepper.advance_to(INPUTS.t_f2_s + 2.0)
    # the last step may be a sliver that lands on the requested time
    assert glide.steps_taken - opening_steps in (
        round(2.0 / GLIDE_STEP_S),
        round(2.0 / GLIDE_STEP_S) + 1,
    )
    assert plain.steps_taken - opening_steps in (2000, 2001)


def test_an_advance_across_full_opening_keeps_the_opening_step():
    """The switch is decided where an advance starts: one call from 0 over t_f2 stays fine."""
    across = OpeningStepper(INPUTS, step_s=1e-3, glide_step_s=GLIDE_STEP_S)
    plain = OpeningStepper(INPUTS, step_s=1e-3)
    end = INPUTS.t_f2_s + 0.5
    assert across.advance_to(end) == plain.advance_to(end)
    assert across.steps_taken == plain.steps_taken


@pytest.mark.parametrize('value', [0.0, -1e-3, math.nan, math.inf])
def test_a_glide_step_that_is_not_positive_and_finite_is_refused(value):
    with pytest.raises(ValueError, match='glide_step_s'):
        GuidedStepper(INPUTS, glide_step_s=value)


def test_the_phase_of_each_stage_and_touchdown():
    assert [phase_of(stage, False) for stage in Stage] == [
        Phase.INITIAL_INFLATION,
        Phase.REEFED,
        Phase.DISREEF,
        Phase.FILLING,
        Phase.GLIDING,
    ]
    assert {phase_of(stage, True) for stage in Stage} == {Phase.LANDED}
    assert [str(p) for p in Phase] == [
        'idle',
        'initial_inflation',
        'reefed',
        'disreef',
        'filling',
        'gliding',
        'landed',
        'aborted',
    ]


@pytest.fixture
def constant_counts(monkeypatch):
    """How often a drop's constants are computed (DropConstants, GuidedInputs.constants).

    Not counted: ``OpeningInputs.constants``, the property behind ``t_f1_s``, ``t_f2_s`` and
    the masses (it derives them anew at each read).
    """
    counts = Counter()
    from_inputs, constants = DropConstants.from_inputs.__func__, GuidedInputs.constants

    def counted_from_inputs(cls, inputs):
        if sys._getframe(1).f_code is not OpeningInputs.constants.fget.__code__:
            counts['DropConstants.from_inputs'] += 1
        return from_inputs(cls, inputs)

    def counted_constants(self, inputs):
        counts['GuidedInputs.constants'] += 1
        return constants(self, inputs)

    monkeypatch.setattr(DropConstants, 'from_inputs', classmethod(counted_from_inputs))
    monkeypatch.setattr(GuidedInputs, 'constants', counted_constants)
    return counts


ONCE = {'DropConstants.from_inputs': 1, 'GuidedInputs.constants': 1}


def test_a_node_drop_computes_its_constants_once(constant_counts):
    session = DropSession(DropSettings(glide_duration_s=2.0), 0.0, 0)
    ticks = 0
    while not session.finished:
        session.tick(0.05 * ticks)
        ticks += 1
    assert ticks > 50
    assert dict(constant_counts) == ONCE


def test_an_offline_flight_computes_its_constants_once(constant_counts):
    class Hold:
        def update(self, readings):
            return BrakeCommand(0.2, 0.4)

    fly_guided(INPUTS, Hold(), settings=TelemetrySettings(), glide_duration_s=2.0)
    assert dict(constant_counts) == ONCE


def test_the_flight_reads_its_sensors_on_the_plants_own_truth():
    flight = Flight(INPUTS, TelemetrySettings(track_heading_deg=30.0, wind_east_mps=2.0))
    assert flight.telemetry.kinematics is flight.plant.kinematics
    assert (
        flight.guided
        == TelemetrySettings(track_heading_deg=30.0, wind_east_mps=2.0).guided_inputs()
    )
    step = flight.step(INPUTS.t_f2_s + 1.0, 0)
    assert step.phase is Phase.GLIDING
    assert step.truth == flight.telemetry.sample(step.sample)
    assert step.readings == flight.telemetry.readings(step.truth, 0)
