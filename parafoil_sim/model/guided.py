"""The guided descent: heading, bank, brakes, a wind profile, touchdown.

The flight of ``docs/steering.md``: the opening model of :mod:`.dynamics` in three
dimensions, steered by two brake lines once the canopy is fully open. State
``(v, theta, psi, h, E, N, phi, s)``: speed through the air, path angle below the horizon,
heading of the air velocity (clockwise from north), altitude, ground position east and
north of the deploy point (m), bank (positive right wing down) and the horizontal distance
flown through the air ``s`` (m, the opening model's downrange ``x``).

The law of motion is not written here: it is :func:`.dynamics.air_accelerations`, the one
the opening's engines integrate in the vertical plane (bank and shear zero), here with the
bank, the brakes' areas and the shear of a wind profile. This module adds what only the
guided descent has: the brakes (``phi_cmd = max_bank_deg (delta_right - delta_left)``, the
glide's areas ``(CA)_D,s (1 + brake_drag_gain delta_s)``, ``(CA)_L,s (1 + brake_lift_gain
delta_s)`` with ``delta_s = (delta_left + delta_right) / 2``, from full opening on), the
bank's first-order lag, the wind profile by layers, the ground position and touchdown on
``ground_altitude_m``. In the path form the law reads (docs/steering.md)::

    dv/dt     = g sin(theta) - D/M             + cos(theta) (s_E sin(psi) + s_N cos(psi))
    dtheta/dt = (g cos(theta) - (L/M) cos(phi) - sin(theta) (s_E sin(psi) + s_N cos(psi))) / v
    dpsi/dt   = ((L/M) sin(phi) + s_E cos(psi) - s_N sin(psi)) / (v cos(theta))
    dh/dt     = -v sin(theta)
    dE/dt     = v cos(theta) sin(psi) + w_E(h),   dN/dt = v cos(theta) cos(psi) + w_N(h)
    dphi/dt   = (phi_cmd - phi) / bank_time_constant_s          (fully open; phi = 0 before)

with the shear term ``s = -(dw/dh) dh/dt`` (the air mass accelerating past a load that
sinks through a wind gradient); the test oracle integrates this form, the package the
components.

Like :mod:`.dynamics`, the functions here take and return plain floats (``math`` only).
"""

from dataclasses import dataclass, field
import math
from typing import NamedTuple, Sequence

import numpy as np

from .atmosphere import density_at_kgpm3
from .dynamics import (
    aero_areas_m2,
    air_accelerations,
    FULLY_OPEN,
    opening_force_n,
    path_rates,
    reaches_ground,
    Stage,
    touchdown_fraction,
)
from .input_specs import WIND_SPECS
from .parameters import InputError, OpeningInputs

#: Components of the state (v, theta, psi, h, E, N, phi, s).
STATE_SIZE = 8


class GuidedConstants(NamedTuple):
    """The constants of the guided descent of one drop (floats and tuples)."""

    max_bank_rad: float
    bank_time_constant_s: float
    brake_drag_gain: float
    brake_lift_gain: float
    wind_east_mps: float
    wind_north_mps: float
    profile_altitudes_m: np.ndarray  # the wind profile's rows (empty: the constant wind)
    profile_east_mps: np.ndarray
    profile_north_mps: np.ndarray


@dataclass(frozen=True)
class WindProfile:
    """A horizontal wind by altitude: linear between rows, constant beyond the first and last.

    An empty profile (the default) means the constant wind of the drop.
    """

    altitudes_m: tuple = ()
    east_mps: tuple = ()
    north_mps: tuple = ()

    def __post_init__(self) -> None:
        columns = {'altitudes_m': self.altitudes_m, 'east_mps': self.east_mps}
        columns['north_mps'] = self.north_mps
        for name, column in columns.items():
            values = tuple(float(x) for x in column)
            if not all(math.isfinite(x) for x in values):
                raise InputError(f'wind profile {name} has a value that is not finite')
            object.__setattr__(self, name, values)
        if not len(self.altitudes_m) == len(self.east_mps) == len(self.north_mps):
            raise InputError(
                'wind profile: altitudes, east and north must have one length, not'
                f' {len(self.altitudes_m)}, {len(self.east_mps)}, {len(self.north_mps)}'
            )
        for k, row in enumerate(zip(self.east_mps, self.north_mps, strict=True)):
            for spec, value in zip(WIND_SPECS, row, strict=True):  # the constant wind's bound
                try:
                    spec.check(value)
                except InputError as error:
                    raise InputError(f'wind profile row {k}: {error}') from None
        for k in range(1, len(self.altitudes_m)):
            if self.altitudes_m[k] <= self.altitudes_m[k - 1]:
                raise InputError(
                    f'wind profile altitudes must increase strictly: row {k} has'
                    f' {self.altitudes_m[k]:g} m after {self.altitudes_m[k - 1]:g} m'
                )

    def __len__(self) -> int:
        return len(self.altitudes_m)


@dataclass(frozen=True)
class GuidedInputs:
    """Where and in what air a guided drop flies: heading at line stretch, wind, wind profile.

    The canopy's steering inputs and the ground (``max_bank_deg``, ``bank_time_constant_s``,
    ``brake_drag_gain``, ``brake_lift_gain``, ``ground_altitude_m``) are model inputs, in the
    one list of :mod:`.input_specs` and on :class:`~.parameters.OpeningInputs`.
    """

    track_heading_deg: float = 0.0
    wind_east_mps: float = 0.0
    wind_north_mps: float = 0.0
    wind_profile: WindProfile = field(default_factory=WindProfile)

    def __post_init__(self) -> None:
        value = float(self.track_heading_deg)
        if not math.isfinite(value):
            raise InputError(f'track_heading_deg = {value} is not finite')
        object.__setattr__(self, 'track_heading_deg', value)
        for spec in WIND_SPECS:
            object.__setattr__(self, spec.name, spec.check(getattr(self, spec.name)))

    def constants(self, inputs: OpeningInputs) -> GuidedConstants:
        """The constants the equations take, for the drop of ``inputs``."""
        p = self.wind_profile
        return GuidedConstants(
            math.radians(inputs.max_bank_deg),
            inputs.bank_time_constant_s,
            inputs.brake_drag_gain,
            inputs.brake_lift_gain,
            self.wind_east_mps,
            self.wind_north_mps,
            np.array(p.altitudes_m, dtype=float),
            np.array(p.east_mps, dtype=float),
            np.array(p.north_mps, dtype=float),
        )


# --- The equations ----------------------------------------------------------------------


def wind_layer(h_m, dh_dt, g):
    """The layer of the wind profile a step (or a piece) starting at ``h_m`` flies in.

    ``-1`` below the first row, ``k`` between rows k and k + 1, ``n - 1`` above the last
    row (``n`` rows); at a row exactly, the layer the load is moving into (by the sign of
    ``dh_dt``). The gradient of the wind jumps at a row, so an integrator holds one layer's
    law over a step and ends the step at the row (:func:`crossed_row`), as it holds one
    stage's law between kinks.
    """
    hs = g.profile_altitudes_m
    n = len(hs)
    layer = -1
    for k in range(n):
        if hs[k] < h_m or (hs[k] == h_m and dh_dt >= 0.0):
            layer = k
    return layer


def wind_at(h_m, layer, g):
    """Wind and its gradient in ``layer`` (:func:`wind_layer`): ``(w_E, w_N, dw_E/dh, dw_N/dh)``.

    The constant wind without a profile; with one, linear between rows (extended past them
    within a step), constant below the first and above the last row.
    """
    hs = g.profile_altitudes_m
    n = len(hs)
    if n == 0:
        return g.wind_east_mps, g.wind_north_mps, 0.0, 0.0
    if layer < 0:
        return g.profile_east_mps[0], g.profile_north_mps[0], 0.0, 0.0
    if layer >= n - 1:
        return g.profile_east_mps[n - 1], g.profile_north_mps[n - 1], 0.0, 0.0
    span = hs[layer + 1] - hs[layer]
    de = (g.profile_east_mps[layer + 1] - g.profile_east_mps[layer]) / span
    dn = (g.profile_north_mps[layer + 1] - g.profile_north_mps[layer]) / span
    above = h_m - hs[layer]
    return g.profile_east_mps[layer] + de * above, g.profile_north_mps[layer] + dn * above, de, dn


def brake_effect(stage, left, right, g):
    """What the brakes do in ``stage``: ``(phi_cmd rad, drag factor, lift factor)``.

    Nothing before full opening; then the bank command and the symmetric brake's factors.
    """
    if stage != FULLY_OPEN:
        return 0.0, 1.0, 1.0
    symmetric = 0.5 * (left + right)
    return (
        g.max_bank_rad * (right - left),
        1.0 + g.brake_drag_gain * symmetric,
        1.0 + g.brake_lift_gain * symmetric,
    )


def guided_slopes(stage, layer, t_s, y, c, g, left, right):
    """The right-hand side: the time derivative of ``y = (v, theta, psi, h, E, N, phi, s)``.

    ``stage`` is the inflation law's stage and ``layer`` the wind profile's
    (:func:`wind_layer`) that hold over the step. The accelerations are the one law of
    :func:`.dynamics.air_accelerations` (in the components u = v cos(theta), w = v
    sin(theta), with the brakes' areas, the bank and the shear), turned into the path form by
    :func:`.dynamics.path_rates`; what is added here is the kinematics (altitude, ground
    position, distance through the air) and the bank's lag.
    """
    v, theta, psi, h, _, _, phi, _ = y
    phi_cmd, drag_factor, lift_factor = brake_effect(stage, left, right, g)
    drag_m2, lift_m2 = aero_areas_m2(stage, t_s, c)
    w_e, w_n, dwe_dh, dwn_dh = wind_at(h, layer, g)
    sin_p, cos_p = math.sin(psi), math.cos(psi)
    u, w = v * math.cos(theta), v * math.sin(theta)
    dh = -w
    s_e, s_n = -dwe_dh * dh, -dwn_dh * dh
    du, dw, dpsi = air_accelerations(
        drag_m2 * drag_factor, lift_m2 * lift_factor, u, w, density_at_kgpm3(h), c,
        math.cos(phi), math.sin(phi), s_e * sin_p + s_n * cos_p, s_e * cos_p - s_n * sin_p,
    )  # fmt: skip
    _, dv, dtheta = path_rates(u, w, du, dw)
    dphi = (phi_cmd - phi) / g.bank_time_constant_s if stage == FULLY_OPEN else 0.0
    return (dv, dtheta, dpsi, dh, u * sin_p + w_e, u * cos_p + w_n, dphi, u)


def guided_force(stage, t_s, y, c, g, left, right):
    """Path acceleration dv/dt (m/s^2) and opening force F_k (Eq. 2, N) at a state."""
    layer = wind_layer(y[3], -y[0] * math.sin(y[1]), g)
    accel = guided_slopes(stage, layer, t_s, y, c, g, left, right)[0]
    return accel, opening_force_n(accel, math.cos(y[1]), math.sin(y[1]), c.load_mass_kg)


def _axpy(y, a, k):
    """``y + a k`` for a state and its slopes."""
    return (
        y[0] + a * k[0], y[1] + a * k[1], y[2] + a * k[2], y[3] + a * k[3],
        y[4] + a * k[4], y[5] + a * k[5], y[6] + a * k[6], y[7] + a * k[7],
    )  # fmt: skip


def guided_rk4_step(stage, t_s, y, dt_s, c, g, left, right):
    """One classical Runge-Kutta step of :func:`guided_slopes` from ``(t, y)``.

    The wind profile's law is the one of the layer the step starts in.
    """
    half = 0.5 * dt_s
    layer = wind_layer(y[3], -y[0] * math.sin(y[1]), g)
    k1 = guided_slopes(stage, layer, t_s, y, c, g, left, right)
    k2 = guided_slopes(stage, layer, t_s + half, _axpy(y, half, k1), c, g, left, right)
    k3 = guided_slopes(stage, layer, t_s + half, _axpy(y, half, k2), c, g, left, right)
    k4 = guided_slopes(stage, layer, t_s + dt_s, _axpy(y, dt_s, k3), c, g, left, right)
    sixth = dt_s / 6.0
    return (
        y[0] + sixth * (k1[0] + 2.0 * (k2[0] + k3[0]) + k4[0]),
        y[1] + sixth * (k1[1] + 2.0 * (k2[1] + k3[1]) + k4[1]),
        y[2] + sixth * (k1[2] + 2.0 * (k2[2] + k3[2]) + k4[2]),
        y[3] + sixth * (k1[3] + 2.0 * (k2[3] + k3[3]) + k4[3]),
        y[4] + sixth * (k1[4] + 2.0 * (k2[4] + k3[4]) + k4[4]),
        y[5] + sixth * (k1[5] + 2.0 * (k2[5] + k3[5]) + k4[5]),
        y[6] + sixth * (k1[6] + 2.0 * (k2[6] + k3[6]) + k4[6]),
        y[7] + sixth * (k1[7] + 2.0 * (k2[7] + k3[7]) + k4[7]),
    )


def crossed_row(h0, h1, g):
    """Index of the first wind-profile row a step from ``h0`` to ``h1`` crosses, or -1.

    The gradient of the wind jumps at every row of a profile of two rows or more, so a step
    must end there, as at t_f1 and t_f2.
    """
    hs = g.profile_altitudes_m
    best, best_gap = -1, math.inf
    if len(hs) < 2:
        return -1
    for k in range(len(hs)):
        row = hs[k]
        if (h1 < row < h0) or (h0 < row < h1):
            gap = abs(h0 - row)
            if gap < best_gap:
                best, best_gap = k, gap
    return best


def guided_step_to_ground(stage, t_s, y, dt_s, c, g, left, right):
    """One RK4 step, ended at touchdown or at a wind-profile row: ``(y, dt, landed)``.

    As :func:`.dynamics.rk4_step_to_ground`: where h, taken as linear over the step, reaches
    ``ground_altitude_m`` the step is taken again to there and h set to the ground; a step
    that crosses a row of the wind profile (where the shear jumps) is cut at the row the
    same way, so no step integrates across the jump.
    """
    ground = c.ground_altitude_m
    y1 = guided_rk4_step(stage, t_s, y, dt_s, c, g, left, right)
    if reaches_ground(y[3], y1[3], ground):
        dt_s = dt_s * touchdown_fraction(y[3], y1[3], ground)
        y1 = guided_rk4_step(stage, t_s, y, dt_s, c, g, left, right)
        y1 = (y1[0], y1[1], y1[2], ground, y1[4], y1[5], y1[6], y1[7])
        return y1, dt_s, True
    row = crossed_row(y[3], y1[3], g)
    if row >= 0:
        level = g.profile_altitudes_m[row]
        dt_s = dt_s * (y[3] - level) / (y[3] - y1[3])
        y1 = guided_rk4_step(stage, t_s, y, dt_s, c, g, left, right)
    return y1, dt_s, False


def initial_state(inputs: OpeningInputs, guided: GuidedInputs) -> tuple:
    """The state at line stretch: deploy speed and angle, heading, altitude, the origin."""
    return (
        inputs.deploy_speed_mps,
        inputs.deploy_angle_rad,
        math.radians(guided.track_heading_deg),
        inputs.deploy_altitude_m,
        0.0,
        0.0,
        0.0,
        0.0,
    )


@dataclass(frozen=True)
class GuidedSample:
    """The state of a guided drop at one simulated time, with the brakes in effect."""

    time_s: float
    velocity_mps: float
    path_angle_rad: float
    heading_rad: float
    altitude_m: float
    east_m: float
    north_m: float
    bank_rad: float
    downrange_m: float
    acceleration_mps2: float
    opening_force_n: float
    stage: Stage
    landed: bool
    left_brake: float
    right_brake: float

    @classmethod
    def from_state(
        cls, t_s: float, y, accel_mps2: float, force_n: float, stage: int, landed: bool,
        brakes: tuple[float, float],
    ) -> 'GuidedSample':  # fmt: skip
        """The sample of state ``y = (v, theta, psi, h, E, N, phi, s)`` at ``t_s``."""
        return cls(
            time_s=t_s,
            velocity_mps=y[0],
            path_angle_rad=y[1],
            heading_rad=y[2],
            altitude_m=y[3],
            east_m=y[4],
            north_m=y[5],
            bank_rad=y[6],
            downrange_m=y[7],
            acceleration_mps2=accel_mps2,
            opening_force_n=force_n,
            stage=Stage(stage),
            landed=landed,
            left_brake=brakes[0],
            right_brake=brakes[1],
        )


@dataclass(frozen=True)
class BrakeSchedule:
    """A step schedule of brake commands, each row holding until the next.

    Rows ``(time_s, left, right)``; zero before the first row. Times increase strictly,
    brakes lie in [0, 1].
    """

    time_s: tuple = ()
    left: tuple = ()
    right: tuple = ()

    def __post_init__(self) -> None:
        for name in ('time_s', 'left', 'right'):
            object.__setattr__(self, name, tuple(float(x) for x in getattr(self, name)))
        if not len(self.time_s) == len(self.left) == len(self.right):
            raise InputError('brake schedule: time_s, left and right must have one length')
        for k, (t, left, right) in enumerate(zip(self.time_s, self.left, self.right, strict=True)):
            if not (math.isfinite(t) and t >= 0.0):
                raise InputError(f'brake schedule row {k}: time_s = {t!r} must be >= 0')
            if k and t <= self.time_s[k - 1]:
                raise InputError(f'brake schedule row {k}: time_s = {t:g} s does not increase')
            for side, value in (('left', left), ('right', right)):
                if not (math.isfinite(value) and 0.0 <= value <= 1.0):
                    raise InputError(f'brake schedule row {k}: {side} = {value!r} outside [0, 1]')


def schedule_rows(brakes: BrakeSchedule) -> Sequence[tuple[float, float, float]]:
    """The schedule as rows ``(time_s, left, right)``."""
    return list(zip(brakes.time_s, brakes.left, brakes.right, strict=True))


#: The functions :mod:`.compiled` compiles (after :mod:`.dynamics`'), in calling order.
COMPILED = (
    'wind_layer',
    'wind_at',
    'brake_effect',
    'guided_slopes',
    'guided_force',
    '_axpy',
    'guided_rk4_step',
    'crossed_row',
    'guided_step_to_ground',
)
