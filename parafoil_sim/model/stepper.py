"""A fixed-step stepper of one drop, for the real-time node.

:meth:`OpeningStepper.advance_to` moves the state to any later simulated time with classical
Runge-Kutta steps of at most ``step_s``, never across t_f1 or t_f2: a step that would cross
a kink is cut at the kink, and the last step is cut to land on the requested time, so the
state is the model's trajectory at exactly that time. The loop is :func:`.kernels.advance`
on the one definition of the equations, compiled; touchdown is
:func:`.dynamics.rk4_step_to_ground`, as in the batch.
"""

from dataclasses import dataclass
import math
from typing import Optional

from . import compiled
from .dynamics import DropConstants, initial_state, SnatchConstants, Stage
from .parameters import OpeningInputs

DEFAULT_STEP_S = 1e-3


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


class OpeningStepper:
    """Step one drop forward in simulated time.

    Parameters
    ----------
    inputs
        The validated model inputs of the drop.
    step_s
        Largest internal Runge-Kutta step, s. A public attribute: it may be changed between
        calls of :meth:`advance_to` (the node uses a longer step once the canopy is fully
        open and the coefficients are constant).
    engine
        The implementation that runs: default the compiled one (:func:`.compiled.engine`),
        :func:`.compiled.plain_python` for the uncompiled definition.
    """

    def __init__(
        self,
        inputs: OpeningInputs,
        step_s: float = DEFAULT_STEP_S,
        engine: Optional[compiled.Engine] = None,
    ) -> None:
        if not (math.isfinite(step_s) and step_s > 0.0):
            raise ValueError(f'step_s = {step_s} must be finite and > 0')
        self._engine = compiled.engine() if engine is None else engine
        self.inputs = inputs
        self.step_s = step_s
        self._c = DropConstants.from_inputs(inputs)
        self._snatch = SnatchConstants.from_inputs(inputs)
        self._t = 0.0
        self._y = initial_state(inputs.row())
        self._landed = self._engine.deployed_on_ground(self._y[2], self._y[1], self._c)
        self.steps_taken = 0

    @property
    def time_s(self) -> float:
        """Simulated time of the current state, s."""
        return self._t

    @property
    def landed(self) -> bool:
        """True once the altitude reached zero; the state then stays at touchdown."""
        return self._landed

    def stage_for_step(self, t_s: float) -> Stage:
        """Stage whose law governs the step that starts at ``t_s``."""
        return Stage(self._engine.step_stage(t_s, self._c))

    def advance_to(self, t_s: float) -> 'DropSample':
        """Advance the state to simulated time ``t_s`` (not before the current time)."""
        if not math.isfinite(t_s):
            raise ValueError(f'target time {t_s} is not finite')
        if not self._landed and self._t < t_s:
            t, u, w, h, x, landed, steps = self._engine.advance(
                self._t, *self._y, self._landed, float(t_s), float(self.step_s), self._c
            )
            self._t, self._y, self._landed = t, (u, w, h, x), landed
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
