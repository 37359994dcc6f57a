"""Many guided drops flown in lockstep: one control tick of all of them at a time.

The loop of :func:`.flight.fly_guided` for many drops at once, with a
:class:`~.batch.BatchController` in it: every drop ticks at the same times (the grid 0,
1/rate, 2/rate, ... of :func:`parafoil_sim.model.stepper.drop_times`, each drop's end at its
own t_f2 + ``glide_duration_s``), so the readings of all those still flying are handed to
the controller together, and its brakes held by each to the next tick (acting from full
opening). Each drop is the same flight as alone:

- Through the opening (a drop before t_f2, a rigid body before it has started) it is its
  own :class:`~parafoil_sim.flight_loop.Flight`, stepped and read exactly as by
  ``fly_guided`` (1 ms steps, kinks, a reefed drop's disreef, the rigid body's start).
- From then on its plant's state is flown by the compiled kernels of
  :mod:`parafoil_sim.model.fleet` for all such drops in one call a tick (the steppers' own
  loops at their glide step), which also give what the navigation instruments read there
  (the one-flight truth's functions); this tick's noise of all the noisy ones, drawn in one
  call (:func:`~parafoil_sim.sensors.noise.tick_normals`: each drop's numbers those of
  :meth:`~parafoil_sim.sensors.noise.SensorNoise.standard_normals` of its seed), is added
  by the telemetry's own :func:`~parafoil_sim.sensors.telemetry.navigation_readings`. At
  touchdown or the end the state is handed back to the drop's plant, whose sample and
  landing summary are the result.

The readings are those of :func:`.flight.navigation_inputs` (fix, GNSS velocity, field in
tesla, static pressure, phase); a state that is not finite is refused as the flight loop
does (FloatingPointError), a command that is not brakes in [0, 1] as the plant does
(:func:`parafoil_sim.model.guided_stepper.checked_command`: InputError).
"""

from dataclasses import dataclass
import math
from typing import Optional, Sequence

import numpy as np

from ..flight_loop import Flight, not_finite
from ..model import compiled, fleet
from ..model.dynamics import Stage
from ..model.geodesy import geodetic_deg
from ..model.guided import GuidedSample
from ..model.guided_stepper import checked_command, GuidedStepper
from ..model.rigid_stepper import RigidBodyStepper
from ..model.stepper import drop_end_s, Phase, PHASE_OF_STAGE
from ..sensors.landing import LandingSummary
from ..sensors.noise import NoiseDraw, SensorNoise, tick_normals
from ..sensors.telemetry import navigation_readings
from .batch import BatchController, NavigationBatch
from .flight import MICROTESLA_T, navigation_inputs

#: The published phase of a state, by its stage's number (a landed state's is ``landed``).
PHASE_BY_STAGE = np.array([PHASE_OF_STAGE[Stage(k)].value for k in range(len(Stage))])


@dataclass(frozen=True)
class LockstepResult:
    """How one drop of a lockstep flight ended: its last state and, if it landed, the summary."""

    final: GuidedSample
    landing: Optional[LandingSummary]
    control_ticks: int


class _Glides:
    """The glides of the drops of one plant kind, flown by one kernel of :mod:`.fleet`."""

    def __init__(self, engine, kernel, flights: Sequence[Flight], state_size: int) -> None:
        n = len(flights)
        self.engine, self.kernel = engine, kernel
        self.t = np.zeros(n)
        self.y = np.zeros((n, state_size))
        self.landed = np.zeros(n, dtype=bool)
        self.left, self.right = np.zeros(n), np.zeros(n)
        self.step_s = math.nan
        self.cs = self.gs = None

    def take(self, i: int, plant, constants, state) -> None:
        """Fly drop ``i``'s plant from its current state here."""
        self.t[i], self.y[i], self.landed[i] = plant.time_s, state, plant.landed
        self.left[i], self.right[i] = plant.command
        self.cs[i], self.gs[i] = constants, plant.guided_constants

    def advance(self, flights: np.ndarray, targets: np.ndarray, field: np.ndarray) -> np.ndarray:
        """Advance ``flights`` to ``targets``: their navigation truth (:mod:`.fleet`'s columns)."""
        out = np.empty((len(flights), fleet.TRUTH_COLUMNS))
        self.kernel(flights, self.t, self.y, self.landed, targets, self.step_s, self.cs, self.gs,
                    self.left, self.right, field, out)  # fmt: skip
        return out


def _glides_of(engine, flights: Sequence[Flight]) -> dict:
    """The point-mass and rigid-body glides of ``flights``, keyed by plant class."""
    glides = {}
    for cls, kernel, size in (
        (GuidedStepper, engine.point_mass_ticks, 8),
        (RigidBodyStepper, engine.rigid_ticks, 14),
    ):
        plants = [f.plant for f in flights if isinstance(f.plant, cls)]
        if not plants:
            continue
        glide = _Glides(engine, kernel, flights, size)
        glide.step_s = float(plants[0].glide_step_s)
        if any(float(p.glide_step_s) != glide.step_s for p in plants):
            raise ValueError('the drops of a lockstep flight share their glide step')
        # every drop's slot, until it is taken: some drop's constants, of the one type
        first = _constants(plants[0])
        glide.cs = engine.sequence([first] * len(flights))
        glide.gs = engine.sequence([plants[0].guided_constants] * len(flights))
        glides[cls] = glide
    return glides


def _constants(plant):
    return plant.constants if isinstance(plant, RigidBodyStepper) else plant.kinematics.constants


def _in_glide(plant) -> bool:
    """Whether ``plant`` flies its glide from here (the kernels' part of the flight)."""
    if isinstance(plant, RigidBodyStepper):
        return plant.state is not None
    return plant.time_s >= plant.t_f2_s


class _Readings:
    """The readings of every drop at one tick (rows by drop number), as the batch takes them."""

    FIELDS = (
        'latitude_deg',
        'longitude_deg',
        'altitude_m',
        'velocity_east_mps',
        'velocity_north_mps',
        'velocity_up_mps',
        'static_pressure_pa',
        'state_time_s',
    )

    def __init__(self, n: int) -> None:
        for name in self.FIELDS:
            setattr(self, name, np.zeros(n))
        self.magnetic_field_t = np.zeros((n, 3))
        self.phase = np.full(n, Phase.IDLE.value, dtype=PHASE_BY_STAGE.dtype)

    def set_one(self, i: int, step) -> None:
        """Drop ``i``'s row from one flight step (:func:`.flight.navigation_inputs`)."""
        inputs = navigation_inputs(step)
        for name in self.FIELDS[:-1]:
            getattr(self, name)[i] = getattr(inputs, name)
        self.state_time_s[i] = inputs.time_s
        self.magnetic_field_t[i] = inputs.magnetic_field_t
        self.phase[i] = inputs.phase

    def batch(self, time_s: float, flights: np.ndarray) -> NavigationBatch:
        """The batch of ``flights`` (ascending drop numbers)."""
        values = {name: getattr(self, name)[flights] for name in self.FIELDS}
        return NavigationBatch(
            time_s=time_s,
            flights=flights,
            magnetic_field_t=self.magnetic_field_t[flights],
            phase=self.phase[flights],
            **values,
        )


def fly_lockstep(
    flights: Sequence[Flight],
    controller: BatchController,
    control_rate_hz: float = 10.0,
    glide_duration_s: float = 600.0,
    engine: Optional[compiled.Engine] = None,
) -> list[LockstepResult]:
    """Fly ``flights`` (new, at line stretch) in lockstep with ``controller`` in the loop.

    Flight k of ``controller`` is ``flights[k]``; ``engine`` the kernels' (default the
    compiled one). Returns each drop's :class:`LockstepResult`, in order: the same as
    :func:`.flight.fly_guided` gives it alone, on the same tick times, steps and noise.

    Raises
    ------
    FloatingPointError
        A drop's state is not finite.
    InputError
        A command is not brakes in [0, 1] (:func:`.guided_stepper.checked_command`).
    """
    if not (math.isfinite(control_rate_hz) and control_rate_hz > 0.0):
        raise ValueError(f'control_rate_hz = {control_rate_hz} must be finite and > 0')
    engine = compiled.engine() if engine is None else engine
    n = len(flights)
    every_s = 1.0 / control_rate_hz
    glides = _glides_of(engine, flights)
    kind = {cls: np.array([isinstance(f.plant, cls) for f in flights]) for cls in glides}
    in_glide = np.zeros(n, dtype=bool)
    end_s = np.full(n, math.inf)  # of the drops in their glide: drop_end_s
    flying = np.array([not f.plant.landed for f in flights], dtype=bool)
    ticks = np.zeros(n, dtype=int)
    last = [f.plant.sample() for f in flights]  # each drop's last sample, while not glided
    generators = [f.telemetry.sensor_noise for f in flights]
    scale = np.array([np.zeros(SensorNoise.COUNT) if s is None else s.scale for s in generators])
    keys = np.array([(0, 0) if s is None else s.key for s in generators], dtype=np.uint64)
    noisy = np.array([s is not None for s in generators], dtype=bool)
    planes = np.array([f.telemetry.plane.constants for f in flights]).T
    field = np.array([f.telemetry.field_enu_ut for f in flights], dtype=float)
    normals = np.zeros((n, SensorNoise.COUNT))
    readings = _Readings(n)
    tick = 0
    while flying.any():
        grid_s = tick * every_s
        active = np.flatnonzero(flying)
        gliding = in_glide[active]
        opening_rows = np.flatnonzero(~gliding)  # rows of active, and their drops
        opening = active[opening_rows]
        for i in opening:
            plant = flights[i].plant
            step = flights[i].step(min(grid_s, drop_end_s(plant, glide_duration_s)), tick)
            last[i] = step.sample
            readings.set_one(i, step)
        kinds = []  # each plant kind's gliding drops: a mask of active's rows, their numbers
        for cls, glide in glides.items():
            mine = gliding & kind[cls][active]
            kinds.append((glide, mine, active[mine]))
        for glide, _, rows in kinds:
            if len(rows):
                _glide_readings(glide, rows, np.minimum(grid_s, end_s[rows]), field, normals,
                                keys, noisy, scale, planes, tick, readings)  # fmt: skip
        left, right = controller.update_batch(readings.batch(grid_s, active))
        left, right = np.asarray(left, dtype=float), np.asarray(right, dtype=float)
        # in [0, 1] (NaN and infinities are not)
        brakes = (left >= 0.0) & (left <= 1.0) & (right >= 0.0) & (right <= 1.0)
        if not brakes.all():
            row = int(np.flatnonzero(~brakes)[0])
            checked_command(float(left[row]), float(right[row]))  # raises, naming the side
        ticks[active] += 1
        for glide, mine, rows in kinds:
            flying[rows] = ~glide.landed[rows] & (glide.t[rows] < end_s[rows])
            # the brakes held to the next tick; a drop that ends keeps those of its last step
            held = mine & flying[active]
            glide.left[active[held]], glide.right[active[held]] = left[held], right[held]
        for row, i in zip(opening_rows.tolist(), opening.tolist(), strict=True):
            plant = flights[i].plant
            plant.set_command(float(left[row]), float(right[row]))
            end = drop_end_s(plant, glide_duration_s)
            flying[i] = not plant.landed and plant.time_s < end
            if flying[i] and _in_glide(plant):
                glides[type(plant)].take(i, plant, _constants(plant), plant.state)
                in_glide[i] = True
                end_s[i] = end
        tick += 1
    results = []
    for i, f in enumerate(flights):
        sample = last[i]
        if in_glide[i]:
            glide = glides[type(f.plant)]
            f.plant.set_command(glide.left[i], glide.right[i])  # those of its last step
            f.plant.restore(glide.t[i], glide.y[i], glide.landed[i])
            sample = f.plant.sample()
        landing = f.landing(sample) if sample.landed else None
        results.append(LockstepResult(sample, landing, int(ticks[i])))
    return results


def _glide_readings(glide, rows, targets, field, normals, keys, noisy, scale, planes, tick,
                    readings):  # fmt: skip
    """Advance the gliding drops ``rows`` to ``targets`` and set their readings at ``tick``."""
    truth = glide.advance(rows, targets, field)
    finite = truth[:, fleet.FINITE]
    if not finite.all():
        raise not_finite(glide.t[rows[np.flatnonzero(finite == 0.0)[0]]])
    noisy_rows = rows[noisy[rows]]
    if len(noisy_rows):  # the noisy drops' numbers of this tick, in one call
        tick_normals(keys, noisy_rows, tick, normals, glide.engine)
    noise = NoiseDraw.of((normals[rows] * scale[rows]).T)
    plane = planes[:, rows]

    def geodetic(east_m, north_m, altitude_m):
        return geodetic_deg(*plane, east_m, north_m, altitude_m)

    column = truth.T
    lat, lon, altitude, pressure, velocity, magnetic = navigation_readings(
        geodetic,
        column[fleet.EAST],
        column[fleet.NORTH],
        column[fleet.ALTITUDE],
        column[fleet.PRESSURE],
        (column[fleet.VELOCITY_EAST], column[fleet.VELOCITY_NORTH], column[fleet.VELOCITY_UP]),
        (column[fleet.FIELD_X], column[fleet.FIELD_Y], column[fleet.FIELD_Z]),
        noise,
    )
    readings.latitude_deg[rows], readings.longitude_deg[rows] = lat, lon
    readings.altitude_m[rows], readings.static_pressure_pa[rows] = altitude, pressure
    readings.velocity_east_mps[rows] = velocity[0]
    readings.velocity_north_mps[rows] = velocity[1]
    readings.velocity_up_mps[rows] = velocity[2]
    readings.magnetic_field_t[rows] = MICROTESLA_T * np.array(magnetic).T
    readings.state_time_s[rows] = glide.t[rows]
    stage = column[fleet.STAGE].astype(int)
    readings.phase[rows] = np.where(glide.landed[rows], Phase.LANDED.value, PHASE_BY_STAGE[stage])
