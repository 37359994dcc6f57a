"""A fixed-step stepper of one drop, for the real-time node.

:meth:`OpeningStepper.advance_to` moves the state to any later simulated time with classical
Runge-Kutta steps of at most ``step_s``, never across t_f1 or t_f2: a step that would cross
a kink is cut at the kink, and the last step is cut to land on the requested time, so the
state is the model's trajectory at exactly that time. The loop is :func:`.kernels.advance`
on the one definition of the equations, compiled; touchdown is
:func:`.dynamics.rk4_step_to_ground`, as in the batch.

Steps and phases, for this stepper and :class:`.guided_stepper.GuidedStepper` alike
(:class:`FixedStepper`): ``step_s`` through the opening and, when a ``glide_step_s`` is
given, that longer step for every advance that starts at or after full opening (t_f2: the
coefficients are constant from there). :data:`PHASE_OF_STAGE` names the phase of a drop in
each stage of the model, as the node publishes it and the guidance reads it.
"""

from dataclasses import dataclass
import enum
import math
from typing import Callable, Iterable, Iterator, NamedTuple, Optional, Protocol

from . import compiled
from .dynamics import DropConstants, initial_state, SnatchConstants, Stage
from .parameters import OpeningInputs

#: Largest internal Runge-Kutta step through the opening offline, s (the steppers' default).
DEFAULT_STEP_S = 1e-3
#: Internal step after full opening (constant coefficients, time scale of seconds), s: the
#: node's and the offline closed loop's.
GLIDE_STEP_S = 2e-2
#: The real-time node's steps through the opening (:func:`opening_step_s`): at most
#: MAX_STEP_S (against solve_ivp on the validation case the stepper's force and speed agree
#: to 1e-8 relative at 5 ms, 1e-9 at 1 ms, at a fifth of the CPU time), at least MIN_STEP_S
#: (very short inflation stages), STEPS_PER_STAGE steps in the shorter stage otherwise.
MAX_STEP_S = 5e-3
MIN_STEP_S = 1e-4
STEPS_PER_STAGE = 50


def opening_step_s(inputs: OpeningInputs) -> float:
    """The node's step during the opening: a fiftieth of the shortest stage, within limits, s.

    With a reefed stage, whose disreef inflation and filling are timed by the speed at
    disreef (unknown at deploy), those two count at the deploy speed, with the initial
    inflation and the reefed stage (t_r).
    """
    if inputs.reefing_drag_area_ratio > 0.0:
        c = DropConstants.from_inputs(inputs)
        v_k = inputs.deploy_speed_mps
        stages = (c.t_f1_s, c.t_r1_s - c.t_f1_s, c.disreef_length_m / v_k,
                  c.filling_length_m / v_k)  # fmt: skip
        shortest = min(stages)
    else:
        shortest = min(inputs.t_f1_s, inputs.t_f2_s - inputs.t_f1_s)
    return min(MAX_STEP_S, max(MIN_STEP_S, shortest / STEPS_PER_STAGE))


class Phase(str, enum.Enum):
    """Phase of a drop; the value is the string published on the ``phase`` topic.

    The stages of the model give five (:data:`PHASE_OF_STAGE`; ``reefed`` and ``disreef``
    only with a reefed stage) and touchdown ``landed``;
    ``idle`` (no drop, or the end of its glide) and ``aborted`` belong to the runner.
    """

    IDLE = 'idle'
    INITIAL_INFLATION = 'initial_inflation'
    REEFED = 'reefed'
    DISREEF = 'disreef'
    FILLING = 'filling'
    GLIDING = 'gliding'
    LANDED = 'landed'
    ABORTED = 'aborted'

    def __str__(self) -> str:
        return self.value


#: The phase of a drop in flight, by stage of the model (t_f1 and t_f2 belong to filling;
#: with a reefed stage t_f1 belongs to ``reefed``, t_r1 to ``disreef``, t_d to filling).
PHASE_OF_STAGE = {
    Stage.INITIAL_INFLATION: Phase.INITIAL_INFLATION,
    Stage.REEFED: Phase.REEFED,
    Stage.DISREEF: Phase.DISREEF,
    Stage.FILLING: Phase.FILLING,
    Stage.FULLY_OPEN: Phase.GLIDING,
}


def phase_of(stage: Stage, landed: bool) -> Phase:
    """The phase of a state: ``landed`` on the ground, else its stage's."""
    return Phase.LANDED if landed else PHASE_OF_STAGE[stage]


class FixedStepper:
    """What the two steppers share: their steps, the switch to the glide's, time, touchdown.

    ``step_s`` (the step through the opening) and ``glide_step_s`` (None: ``step_s`` all the
    way) are public attributes and may change between calls of ``advance_to``.
    """

    def __init__(
        self, inputs: OpeningInputs, step_s: float, glide_step_s: Optional[float]
    ) -> None:
        glide = step_s if glide_step_s is None else glide_step_s
        for name, value in (('step_s', step_s), ('glide_step_s', glide)):
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f'{name} = {value} must be finite and > 0')
        self.inputs = inputs
        self.step_s = step_s
        self.glide_step_s = glide_step_s
        self._t_f2_s = inputs.t_f2_s  # derived from the inputs at each read (8 us)
        self._t = 0.0
        self._landed = False
        self.steps_taken = 0

    @property
    def time_s(self) -> float:
        """Simulated time of the current state, s."""
        return self._t

    @property
    def landed(self) -> bool:
        """True once the load reached the ground; the state then stays at touchdown."""
        return self._landed

    @property
    def t_f2_s(self) -> float:
        """End of filling as flown, s: with a reefed stage infinite until disreef t_r1."""
        return self._t_f2_s

    def next_step_s(self) -> float:
        """The largest step of the next advance: the glide's from full opening on, s."""
        if self.glide_step_s is not None and self._t >= self._t_f2_s:
            return self.glide_step_s
        return self.step_s


class Flown(Protocol):
    """What :func:`drop_times` reads of a plant (each stepper, the rigid body's too).

    Part of every plant's interface (:class:`.plant.Plant`).
    """

    @property
    def landed(self) -> bool:
        """True once the load reached the ground."""

    @property
    def t_f2_s(self) -> float:
        """End of filling as flown, s: a reefed drop's is infinite until disreef t_r1."""


def drop_end_s(plant: Flown, glide_duration_s: float) -> float:
    """The one rule of a drop's end: t_f2 as flown plus ``glide_duration_s``, s.

    A reefed drop's is infinite until disreef t_r1 (its t_f2 is set there). Read by
    :func:`drop_times` offline and by the node's ``DropSession`` on the wall clock.
    """
    return plant.t_f2_s + glide_duration_s


class DropTime(NamedTuple):
    """A time to advance a drop to; ``on_grid`` for one of the grid's or the drop's end."""

    time_s: float
    on_grid: bool


def drop_times(
    plant: Flown,
    glide_duration_s: float,
    every_s: float,
    stops: Iterable[float] = (),
    kinks: Callable[[], Iterable[float]] = tuple,
) -> Iterator[DropTime]:
    """The times to advance ``plant`` to, in order, until it lands or its drop ends.

    The drop's end is :func:`drop_end_s`, read again before each time, so a reefed drop's
    is infinite until disreef t_r1 and set there. The times are the grid
    0, ``every_s``, 2 ``every_s``, ... before the end, the end, and each of ``stops`` and of
    ``kinks()`` (read again too: a reefed drop's t_d and t_f2 are known at disreef) up to
    the end. The caller advances the plant to each time before it draws the next; a plant
    that has passed its end (a reefed drop whose step crossed disreef and the end set there)
    ends the times too.
    """
    stops = sorted(set(stops))
    k = s = 0
    last = -math.inf
    while not plant.landed:
        end = drop_end_s(plant, glide_duration_s)
        if last >= end:
            return
        while k * every_s <= last:
            k += 1
        while s < len(stops) and stops[s] <= last:
            s += 1
        grid = k * every_s
        t = min(grid, end)
        if s < len(stops):
            t = min(t, stops[s])
        t = min((x for x in kinks() if last < x < t), default=t)
        yield DropTime(t, t == grid or t == end)
        last = t


@dataclass(frozen=True)
class DropSample:
    """The state of a drop at one simulated time."""

    time_s: float
    velocity_mps: float
    path_angle_rad: float
    altitude_m: float
    downrange_m: float
    acceleration_mps2: float
    opening_force_n: float
    stage: Stage
    landed: bool


class OpeningStepper(FixedStepper):
    """Step one drop forward in simulated time.

    Parameters
    ----------
    inputs
        The validated model inputs of the drop.
    step_s
        Largest internal Runge-Kutta step, s (through the opening, with ``glide_step_s``).
    engine
        The implementation that runs: default the compiled one (:func:`.compiled.engine`),
        :func:`.compiled.plain_python` for the uncompiled definition.
    glide_step_s
        Largest step from full opening on (:class:`FixedStepper`); None: ``step_s``.
    """

    def __init__(
        self,
        inputs: OpeningInputs,
        step_s: float = DEFAULT_STEP_S,
        engine: Optional[compiled.Engine] = None,
        glide_step_s: Optional[float] = None,
    ) -> None:
        super().__init__(inputs, step_s, glide_step_s)
        self._engine = compiled.engine() if engine is None else engine
        self._c = DropConstants.from_inputs(inputs)
        self._t_f2_s = self._c.t_f2_s  # infinite until disreef with a reefed stage
        self._snatch = SnatchConstants.from_inputs(inputs)
        self._y = initial_state(inputs.row())
        self._landed = self._engine.deployed_on_ground(self._y[2], self._y[1], self._c)

    @property
    def t_r1_s(self) -> float:
        """Disreef t_r1 = t_f1 + t_r, s (t_f1 without a reefed stage)."""
        return self._c.t_r1_s

    def stage_for_step(self, t_s: float) -> Stage:
        """Stage whose law governs the step that starts at ``t_s``."""
        return Stage(self._engine.step_stage(t_s, self._c))

    def advance_to(self, t_s: float) -> 'DropSample':
        """Advance the state to simulated time ``t_s`` (not before the current time)."""
        if not math.isfinite(t_s):
            raise ValueError(f'target time {t_s} is not finite')
        if not self._landed and self._t < t_s:
            t, u, w, h, x, landed, steps, c = self._engine.advance(
                self._t, *self._y, self._landed, float(t_s), float(self.next_step_s()), self._c
            )
            self._t, self._y, self._landed = t, (u, w, h, x), landed
            # a reefed drop from disreef on: its t_d and t_f2 are known from there
            self._c, self._t_f2_s = c, c.t_f2_s
            self.steps_taken += steps
        return self.sample()

    def aero_forces_n(self) -> tuple[float, float]:
        """Drag and lift on the system at the current state, N (:func:`.dynamics.aero_forces_n`).

        Their vector sum over M is the aerodynamic acceleration, sqrt(D^2 + L^2) / M.
        """
        engine = self._engine
        u, w, h, _ = self._y
        stage = engine.stage_at(self._t, self._c)
        return engine.aero_forces_n(stage, self._t, u, w, h, self._c)

    def snatch_tension_n(self) -> float:
        """Line tension of the snatch at the current time, N (:func:`.dynamics.snatch_tension_n`).

        0 without a snatch and once the lines have gone slack; the line force at the load is
        the opening force plus this. The snatch does not change the state.
        """
        return self._engine.snatch_tension_n(self._t, self._snatch)

    def sample(self) -> 'DropSample':
        """Return the current state with its acceleration and opening force."""
        engine = self._engine
        t_s, (u, w, h, x) = self._t, self._y
        stage = engine.stage_at(t_s, self._c)
        accel, force = engine.state_force_n(stage, t_s, u, w, h, self._c)
        return DropSample(
            time_s=t_s,
            velocity_mps=math.hypot(u, w),
            path_angle_rad=math.atan2(w, u),
            altitude_m=h,
            downrange_m=x,
            acceleration_mps2=accel,
            opening_force_n=force,
            stage=Stage(stage),
            landed=self._landed,
        )
