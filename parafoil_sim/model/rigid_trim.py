"""The rigid body's trim: the steady straight glide it settles into with the brakes off.

With the rates and the roll zero, the trim is the pitch and the velocity through the air
``(u, 0, w)`` in body axes at which the accelerations ``du/dt``, ``dw/dt`` and ``dq/dt`` of
:func:`.rigid_body.rigid_slopes` vanish (solved by :func:`scipy.optimize.fsolve` on the
uncompiled equations, in still air). Every force and moment, the apparent mass's included,
scales as ``rho V^2`` and the inertia plays no part, so the angles do not depend on the mass,
the area or the altitude: only on the coefficients and the ratios of the geometry. The speed
does, through the wing loading and the density.

What uses it: a stack is told its canopy's trim angle of attack (the angle between the body's
x axis and the velocity through the air, which its compass needs to level the magnetic field:
:class:`parafoil_sim.guidance.navigation.NavigationSettings`), and the glide criterion of the
rigid body (its steady glide angle) in ``deploy_envelope``. Pure (numpy and scipy).
"""

import math
from typing import NamedTuple

import numpy as np

from .atmosphere import density_at_kgpm3, G0_MPS2
from .guided import GuidedInputs, wind_layer
from .parameters import OpeningInputs
from .rigid_body import (
    AIR_VELOCITY,
    ATTITUDE,
    attitude_quaternion,
    BODY_RATES,
    rigid_slopes,
    RigidConstants,
    STATE_SIZE,
)


class RigidTrim(NamedTuple):
    """The steady straight glide of the rigid body (angles of rigid_body.md)."""

    pitch_rad: float  # theta, positive nose up
    angle_of_attack_rad: float  # of O's velocity through the air in body axes, atan2(w, u)
    path_angle_rad: float  # of O's velocity below the horizon: angle_of_attack - pitch
    airspeed_mps: float  # |v_a| of O
    sink_mps: float  # airspeed sin(path angle)
    glide_speed_mps: float  # airspeed cos(path angle), horizontal


def rigid_trim(inputs: OpeningInputs, altitude_m: float = 0.0) -> RigidTrim:
    """The trim of the rigid body of ``inputs`` at ``altitude_m``, brakes off, still air.

    Raises
    ------
    ValueError
        No trim found (the solve did not converge to a glide).
    """
    # scipy.optimize imported where the trim is solved, not with the module: a command that
    # can fly the rigid body (simulate_opening) but does not (its default) would pay 0.3 s
    # or more of import for nothing
    from scipy.optimize import fsolve

    constants = RigidConstants.from_inputs(inputs)
    guided = GuidedInputs().constants(inputs)
    layer = wind_layer(altitude_m, 0.0, guided)
    rho = density_at_kgpm3(altitude_m)
    loading = constants.mass_kg * G0_MPS2 / constants.area_m2
    first_speed = math.sqrt(2.0 * loading / (rho * max(inputs.CL0 + 0.3 * inputs.CLa, 0.1)))

    def state(x: np.ndarray) -> np.ndarray:
        y = np.zeros(STATE_SIZE)
        y[2] = altitude_m
        y[ATTITUDE] = attitude_quaternion(0.0, x[0], 0.0)
        y[AIR_VELOCITY] = x[1], 0.0, x[2]
        return y

    def residual(x: np.ndarray) -> np.ndarray:
        k = rigid_slopes(layer, state(x), constants, guided, 0.0, 0.0)
        du, _, dw = k[AIR_VELOCITY]
        return np.array((du, dw, k[BODY_RATES][1])) / np.array((G0_MPS2, G0_MPS2, 1.0))

    guess = np.array((0.0, first_speed * math.cos(0.3), first_speed * math.sin(0.3)))
    x, _, found, message = fsolve(residual, guess, full_output=True, xtol=1e-12)
    pitch, u, w = (float(v) for v in x)
    if found != 1 or not u > 0.0 or np.max(np.abs(residual(x))) > 1e-9:
        raise ValueError(f'no trim of the rigid body found: {message}')
    alpha = math.atan2(w, u)
    path = alpha - pitch
    speed = math.hypot(u, w)
    return RigidTrim(
        pitch, alpha, path, speed, speed * math.sin(path), speed * math.cos(path)
    )  # fmt: skip
