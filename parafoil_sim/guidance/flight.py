"""A guided drop offline: any controller in the loop, on the model's sensors, at a fixed rate.

The same loop the node and ``homing_guidance`` close through ROS, without ROS, and the same
flight: :class:`parafoil_sim.flight_loop.Flight` flies the drop (the node's
``DropSession`` drives it on the wall clock, this loop at the control rate; the plant's
steps are 1 ms through the opening here, the glide's 20 ms in both); at every control tick
it gives what the sensors report, with their seeded noise when ``sensor_noise`` is on; the
controller turns those readings into brakes, which hold until the next tick (and act from
full open, as on the node). The flight ends at touchdown or ``glide_duration_s`` after full
open.
"""

from dataclasses import dataclass
import math
from typing import Optional

from ..flight_loop import Flight, FlightStep
from ..model.guided import BrakeSchedule, GuidedInputs, GuidedSample
from ..model.input_specs import check_descent_model, DESCENT_MODEL_DEFAULT
from ..model.parameters import OpeningInputs
from ..model.rigid_trim import rigid_trim
from ..sensors.landing import LandingSummary
from ..sensors.settings import TelemetrySettings
from .controller import Controller
from .navigation import NavigationInputs, NavigationSettings

MICROTESLA_T = 1e-6


@dataclass(frozen=True)
class GuidedFlightResult:
    """How a guided drop ended: its last state and, if it landed, the landing summary."""

    final: GuidedSample
    landing: Optional[LandingSummary]
    control_ticks: int
    #: The controller's commands as an open-loop schedule: a row at each tick whose command
    #: changed (the solver flies it again: ``guided_solver.solve_guided``).
    commands: BrakeSchedule


def navigation_settings(
    settings: TelemetrySettings,
    inputs: OpeningInputs,
    descent_model: str = DESCENT_MODEL_DEFAULT,
) -> NavigationSettings:
    """What the stack is told before the drop, from the drop's own settings.

    The target of ``settings`` on the drop's ground (``inputs.ground_altitude_m``: the law
    takes its height from the barometer over the target), the field the magnetometer reads
    and, on the rigid body, the canopy's trim angle of attack (its compass levels the field
    by it: :class:`.navigation.NavigationSettings`), as a stack is told its canopy's rigging.
    """
    if settings.target is None:
        raise ValueError('a guided flight needs the target in its telemetry settings')
    latitude, longitude = settings.target
    trim_deg = 0.0
    if check_descent_model(descent_model) == 'rigid_body':
        trim_deg = math.degrees(rigid_trim(inputs).angle_of_attack_rad)
    return NavigationSettings(
        target_latitude_deg=latitude,
        target_longitude_deg=longitude,
        target_altitude_m=inputs.ground_altitude_m,
        magnetic_declination_deg=settings.magnetic_declination_deg,
        magnetic_inclination_deg=settings.magnetic_inclination_deg,
        trim_angle_of_attack_deg=trim_deg,
    )


def navigation_inputs(step: FlightStep) -> NavigationInputs:
    """What a stack reads at a control tick: the topics' values, in SI units, and the phase."""
    reported, sample = step.readings, step.sample
    east, north, up = reported.velocity_enu_mps
    return NavigationInputs(
        time_s=sample.time_s,
        latitude_deg=reported.latitude_deg,
        longitude_deg=reported.longitude_deg,
        altitude_m=reported.altitude_m,
        velocity_east_mps=east,
        velocity_north_mps=north,
        velocity_up_mps=up,
        magnetic_field_t=tuple(MICROTESLA_T * b for b in reported.magnetic_field_ut),
        static_pressure_pa=reported.static_pressure_pa,
        phase=step.phase.value,
    )


def fly_guided(
    inputs: OpeningInputs,
    controller: Controller,
    where: Optional[GuidedInputs] = None,
    settings: Optional[TelemetrySettings] = None,
    control_rate_hz: float = 10.0,
    glide_duration_s: float = 600.0,
    descent_model: str = DESCENT_MODEL_DEFAULT,
) -> GuidedFlightResult:
    """Fly one drop with ``controller`` in the loop at ``control_rate_hz``.

    ``where``: heading and air (the telemetry's heading and constant wind are taken from
    ``settings`` when ``where`` is None); ``settings``: deploy point, sensor noise and its seed,
    the magnetic field, the target for the landing summary; ``descent_model`` the plant's
    (:func:`parafoil_sim.model.plant.make_plant`).
    """
    if not (math.isfinite(control_rate_hz) and control_rate_hz > 0.0):
        raise ValueError(f'control_rate_hz = {control_rate_hz} must be finite and > 0')
    flight = Flight(inputs, settings, where, descent_model=descent_model)
    end_s = flight.t_f2_s + glide_duration_s  # a reefed drop's: infinite until disreef
    period_s = 1.0 / control_rate_hz
    tick = 0
    sample = flight.plant.sample()
    rows: list[tuple[float, float, float]] = []
    while not flight.plant.landed and sample.time_s < end_s:
        step = flight.step(min(tick * period_s, end_s), tick)
        end_s = flight.t_f2_s + glide_duration_s
        sample = step.sample
        command = controller.update(navigation_inputs(step))
        flight.plant.set_command(command.left, command.right)
        if not rows or rows[-1][1:] != flight.plant.command:
            rows.append((sample.time_s, *flight.plant.command))
        tick += 1
    landing = flight.landing(sample) if sample.landed else None
    schedule = BrakeSchedule(*zip(*rows, strict=True)) if rows else BrakeSchedule()
    return GuidedFlightResult(sample, landing, tick, schedule)
