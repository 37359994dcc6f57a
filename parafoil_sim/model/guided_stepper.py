"""One guided drop stepped in simulated time: the node's engine and the open-loop flights.

:class:`GuidedStepper` is to :mod:`.guided` what :class:`.stepper.OpeningStepper` is to
:mod:`.dynamics`: fixed RK4 steps (:func:`.guided.guided_step_to_ground`, looped by
:func:`.kernels.guided_advance`), never across t_f1, t_f2, a row of the wind profile or a
change of command, ending exactly on the requested time or at touchdown; a reefed drop also
at t_r1 and t_d, going on from disreef with the times from its airspeed there
(:func:`.dynamics.disreef_constants`; its t_f2 is known from then on, :attr:`t_f2_s`). The
engine is the compiled one by default (:func:`.compiled.engine`), the plain definition on
request. Its steps and the switch to the glide's are :class:`.stepper.FixedStepper`'s.
"""

import math
from typing import Optional

from . import compiled
from .dynamics import deployed_on_ground, DropConstants, stage_at
from .guided import BrakeSchedule, GuidedInputs, GuidedSample, initial_state
from .kinematics import acting_brakes, PointMassKinematics
from .parameters import InputError, OpeningInputs
from .stepper import DEFAULT_STEP_S, drop_times, FixedStepper, GLIDE_STEP_S


def checked_command(left: float, right: float) -> tuple[float, float]:
    """A plant's brake command ``(left, right)`` as floats, each in [0, 1].

    Raises
    ------
    InputError
        Naming the side that is NaN, infinite or outside [0, 1].
    """
    for name, value in (('left', left), ('right', right)):
        if not (math.isfinite(value) and 0.0 <= value <= 1.0):
            raise InputError(f'{name} brake = {value!r} is outside [0, 1]')
    return float(left), float(right)


class GuidedStepper(FixedStepper):
    """Step one guided drop forward in simulated time with fixed RK4 steps.

    Steps never cross a kink (t_f1, t_r1, t_d, t_f2) and end exactly on the requested time; a
    reefed drop's t_d and t_f2 are set at disreef t_r1 from the airspeed there, and its
    :attr:`kinematics` go on with them. The brake command
    is held between calls of :meth:`advance_to` (so a change of command is a step boundary)
    and acts from full opening on. ``step_s`` and ``glide_step_s`` as in
    :class:`.stepper.OpeningStepper`. :attr:`kinematics` is the truth of its states, on the
    drop's constants (computed once, here).
    """

    def __init__(
        self,
        inputs: OpeningInputs,
        guided: Optional[GuidedInputs] = None,
        step_s: float = DEFAULT_STEP_S,
        engine: Optional[compiled.Engine] = None,
        glide_step_s: Optional[float] = None,
    ) -> None:
        super().__init__(inputs, step_s, glide_step_s)
        self.guided = guided or GuidedInputs()
        self._engine = compiled.engine() if engine is None else engine
        self._c = DropConstants.from_inputs(inputs)
        self._t_f2_s = self._c.t_f2_s  # infinite until disreef with a reefed stage
        self._g = self.guided.constants(inputs)
        self.kinematics = PointMassKinematics(inputs, self.guided, self._c, self._g)
        self._y = initial_state(inputs, self.guided)
        self._landed = deployed_on_ground(self._y[3], math.sin(self._y[1]), self._c)
        self.command = (0.0, 0.0)

    @property
    def state(self) -> tuple:
        """The state ``(v, theta, psi, h, E, N, phi, s)``."""
        return self._y

    @property
    def guided_constants(self):
        """The drop's :class:`.guided.GuidedConstants` (what the equations take of its air)."""
        return self._g

    def restore(self, t_s: float, state: tuple, landed: bool) -> None:
        """Take the state ``(v, theta, psi, h, E, N, phi, s)`` at ``t_s`` back, flown elsewhere.

        The lockstep loop (:mod:`parafoil_sim.guidance.lockstep`) flies the glide of many
        drops with this stepper's kernel (:func:`.kernels.guided_advance`) and hands the last
        state back, for the sample and the landing.
        """
        self._t, self._y, self._landed = float(t_s), tuple(float(x) for x in state), bool(landed)

    def set_command(self, left: float, right: float) -> None:
        """Hold the brake command ``(left, right)``, each in [0, 1], from the current time."""
        self.command = checked_command(left, right)

    def advance_to(self, t_s: float) -> GuidedSample:
        """Advance the state to simulated time ``t_s`` (not before the current time)."""
        if not math.isfinite(t_s):
            raise ValueError(f'target time {t_s} is not finite')
        return self._tick(float(t_s))

    def brakes_in_effect(self) -> tuple[float, float]:
        """The brakes acting now: zero before full opening, the command after."""
        return acting_brakes(stage_at(self._t, self._c), *self.command)

    def sample(self) -> GuidedSample:
        """The current state with its acceleration, opening force and brakes."""
        return self._tick(self._t)

    def _tick(self, t_s: float) -> GuidedSample:
        # one compiled call (kinematics.guided_tick): the advance, then the sample's
        # acceleration, force and brakes, and its truth, which the kinematics hold for it
        left, right = self.command
        self._t, self._y, self._landed, steps, c, stage, *brakes, accel, force, truth = (
            self._engine.guided_tick(
                self._t, self._y, self._landed, t_s, float(self.next_step_s()), self._c,
                self._g, left, right,
            )
        )  # fmt: skip
        if math.isinf(self._t_f2_s) and math.isfinite(c.t_f2_s):  # a reefed drop at disreef
            self._c, self._t_f2_s = c, c.t_f2_s  # its t_d and t_f2 from here on
            self.kinematics.constants = c
        self.steps_taken += steps
        sample = GuidedSample.from_state(
            self._t, self._y, accel, force, stage, self._landed, tuple(brakes)
        )
        self.kinematics.remember(sample, truth)
        return sample


def fly(
    inputs: OpeningInputs,
    guided: Optional[GuidedInputs] = None,
    brakes: Optional[BrakeSchedule] = None,
    glide_duration_s: float = 10.0,
    output_step_s: float = 0.05,
    step_s: float = DEFAULT_STEP_S,
    glide_step_s: float = GLIDE_STEP_S,
) -> list[GuidedSample]:
    """One guided drop with the stepper, open loop: samples every ``output_step_s``.

    Runs from line stretch to touchdown or ``t_f2 + glide_duration_s``; the brake schedule's
    row times and the kinks are step boundaries and samples. A reefed drop reaches disreef
    t_r1 (a kink) before its end is known; its t_f2 is set there (the times and the end:
    :func:`.stepper.drop_times`). Returns the samples, the last one at the end of the drop.
    """
    brakes = brakes or BrakeSchedule()
    stepper = GuidedStepper(inputs, guided, step_s, glide_step_s=glide_step_s)
    rows = dict(zip(brakes.time_s, zip(brakes.left, brakes.right, strict=True), strict=True))
    samples: list[GuidedSample] = []

    def kinks() -> tuple[float, ...]:
        c = stepper.kinematics.constants
        return c.t_f1_s, c.t_r1_s, c.t_d_s, c.t_f2_s

    for t, _ in drop_times(stepper, glide_duration_s, output_step_s, rows, kinks):
        sample = stepper.advance_to(t)
        if t in rows:
            stepper.set_command(*rows[t])
        samples.append(sample if t not in rows else stepper.sample())
    return samples
