"""A fixed-step stepper of one drop, for the real-time node.

:meth:`OpeningStepper.advance_to` moves the state to any later simulated time with classical
Runge-Kutta steps of at most ``step_s``, never across t_f1 or t_f2: a step that would cross
a kink is cut at the kink, and the last step is cut to land on the requested time, so the
state is the model's trajectory at exactly that time.
"""

from dataclasses import dataclass
import math

import numpy as np

from .dynamics import derivatives, DropConstants, opening_force_n, Stage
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
    """

    def __init__(self, inputs: OpeningInputs, step_s: float = DEFAULT_STEP_S) -> None:
        if not (math.isfinite(step_s) and step_s > 0.0):
            raise ValueError(f'step_s = {step_s} must be finite and > 0')
        self.inputs = inputs
        self.step_s = step_s
        self._c = DropConstants.from_inputs(inputs)
        self._kinks = (inputs.t_f1_s, inputs.t_f2_s)
        self._t = 0.0
        self._y = np.array(
            [inputs.deploy_speed_mps, inputs.deploy_angle_rad, inputs.deploy_altitude_m, 0.0]
        )
        self._landed = inputs.deploy_altitude_m <= 0.0 and math.sin(inputs.deploy_angle_rad) > 0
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
        if t_s < self._kinks[0]:
            return Stage.INITIAL_INFLATION
        if t_s < self._kinks[1]:
            return Stage.FILLING
        return Stage.FULLY_OPEN

    def advance_to(self, t_s: float) -> DropSample:
        """Advance the state to simulated time ``t_s`` (not before the current time)."""
        if not math.isfinite(t_s):
            raise ValueError(f'target time {t_s} is not finite')
        while not self._landed and self._t < t_s:
            stage = self.stage_for_step(self._t)
            end = t_s
            for kink in self._kinks:
                if self._t < kink < end:
                    end = kink
            end = min(end, self._t + self.step_s)
            y_next = self._rk4(stage, self._t, self._y, end - self._t)
            self.steps_taken += 1
            if y_next[2] < 0.0 <= self._y[2]:  # from the ground too (deployed at h = 0)
                fraction = self._y[2] / (self._y[2] - y_next[2])
                dt = (end - self._t) * fraction
                self._y = self._rk4(stage, self._t, self._y, dt)
                self._y[2] = 0.0
                self._t += dt
                self._landed = True
                break
            self._t = end  # exactly on a kink when cut there: the next step is the next stage
            self._y = y_next
        return self.sample()

    def sample(self) -> DropSample:
        """Return the current state with its acceleration and opening force."""
        t_s, (v, theta, h, x) = self._t, self._y
        stage = self._c.stage_at(t_s)
        accel = float(derivatives(stage, t_s, v, theta, h, self._c)[0])
        return DropSample(
            time_s=t_s,
            velocity_mps=float(v),
            path_angle_rad=float(theta),
            altitude_m=float(h),
            downrange_m=float(x),
            acceleration_mps2=accel,
            opening_force_n=float(opening_force_n(accel, theta, self._c.load_mass_kg)),
            stage=stage,
            landed=self._landed,
        )

    def _rk4(self, stage: Stage, t_s: float, y: np.ndarray, dt: float) -> np.ndarray:
        """One classical Runge-Kutta step.

        On plain floats: for a 4-element state numpy costs more in call overhead than it saves.
        """
        c = self._c
        v, theta, h, x = (float(value) for value in y)

        def f(t, v_, theta_, h_):
            return derivatives(stage, t, v_, theta_, h_, c)

        half = 0.5 * dt
        a1 = f(t_s, v, theta, h)
        a2 = f(t_s + half, v + half * a1[0], theta + half * a1[1], h + half * a1[2])
        a3 = f(t_s + half, v + half * a2[0], theta + half * a2[1], h + half * a2[2])
        a4 = f(t_s + dt, v + dt * a3[0], theta + dt * a3[1], h + dt * a3[2])
        sixth = dt / 6.0
        return np.array(
            [
                base + sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
                for base, k1, k2, k3, k4 in zip((v, theta, h, x), a1, a2, a3, a4, strict=True)
            ]
        )
