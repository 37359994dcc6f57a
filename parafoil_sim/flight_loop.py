"""The one flight loop: a plant stepped in simulated time and its sensors read at each tick.

The real-time node (:class:`parafoil_sim.node.drop_session.DropSession`, ticks on the wall
clock) and the offline closed loop (:func:`parafoil_sim.guidance.flight.fly_guided`, ticks
at the control rate) both fly a :class:`Flight`: the heading and air of the drop from its
settings (:meth:`~parafoil_sim.sensors.settings.TelemetrySettings.guided_inputs`), the
plant (:func:`parafoil_sim.model.plant.make_plant`, which owns its steps and the switch to
the glide's), the telemetry on the plant's own truth kinematics (so the drop's constants are
computed once), and at each tick :meth:`Flight.step`: advance, refuse a state that is not
finite, the instruments' truth, the sensor readings with that tick's noise, the phase.
Pure (no rclpy).
"""

import math
from typing import NamedTuple, Optional

from .model.guided import GuidedInputs, GuidedSample
from .model.input_specs import DESCENT_MODEL_DEFAULT
from .model.parameters import OpeningInputs
from .model.plant import make_plant, Plant
from .model.stepper import DEFAULT_STEP_S, Phase, phase_of
from .sensors.landing import landing_summary, LandingSummary
from .sensors.settings import TelemetrySettings
from .sensors.telemetry import SensorReadings, Telemetry, TelemetrySample


def not_finite(time_s: float) -> FloatingPointError:
    """The refusal of a state that is not finite at ``time_s`` (a runner then ends the drop)."""
    return FloatingPointError(f'the model state is not finite at t = {float(time_s):.6f} s')


class FlightStep(NamedTuple):
    """One tick of a flight: the state, the instruments' truth, what the sensors report."""

    sample: GuidedSample
    truth: TelemetrySample
    readings: SensorReadings
    phase: Phase


class Flight:
    """One drop in flight (see the module's docstring).

    The drivers hold the brake command and read the time on :attr:`plant`.

    Parameters
    ----------
    inputs
        The model inputs of the drop.
    settings
        Deploy point, heading, wind, sensor noise, magnetic field, target.
    guided
        The heading and air; default the settings' (constant wind).
    opening_step_s
        The plant's step through the opening, s (the node's is
        :func:`parafoil_sim.model.stepper.opening_step_s`).
    descent_model
        ``point_mass`` (the default) or ``rigid_body`` (:func:`.model.plant.make_plant`).
    """

    def __init__(
        self,
        inputs: OpeningInputs,
        settings: Optional[TelemetrySettings] = None,
        guided: Optional[GuidedInputs] = None,
        opening_step_s: float = DEFAULT_STEP_S,
        descent_model: str = DESCENT_MODEL_DEFAULT,
    ) -> None:
        self.inputs = inputs
        self.settings = settings or TelemetrySettings()
        self.guided = self.settings.guided_inputs() if guided is None else guided
        self.plant: Plant = make_plant(inputs, self.guided, opening_step_s, descent_model)
        self.telemetry = Telemetry(inputs, self.settings, kinematics=self.plant.kinematics)

    @property
    def t_f2_s(self) -> float:
        """End of filling as flown, s: a reefed drop's is infinite until disreef t_r1."""
        return self.plant.t_f2_s

    def step(self, t_s: float, tick: int) -> FlightStep:
        """Advance to ``t_s`` and read the sensors there, with the noise of tick ``tick``.

        Raises
        ------
        FloatingPointError
            The state is not finite (a runner then ends the drop).
        """
        sample = self.plant.advance_to(t_s)
        isfinite = math.isfinite
        if not (
            isfinite(sample.velocity_mps)
            and isfinite(sample.path_angle_rad)
            and isfinite(sample.altitude_m)
            and isfinite(sample.opening_force_n)
        ):
            raise not_finite(sample.time_s)
        truth = self.telemetry.sample(sample)
        readings = self.telemetry.readings(truth, tick)
        return FlightStep(sample, truth, readings, phase_of(sample.stage, sample.landed))

    def landing(self, sample: GuidedSample) -> LandingSummary:
        """The landing summary at ``sample`` (touchdown), with the miss of the target if set."""
        return landing_summary(self.telemetry, sample, self.settings.target)
