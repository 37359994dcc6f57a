"""The equations of the opening: inflation law, point-mass dynamics and opening force.

Every function here takes floats or numpy arrays (one element per drop), so the single-drop
solver, the real-time stepper and the vectorised batch all evaluate the same expressions.

State ``y = (v, theta, h, x)``: speed along the path (m/s), path angle below the horizon
(rad), altitude (m), downrange distance (m). Time ``t = 0`` at line stretch.

The paper prints the path-angle equation as ``M v dtheta/dt = L - M g cos(theta)``. With
theta positive below the horizon, as its speed equation implies, that sign lets gravity lift
the path and the trajectory loops over. The sign used here is the physical one::

    dv/dt     = g sin(theta) - q (CA)_D / M
    dtheta/dt = (g cos(theta) - q (CA)_L / M) / v
"""

from dataclasses import dataclass
import enum
import math
from typing import Any

import numpy as np

from .atmosphere import density_kgpm3, G0_MPS2
from .parameters import OpeningInputs


class Stage(enum.IntEnum):
    """The three stages of the inflation law, separated by kinks at t_f1 and t_f2."""

    INITIAL_INFLATION = 0
    FILLING = 1
    FULLY_OPEN = 2


@dataclass(frozen=True)
class DropConstants:
    """The derived constants of one drop, or of many (then every field is an array)."""

    load_mass_kg: Any
    total_mass_kg: Any
    drag_area_initial_m2: Any
    drag_area_spread_m2: Any
    drag_area_full_m2: Any
    lift_area_full_m2: Any
    inflation_exponent: Any
    t_f1_s: Any
    t_f2_s: Any

    @classmethod
    def from_inputs(cls, inputs: OpeningInputs) -> 'DropConstants':
        """Derive the constants of one validated drop."""
        return cls(
            load_mass_kg=inputs.load_mass_kg,
            total_mass_kg=inputs.total_mass_kg,
            drag_area_initial_m2=inputs.drag_area_initial_m2,
            drag_area_spread_m2=inputs.drag_area_spread_m2,
            drag_area_full_m2=inputs.drag_area_full_m2,
            lift_area_full_m2=inputs.lift_area_full_m2,
            inflation_exponent=inputs.inflation_exponent,
            t_f1_s=inputs.t_f1_s,
            t_f2_s=inputs.t_f2_s,
        )

    def stage_start_s(self, stage: Stage):
        """Time at which ``stage`` begins, s."""
        return (0.0, self.t_f1_s, self.t_f2_s)[stage]

    def stage_at(self, t_s: float) -> Stage:
        """Stage that holds time ``t_s`` (one drop): t_f1 belongs to filling, as in Eq. 4."""
        if t_s < self.t_f1_s:
            return Stage.INITIAL_INFLATION
        if t_s <= self.t_f2_s:
            return Stage.FILLING
        return Stage.FULLY_OPEN


def aero_areas_m2(stage: Stage, t_s, c: DropConstants):
    """Drag and lift areas ``((CA)_D, (CA)_L)`` in m^2 at time ``t_s`` within ``stage``.

    The caller says which stage the time lies in, so that an integrator working stage by
    stage never evaluates the law of the neighbouring stage across a kink.
    """
    if stage == Stage.INITIAL_INFLATION:
        fraction = _clip_unit(t_s / c.t_f1_s) ** c.inflation_exponent
        drag = c.drag_area_initial_m2 + (c.drag_area_spread_m2 - c.drag_area_initial_m2) * fraction
        return drag, 0.0
    if stage == Stage.FILLING:
        fraction = _clip_unit((t_s - c.t_f1_s) / (c.t_f2_s - c.t_f1_s))
        drag = c.drag_area_spread_m2 + (c.drag_area_full_m2 - c.drag_area_spread_m2) * fraction
        return drag, c.lift_area_full_m2 * fraction
    return c.drag_area_full_m2, c.lift_area_full_m2


def _clip_unit(x):
    if isinstance(x, float):
        return min(max(x, 0.0), 1.0)
    return np.clip(x, 0.0, 1.0)


def derivatives(stage: Stage, t_s, v_mps, theta_rad, h_m, c: DropConstants):
    """Time derivatives ``(dv/dt, dtheta/dt, dh/dt, dx/dt)`` of the state."""
    drag_m2, lift_m2 = aero_areas_m2(stage, t_s, c)
    q_over_m = 0.5 * density_kgpm3(h_m) * v_mps * v_mps / c.total_mass_kg
    trig = math if isinstance(theta_rad, float) else np
    sin_theta = trig.sin(theta_rad)
    cos_theta = trig.cos(theta_rad)
    dv = G0_MPS2 * sin_theta - q_over_m * drag_m2
    dtheta = (G0_MPS2 * cos_theta - q_over_m * lift_m2) / v_mps
    return dv, dtheta, -v_mps * sin_theta, v_mps * cos_theta


def component_derivatives(stage: Stage, t_s, u_mps, w_mps, h_m, c: DropConstants):
    """The same equations in velocity components, for the vectorised batch.

    ``u = v cos(theta)`` (downrange) and ``w = v sin(theta)`` (downward). Drag acts against
    the velocity and lift normal to it, which is what the path form says::

        du/dt = q ((CA)_L w - (CA)_D u) / (M v)
        dw/dt = g - q ((CA)_D w + (CA)_L u) / (M v)

    It needs no trigonometric function per evaluation. Returns ``(du/dt, dw/dt, dh/dt,
    dv/dt)``; the last is the path acceleration of :func:`derivatives`, for Eq. 2.
    """
    drag_m2, lift_m2 = aero_areas_m2(stage, t_s, c)
    v_mps = np.sqrt(u_mps * u_mps + w_mps * w_mps)
    q_over_mv = 0.5 * density_kgpm3(h_m) * v_mps / c.total_mass_kg
    du = q_over_mv * (lift_m2 * w_mps - drag_m2 * u_mps)
    dw = G0_MPS2 - q_over_mv * (drag_m2 * w_mps + lift_m2 * u_mps)
    dv = G0_MPS2 * w_mps / v_mps - q_over_mv * v_mps * drag_m2
    return du, dw, -w_mps, dv


def opening_force_n(accel_mps2, theta_rad, load_mass_kg):
    """Opening force F_k of the paper's Eq. 2, N, from the path acceleration dv/dt."""
    trig = math if isinstance(theta_rad, float) else np
    return force_from_direction_n(
        accel_mps2, trig.cos(theta_rad), trig.sin(theta_rad), load_mass_kg
    )


def force_from_direction_n(accel_mps2, cos_theta, sin_theta, load_mass_kg):
    """Eq. 2 with the path direction given by its cosine and sine, N."""
    horizontal = accel_mps2 * cos_theta
    vertical = G0_MPS2 - accel_mps2 * sin_theta
    return load_mass_kg * np.sqrt(horizontal * horizontal + vertical * vertical)


def pitch_angle_rad(accel_mps2, theta_rad):
    """Angle omega of the opening force of Eq. 2, rad."""
    return np.arctan2(G0_MPS2 - accel_mps2 * np.sin(theta_rad), accel_mps2 * np.cos(theta_rad))


def glide_path_angle_rad(inputs: OpeningInputs) -> float:
    """Steady-glide path angle atan((CA)_D,s / (CA)_L,s), rad (check 3 of the spec)."""
    return float(np.arctan2(inputs.drag_area_full_m2, inputs.lift_area_full_m2))
