"""simulate_opening's descent models: the body's figures, and the plant flown open loop.

``--descent-model rigid_body`` flies the drop through the one flight loop
(:class:`parafoil_sim.flight_loop.Flight`, the plant of :func:`.model.plant.make_plant`) under
the brake schedule, a tick at each time of the output grid (:func:`fly_plant`). Both models
report the figures of the body: :class:`BodyColumns` are the columns ``--csv`` adds (empty for
the point mass, and for the rigid body up to full opening, where the body starts), and
:class:`FinalMotion` the ``final_*`` keys ``--json`` adds (null where the point mass has no
such figure). Each list is declared once, as the fields of its class: the header and the
keys are derived from them. Angles are rigid_body.md's: roll positive right wing down, pitch
positive nose up, heading and yaw clockwise from north, rates in body axes (forward, right,
down) and the angles of attack and sideslip at the canopy.
"""

from dataclasses import asdict, dataclass, fields
import math
from typing import Optional

from ..flight_loop import Flight, FlightStep
from ..model.guided import BrakeSchedule, GuidedInputs, GuidedSample
from ..model.guided_solver import GuidedFlight
from ..model.parameters import OpeningInputs
from ..model.rigid_body import TRUTH_ALPHA, TRUTH_BETA, TRUTH_SLOPES
from ..model.rigid_stepper import RigidBodySample
from ..model.stepper import drop_times
from ..sensors.settings import TelemetrySettings


@dataclass(frozen=True)
class BodyColumns:
    """The body's columns of one ``--csv`` row; None (empty) where the body does not fly."""

    #: Roll phi, deg, positive right wing down.
    roll_deg: Optional[float] = None
    #: Pitch theta, deg, positive nose up.
    pitch_deg: Optional[float] = None
    #: Body rates p, q, r (forward, right, down axes), rad/s.
    roll_rate_radps: Optional[float] = None
    pitch_rate_radps: Optional[float] = None
    yaw_rate_radps: Optional[float] = None
    #: alpha = atan2(w_P, u_P) and beta = asin(v_P,y / |v_P|) at the canopy, deg.
    angle_of_attack_deg: Optional[float] = None
    sideslip_deg: Optional[float] = None

    @classmethod
    def of(cls, sample: GuidedSample) -> 'BodyColumns':
        """The columns at ``sample``: filled for a state of the rigid body, else empty."""
        if not isinstance(sample, RigidBodySample):
            return cls()
        p, q, r = sample.body_rates_radps
        return cls(
            roll_deg=math.degrees(sample.roll_rad),
            pitch_deg=math.degrees(sample.pitch_rad),
            roll_rate_radps=float(p),
            pitch_rate_radps=float(q),
            yaw_rate_radps=float(r),
            angle_of_attack_deg=math.degrees(sample.truth[TRUTH_ALPHA]),
            sideslip_deg=math.degrees(sample.truth[TRUTH_BETA]),
        )

    def values(self) -> tuple:
        """The cells in the order of :data:`BODY_COLUMNS`."""
        return tuple(asdict(self).values())


#: The columns ``--csv`` adds, in order: the fields of :class:`BodyColumns`.
BODY_COLUMNS: tuple[str, ...] = tuple(f.name for f in fields(BodyColumns))


@dataclass(frozen=True)
class FinalMotion:
    """The ``final_*`` keys ``--json`` adds: the motion of the centre of mass at the end.

    ``final_yaw_rate_radps`` is the rate of ``final_heading_deg`` (d psi / dt: the point
    mass's heading, the rigid body's yaw), ``final_ground_speed_mps`` the magnitude of the
    horizontal velocity over ground, ``final_vertical_speed_mps`` dh/dt (negative down, as
    the landing's). Roll, pitch, angle of attack and sideslip are the rigid body's (None,
    null, for the point mass, which has no attitude of its own).
    """

    final_roll_deg: Optional[float]
    final_pitch_deg: Optional[float]
    final_yaw_rate_radps: float
    final_ground_speed_mps: float
    final_vertical_speed_mps: float
    final_angle_of_attack_deg: Optional[float]
    final_sideslip_deg: Optional[float]

    def as_dict(self) -> dict[str, Optional[float]]:
        """``{key: value}`` in the order of the fields."""
        return asdict(self)

    @classmethod
    def of_point_mass(cls, flight: GuidedFlight) -> 'FinalMotion':
        """At the end of the point mass's flight, from the rate of its state there."""
        k = flight.slopes(flight.end_s)
        return cls(None, None, k[2], math.hypot(k[4], k[5]), k[3], None, None)

    @classmethod
    def of_body(cls, sample: RigidBodySample) -> 'FinalMotion':
        """At a state of the rigid body, from the rate of its state (O, rigid_body.md)."""
        k = sample.truth[TRUTH_SLOPES]  # (north, east, h, ...) per s
        body = BodyColumns.of(sample)
        return cls(
            body.roll_deg,
            body.pitch_deg,
            float(sample.yaw_rate_radps),
            math.hypot(float(k[0]), float(k[1])),
            float(k[2]),
            body.angle_of_attack_deg,
            body.sideslip_deg,
        )


#: The keys ``--json`` adds, in order: the fields of :class:`FinalMotion`.
FINAL_MOTION_KEYS: tuple[str, ...] = tuple(f.name for f in fields(FinalMotion))


@dataclass(frozen=True)
class PlantFlight:
    """A drop flown open loop by the flight loop: its ticks on the output grid.

    ``flight`` is the flight loop's :class:`~parafoil_sim.flight_loop.Flight` (its plant, its
    telemetry); ``steps`` its step at every time of the grid up to the end, the last at the
    end (touchdown, or full opening plus the glide).
    """

    flight: Flight
    steps: tuple[FlightStep, ...]

    @property
    def final(self) -> GuidedSample:
        """The last state."""
        return self.steps[-1].sample

    @property
    def end_s(self) -> float:
        """End of the drop, s."""
        return float(self.final.time_s)

    @property
    def landed(self) -> bool:
        """True if the load touched down."""
        return bool(self.final.landed)


def fly_plant(
    inputs: OpeningInputs,
    settings: TelemetrySettings,
    guided: GuidedInputs,
    brakes: BrakeSchedule,
    glide_duration_s: float,
    output_step_s: float,
    descent_model: str,
) -> PlantFlight:
    """Fly ``brakes`` open loop through the flight loop, a tick every ``output_step_s``.

    Each row of the schedule is a tick of its own (the plant holds its command from there,
    acting from full opening); the steps kept are those on the grid ``0, output_step_s, ...``
    before the end, and the last. The end is the flown t_f2 plus the glide
    (:func:`.model.stepper.drop_times`): a reefed drop's is known from disreef on.
    """
    flight = Flight(inputs, settings, guided, descent_model=descent_model)
    rows = [row for row in zip(brakes.time_s, brakes.left, brakes.right, strict=True)]
    times = drop_times(flight.plant, glide_duration_s, output_step_s, brakes.time_s)
    steps = []
    row = 0
    for tick, (t_s, on_grid) in enumerate(times):
        step = flight.step(t_s, tick)
        while row < len(rows) and rows[row][0] <= t_s:
            flight.plant.set_command(rows[row][1], rows[row][2])
            row += 1
        if on_grid or flight.plant.landed:
            steps.append(step)
    return PlantFlight(flight, tuple(steps))
