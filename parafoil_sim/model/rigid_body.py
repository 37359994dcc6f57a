"""The rigid-body descent: the canopy and its load as one body with six degrees of freedom.

The second descent model (``descent_model = rigid_body``; docs/rigid_body.md). The opening
is the point mass's (:mod:`.guided`); at full opening (t_f2) the body starts from the point
mass's state: centre of mass O at its position, roll and pitch 0, yaw the heading, the
velocity through the air ``(v cos(theta), 0, v sin(theta))`` in body axes, rates 0.

Frames
    World NED (x north, y east, z down) for the equations; body FRD at O. Attitude by the
    unit quaternion ``e = (e0, e1, e2, e3)`` (scalar first, Hamilton's product) whose
    rotation ``R`` (:func:`rotation`, the one rotation everything reads) turns body into
    world: ``R x = e (x) (0, x) (x) e*``. The Z-Y-X Euler angles roll phi, pitch theta, yaw
    psi of the spec and of every output are derived from ``R`` (:func:`euler_angles`); they
    are never integrated, so the body flies through 90 deg of pitch (a loop) as through any
    other attitude.

State ``y`` (14 floats: :data:`STATE_SIZE`, the slices below)
    ``(north, east, h, e0, e1, e2, e3, u, v, w, p, q, r, s)``: O's position from the deploy
    point (m) and altitude h (m, up), the attitude quaternion, the velocity through the air
    in body axes ``v_a = (u, v, w)`` (m/s), the body rates ``omega = (p, q, r)`` (rad/s) and
    the horizontal distance flown through the air s (m). The quaternion's rate is
    ``de/dt = e (x) (0, omega) / 2``; each RK4 step ends with ``e`` scaled back to unit norm
    (the exact flow keeps the norm, RK4 only to its truncation), and ``R`` divides by
    ``|e|^2`` so that it is a rotation at the steps' inner stages too.

Geometry (from the inputs, by similarity with Yakimenko's small system)
    Span ``b = sqrt(aspect_ratio S)``, chord ``c = S / b``, mass ``m = m_w + m_s``; the
    canopy's aerodynamic centre ``P = (0, 0, -line_length_ratio b)`` and the load
    ``W = (0, 0, 0.05319 b)`` from O; inertia ``I = m b^2 I*`` (:data:`INERTIA_RATIOS`).

Aerodynamics
    At P: ``v_P = v_a + omega x P``, ``V = |v_P|``, ``alpha = atan2(w_P, u_P)``,
    ``beta = asin(v_P,y / V)``, ``q = rho V^2 / 2`` (1976 atmosphere at O)::

        C_L = CL0 + CLa alpha + CLds delta_s,  C_D = CD0 + CDa2 alpha^2 + CDds delta_s
        F_P = q S (C_L (sin(alpha), 0, -cos(alpha)) - C_D v_P / V + CYb beta (0, 1, 0))
        M_P = q S (b (Clp p b / 2V + Clda delta_a), c (Cm0 + Cma alpha + Cmq q c / 2V),
                   b (Cnr r b / 2V + Cnda delta_a))

    the load's drag ``F_W = -rho/2 (C_D S)_W |v_W| v_W`` at W, gravity ``m g`` down at O,
    moments about O ``M_P + P x F_P + W x F_W``; ``delta_s = (left + right) / 2``,
    ``delta_a = right - left``.

Apparent mass (Lissaman and Brown, at P, moved to O)
    ``M_a = T' diag(A, B, C, IA, IB, IC) T``, ``T = [[1, -[P]x], [0, 1]]``, every term
    proportional to rho (:func:`apparent_mass_per_density`). With the generalized mass
    ``M = diag(m 1, I) + M_a`` (at the current density) and the momenta
    ``(p, h) = M (v_a, omega)``, the Kirchhoff equations in body axes::

        M d(v_a, omega)/dt = (F - omega x p,  M_O - omega x h - v_a x p)

Wind
    The position rate is ``R v_a + w(h)``; a wind profile adds the shear force
    ``-m R' dw/dt`` (``dw/dt = (dw/dh) dh/dt``) to F. A constant wind leaves the air frame
    inertial.

Touchdown
    When the load W reaches ``ground_altitude_m`` (h_W = h - R_33 W_z).

Like :mod:`.guided`, the functions of :data:`COMPILED` take floats, tuples and arrays, and
:mod:`.compiled` compiles them from this very text; :mod:`.rigid_stepper` steps them.
"""

import math
from typing import NamedTuple

import numpy as np

from .atmosphere import density_at_kgpm3, G0_MPS2
from .dynamics import reaches_ground, touchdown_fraction
from .guided import crossed_row, wind_at, wind_layer

#: Components of the state (north, east, h, e0, e1, e2, e3, u, v, w, p, q, r, s), and where
#: each part lies (the compiled functions below index it by these numbers).
STATE_SIZE = 14
POSITION = slice(0, 3)  # north, east (m from the deploy point), h (m, up)
ATTITUDE = slice(3, 7)  # the unit quaternion (e0, e1, e2, e3), world to body
AIR_VELOCITY = slice(7, 10)  # v_a = (u, v, w) in body axes, m/s
BODY_RATES = slice(10, 13)  # omega = (p, q, r) in body axes, rad/s
DISTANCE = 13  # s, the horizontal distance flown through the air, m

#: The local error a step may make, relative to the scale of each component (the velocity
#: through the air to the airspeed, the rates to the airspeed over the span):
#: :func:`rigid_step_error`. A step that makes more is halved, down to HALVING_FLOOR_S (s).
STEP_TOLERANCE = 1e-3
HALVING_FLOOR_S = 1e-6

#: Inertia over m b^2 (Yakimenko's small system: 1.68, 0.80, 0.32, Ixz 0.09 kg m^2 on 2.2 kg
#: and a 1.88 m span), rows x, y, z of the body.
INERTIA_RATIOS = ((0.21606, 0.0, 0.011575), (0.0, 0.10288, 0.0), (0.011575, 0.0, 0.041154))
#: Canopy arc height over span (a = 0.05319 b), the load below O over span, thickness over
#: chord (t = 0.09375 c).
ARC_RATIO = 0.05319
LOAD_BELOW_RATIO = 0.05319
THICKNESS_RATIO = 0.09375


class RigidConstants(NamedTuple):
    """The constants of one rigid-body drop (floats and arrays; numba takes it)."""

    mass_kg: float
    load_mass_kg: float
    gravity_mps2: float
    area_m2: float
    span_m: float
    chord_m: float
    canopy_z_m: float  # P = (0, 0, canopy_z_m), negative: above O
    load_z_m: float  # W = (0, 0, load_z_m), positive: below O
    load_drag_area_m2: float
    rigid_mass: np.ndarray  # 6 x 6: diag(m 1, I)
    apparent_per_density: np.ndarray  # 6 x 6: M_a / rho, m^3 (zero without apparent mass)
    CL0: float
    CLa: float
    CLds: float
    CD0: float
    CDa2: float
    CDds: float
    CYb: float
    Clp: float
    Clda: float
    Cm0: float
    Cma: float
    Cmq: float
    Cnr: float
    Cnda: float
    ground_altitude_m: float

    @classmethod
    def from_inputs(cls, inputs) -> 'RigidConstants':
        """The constants of a drop: of an :class:`OpeningInputs`, or any object with its names.

        The figures of Yakimenko's system (2.2 kg on 1.5 m^2, below the point mass's wing
        loading bound) take the latter.
        """
        mass = inputs.load_mass_kg + inputs.parafoil_mass_kg
        area = inputs.canopy_area_m2
        span = math.sqrt(inputs.aspect_ratio * area)
        chord = area / span
        canopy_z = -inputs.line_length_ratio * span
        rigid = np.zeros((6, 6))
        rigid[0, 0] = rigid[1, 1] = rigid[2, 2] = mass
        rigid[3:, 3:] = mass * span**2 * np.array(INERTIA_RATIOS)
        apparent = inputs.apparent_mass * apparent_mass_per_density(span, chord, canopy_z)
        return cls(
            mass, inputs.load_mass_kg, G0_MPS2, area, span, chord, canopy_z,
            LOAD_BELOW_RATIO * span, inputs.payload_drag_area_ratio * area, rigid, apparent,
            inputs.CL0, inputs.CLa, inputs.CLds, inputs.CD0, inputs.CDa2, inputs.CDds,
            inputs.CYb, inputs.Clp, inputs.Clda, inputs.Cm0, inputs.Cma, inputs.Cmq,
            inputs.Cnr, inputs.Cnda, inputs.ground_altitude_m,
        )  # fmt: skip


def apparent_mass_per_density(span_m: float, chord_m: float, canopy_z_m: float) -> np.ndarray:
    """Lissaman and Brown's apparent mass and inertia at P, moved to O, over rho (6 x 6).

    ``a* = a / b``, ``t* = t / c``, ``AR = b / c``; ``diag(A, B, C, IA, IB, IC)`` at P and
    ``T' D T`` with ``T = [[1, -[P]x], [0, 1]]`` (so that ``T (v_a, omega) = (v_P, omega)``).
    """
    b, c = span_m, chord_m
    a, t = ARC_RATIO * b, THICKNESS_RATIO * c
    a_s, t_s, ar = a / b, t / c, b / c
    k = ar / (1.0 + ar)
    diagonal = (
        0.666 * (1.0 + 8.0 / 3.0 * a_s**2) * t**2 * b,
        0.267 * (t**2 + 2.0 * a**2 * (1.0 - t_s**2)) * c,
        0.785 * math.sqrt(1.0 + 2.0 * a_s**2 * (1.0 - t_s**2)) * k * b * c**2,
        0.055 * k * b**3 * c**2,
        0.0308 * k * (1.0 + math.pi / 6.0 * (1.0 + ar) * ar * a_s**2 * t_s**2) * b * c**4,
        0.0555 * (1.0 + 8.0 * a_s**2) * t**2 * b**3,
    )
    cross = np.array([[0.0, -canopy_z_m, 0.0], [canopy_z_m, 0.0, 0.0], [0.0, 0.0, 0.0]])
    transfer = np.eye(6)
    transfer[:3, 3:] = -cross
    return transfer.T @ np.diag(diagonal) @ transfer


# --- The equations ----------------------------------------------------------------------


def rotation(e0, e1, e2, e3):
    """The body-to-world (NED) rotation of the quaternion ``e``, by rows, as a 9-tuple.

    Divided by ``|e|^2``: a rotation for any ``e`` but zero (that of ``e / |e|``).
    """
    n = 1.0 / (e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
    a, b, c, d = e0 * e0, e1 * e1, e2 * e2, e3 * e3
    return (
        (a + b - c - d) * n, 2.0 * (e1 * e2 - e0 * e3) * n, 2.0 * (e1 * e3 + e0 * e2) * n,
        2.0 * (e1 * e2 + e0 * e3) * n, (a - b + c - d) * n, 2.0 * (e2 * e3 - e0 * e1) * n,
        2.0 * (e1 * e3 - e0 * e2) * n, 2.0 * (e2 * e3 + e0 * e1) * n, (a - b - c + d) * n,
    )  # fmt: skip


def euler_angles(rot):
    """The Z-Y-X angles ``(phi, theta, psi)`` of a rotation (:func:`rotation`'s 9-tuple), rad.

    Roll phi and yaw psi in (-pi, pi], pitch theta in [-pi/2, pi/2]: ``R = Rz(psi) Ry(theta)
    Rx(phi)``. At 90 deg of pitch only ``phi - psi`` (or ``phi + psi``) is defined: the
    angles then returned are one such pair (an output's singularity, not the state's).
    """
    sin_theta = min(max(-rot[6], -1.0), 1.0)
    return math.atan2(rot[7], rot[8]), math.asin(sin_theta), math.atan2(rot[3], rot[0])


def attitude_quaternion(phi, theta, psi):
    """The unit quaternion ``(e0, e1, e2, e3)`` of the Z-Y-X angles (rad)."""
    cf, sf = math.cos(0.5 * phi), math.sin(0.5 * phi)
    ct, st = math.cos(0.5 * theta), math.sin(0.5 * theta)
    cp, sp = math.cos(0.5 * psi), math.sin(0.5 * psi)
    return (
        cf * ct * cp + sf * st * sp,
        sf * ct * cp - cf * st * sp,
        cf * st * cp + sf * ct * sp,
        cf * ct * sp - sf * st * cp,
    )


def body_loads(y, rho, c, left, right):
    """Aerodynamic forces and moments on the body: ``(F, M_O, alpha, beta, lift, drag)``.

    ``F`` and ``M_O`` (about O) in body axes as 3-tuples: the canopy's force and moment at
    P and the load's drag at W (no gravity, no shear); lift and drag of the canopy, N.
    """
    u, v, w, p, q, r = y[7], y[8], y[9], y[10], y[11], y[12]
    pz, wz = c.canopy_z_m, c.load_z_m
    delta_s, delta_a = 0.5 * (left + right), right - left
    # v_P = v_a + omega x P, omega x (0, 0, z) = (q z, -p z, 0)
    up, vp, wp = u + q * pz, v - p * pz, w
    speed = math.sqrt(up * up + vp * vp + wp * wp)
    alpha = math.atan2(wp, up)
    beta = math.asin(vp / speed)
    qs = 0.5 * rho * speed * speed * c.area_m2
    cl = c.CL0 + c.CLa * alpha + c.CLds * delta_s
    cd = c.CD0 + c.CDa2 * alpha * alpha + c.CDds * delta_s
    cy = c.CYb * beta
    fx = qs * (cl * math.sin(alpha) - cd * up / speed)
    fy = qs * (-cd * vp / speed + cy)
    fz = qs * (-cl * math.cos(alpha) - cd * wp / speed)
    b, ch = c.span_m, c.chord_m
    mx = qs * b * (c.Clp * p * b / (2.0 * speed) + c.Clda * delta_a)
    my = qs * ch * (c.Cm0 + c.Cma * alpha + c.Cmq * q * ch / (2.0 * speed))
    mz = qs * b * (c.Cnr * r * b / (2.0 * speed) + c.Cnda * delta_a)
    # the load's drag at W = (0, 0, wz)
    uw, vw, ww = u + q * wz, v - p * wz, w
    drag_w = -0.5 * rho * c.load_drag_area_m2 * math.sqrt(uw * uw + vw * vw + ww * ww)
    gx, gy, gz = drag_w * uw, drag_w * vw, drag_w * ww
    # (0, 0, z) x F = (-z F_y, z F_x, 0)
    force = (fx + gx, fy + gy, fz + gz)
    moment = (mx - pz * fy - wz * gy, my + pz * fx + wz * gx, mz)
    return force, moment, alpha, beta, qs * cl, qs * cd


def solve6(a, b):
    """The solution x of ``a x = b`` for a 6 x 6 array and a 6-array (partial pivoting)."""
    m = np.empty((6, 7))
    for i in range(6):
        for j in range(6):
            m[i, j] = a[i, j]
        m[i, 6] = b[i]
    for k in range(6):
        pivot = k
        for i in range(k + 1, 6):
            if abs(m[i, k]) > abs(m[pivot, k]):
                pivot = i
        if pivot != k:
            for j in range(7):
                m[k, j], m[pivot, j] = m[pivot, j], m[k, j]
        for i in range(k + 1, 6):
            f = m[i, k] / m[k, k]
            for j in range(k, 7):
                m[i, j] -= f * m[k, j]
    x = np.empty(6)
    for i in range(5, -1, -1):
        s = m[i, 6]
        for j in range(i + 1, 6):
            s -= m[i, j] * x[j]
        x[i] = s / m[i, i]
    return x


def rigid_slopes(layer, y, c, g, left, right):
    """The right-hand side: the time derivative of the state ``y`` (a 14-array).

    ``layer`` is the wind profile's layer that holds over the step (:func:`.guided.wind_layer`).
    """
    e0, e1, e2, e3 = y[3], y[4], y[5], y[6]
    u, v, w, p, q, r = y[7], y[8], y[9], y[10], y[11], y[12]
    rot = rotation(e0, e1, e2, e3)
    rho = density_at_kgpm3(y[2])
    force, moment, _, _, _, _ = body_loads(y, rho, c, left, right)
    dn_air = rot[0] * u + rot[1] * v + rot[2] * w
    de_air = rot[3] * u + rot[4] * v + rot[5] * w
    dh = -(rot[6] * u + rot[7] * v + rot[8] * w)
    w_e, w_n, dwe_dh, dwn_dh = wind_at(y[2], layer, g)
    a_n, a_e = dwn_dh * dh, dwe_dh * dh  # the air's acceleration, world
    m = c.mass_kg
    mg = m * c.gravity_mps2
    fx = force[0] + mg * rot[6] - m * (rot[0] * a_n + rot[3] * a_e)
    fy = force[1] + mg * rot[7] - m * (rot[1] * a_n + rot[4] * a_e)
    fz = force[2] + mg * rot[8] - m * (rot[2] * a_n + rot[5] * a_e)
    mass = c.rigid_mass + rho * c.apparent_per_density
    x = np.array((u, v, w, p, q, r))
    mom = mass @ x
    px, py, pz, hx, hy, hz = mom[0], mom[1], mom[2], mom[3], mom[4], mom[5]
    rhs = np.empty(6)
    rhs[0] = fx - (q * pz - r * py)
    rhs[1] = fy - (r * px - p * pz)
    rhs[2] = fz - (p * py - q * px)
    rhs[3] = moment[0] - (q * hz - r * hy) - (v * pz - w * py)
    rhs[4] = moment[1] - (r * hx - p * hz) - (w * px - u * pz)
    rhs[5] = moment[2] - (p * hy - q * hx) - (u * py - v * px)
    accel = solve6(mass, rhs)
    out = np.empty(14)
    out[0] = dn_air + w_n
    out[1] = de_air + w_e
    out[2] = dh
    # de/dt = e (x) (0, omega) / 2
    out[3] = -0.5 * (e1 * p + e2 * q + e3 * r)
    out[4] = 0.5 * (e0 * p + e2 * r - e3 * q)
    out[5] = 0.5 * (e0 * q + e3 * p - e1 * r)
    out[6] = 0.5 * (e0 * r + e1 * q - e2 * p)
    out[7:13] = accel
    out[13] = math.sqrt(dn_air * dn_air + de_air * de_air)
    return out


def load_altitude_m(y, c):
    """Altitude of the load W, m: ``h - R_33 W_z``."""
    rot = rotation(y[3], y[4], y[5], y[6])
    return y[2] - rot[8] * c.load_z_m


def climb_rate_mps(y):
    """dh/dt of O through the air: ``-(R v_a)_down``."""
    rot = rotation(y[3], y[4], y[5], y[6])
    return -(rot[6] * y[7] + rot[7] * y[8] + rot[8] * y[9])


def rigid_rk4_stages(y, dt_s, c, g, left, right):
    """One classical Runge-Kutta step from ``y``: ``(y1, k4, layer)``.

    The wind layer the step starts in is held; the quaternion is scaled back to unit norm at
    the end of the step. ``k4`` (the last stage's slopes) and the layer serve
    :func:`rigid_step_error`.
    """
    half = 0.5 * dt_s
    layer = wind_layer(y[2], climb_rate_mps(y), g)
    k1 = rigid_slopes(layer, y, c, g, left, right)
    k2 = rigid_slopes(layer, y + half * k1, c, g, left, right)
    k3 = rigid_slopes(layer, y + half * k2, c, g, left, right)
    k4 = rigid_slopes(layer, y + dt_s * k3, c, g, left, right)
    y1 = y + (dt_s / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)
    norm = math.sqrt(y1[3] * y1[3] + y1[4] * y1[4] + y1[5] * y1[5] + y1[6] * y1[6])
    for i in range(3, 7):
        y1[i] = y1[i] / norm
    return y1, k4, layer


def rigid_rk4_step(y, dt_s, c, g, left, right):
    """One classical Runge-Kutta step from ``y`` (:func:`rigid_rk4_stages`): the new state."""
    return rigid_rk4_stages(y, dt_s, c, g, left, right)[0]


def rigid_step_error(y1, k4, layer, dt_s, c, g, left, right):
    """The step's local error over its tolerance (at most 1: the step is kept).

    The embedded third-order estimate of the classical step, ``dt (k4 - f(y1)) / 6`` (the
    step taken again with its last stage's slopes at the end point instead of at the
    predictor), on the velocity through the air and the rates: each component over
    :data:`STEP_TOLERANCE` times its scale, the airspeed for the velocity and the airspeed
    over the span for the rates (the rate at which the air crosses the canopy). Not finite
    where the step is not.
    """
    k5 = rigid_slopes(layer, y1, c, g, left, right)
    speed = math.sqrt(y1[7] * y1[7] + y1[8] * y1[8] + y1[9] * y1[9])
    scale = STEP_TOLERANCE * max(speed, 1e-3)
    error = 0.0
    for i in range(7, 13):
        if i == 10:
            scale = scale / c.span_m
        error = max(error, abs(dt_s * (k4[i] - k5[i]) / 6.0) / scale)
    return error


def rigid_step_to_ground(y, dt_s, c, g, left, right):
    """One RK4 step, ended at touchdown of W or at a wind-profile row: ``(y, dt, landed)``.

    The step is first halved until its local error is within its tolerance
    (:func:`rigid_step_error`; down to :data:`HALVING_FLOOR_S`): only the violent swing of a light
    canopy at a high dynamic pressure asks for it, every step of a glide is taken whole.
    Where W's altitude, taken as linear over the step, reaches the ground, the step is taken
    again to there (up to three times, by secant: W then lies on the ground to rounding); a step
    that crosses a row of the wind profile is cut at the row the same way on O's altitude. A
    body whose load starts below the ground (the point mass's opening ended within W_z of it,
    O at its position) has landed there, at once: no step is taken.
    """
    ground = c.ground_altitude_m
    h0 = load_altitude_m(y, c)
    if h0 < ground:  # started with its load below the ground (O within W_z of it): landed
        return y, 0.0, True
    y1, k4, layer = rigid_rk4_stages(y, dt_s, c, g, left, right)
    while (
        dt_s > HALVING_FLOOR_S
        and not rigid_step_error(y1, k4, layer, dt_s, c, g, left, right) <= 1.0
    ):
        dt_s = 0.5 * dt_s
        y1, k4, layer = rigid_rk4_stages(y, dt_s, c, g, left, right)
    h1 = load_altitude_m(y1, c)
    if reaches_ground(h0, h1, ground):
        for _ in range(3):  # secant on the step's length, from its start
            dt_s = dt_s * touchdown_fraction(h0, h1, ground)
            y1 = rigid_rk4_step(y, dt_s, c, g, left, right)
            h1 = load_altitude_m(y1, c)
            if abs(h1 - ground) < 1e-9:
                break
        return y1, dt_s, True
    row = crossed_row(y[2], y1[2], g)
    if row >= 0:
        level = g.profile_altitudes_m[row]
        dt_s = dt_s * (y[2] - level) / (y[2] - y1[2])
        y1 = rigid_rk4_step(y, dt_s, c, g, left, right)
    return y1, dt_s, False


def rigid_advance(t, y, landed, t_target, step_s, c, g, left, right):
    """Advance the body to ``t_target``: ``(t, y, landed, steps)``.

    RK4 steps of at most ``step_s``, cut at a row of the wind profile and at touchdown,
    ending exactly on ``t_target``; the brakes ``(left, right)`` are held over the call.
    """
    steps = 0
    while not landed and t < t_target:
        reach = t_target - t <= step_s
        dt = t_target - t if reach else step_s
        y, taken, landed = rigid_step_to_ground(y, dt, c, g, left, right)
        whole = taken == dt and not landed
        t = t_target if reach and whole else t + taken
        steps += 1
    return t, y, landed, steps


#: Where :func:`rigid_truth` puts each quantity (slices of its array).
TRUTH_SLOPES = slice(0, 14)
TRUTH_ALPHA, TRUTH_BETA, TRUTH_LIFT, TRUTH_DRAG = 14, 15, 16, 17
TRUTH_SPECIFIC_FORCE = slice(18, 21)
TRUTH_RISER_FORCE = slice(21, 24)
TRUTH_LOAD_OFFSET = slice(24, 27)
TRUTH_LOAD_GROUND_VELOCITY = slice(27, 30)
TRUTH_SIZE = 30


def rigid_truth(y, c, g, left, right):
    """What the sensors read at state ``y``, as one array (the ``TRUTH_*`` slices).

    The slopes of the state; alpha, beta (rad), the canopy's lift and drag (N); at the load
    W, in body axes: the specific force ``a_W - g`` (``a_W`` over ground: the air frame's
    acceleration through a wind gradient included) and the force the risers put on the load
    ``m_w (a_W - g) - F_W``; W's offset from O and its ground velocity in world NED.
    """
    layer = wind_layer(y[2], climb_rate_mps(y), g)
    k = rigid_slopes(layer, y, c, g, left, right)
    rho = density_at_kgpm3(y[2])
    _, _, alpha, beta, lift, drag = body_loads(y, rho, c, left, right)
    rot = rotation(y[3], y[4], y[5], y[6])
    u, v, w, p, q, r = y[7], y[8], y[9], y[10], y[11], y[12]
    du, dv, dw, dp, dq = k[7], k[8], k[9], k[10], k[11]
    _, _, dwe_dh, dwn_dh = wind_at(y[2], layer, g)
    a_n, a_e = dwn_dh * k[2], dwe_dh * k[2]
    # O over ground, body axes: dv_a/dt + omega x v_a + R' dw/dt
    ax = du + (q * w - r * v) + rot[0] * a_n + rot[3] * a_e
    ay = dv + (r * u - p * w) + rot[1] * a_n + rot[4] * a_e
    az = dw + (p * v - q * u) + rot[2] * a_n + rot[5] * a_e
    # W = (0, 0, z): domega x W + omega x (omega x W)
    z = c.load_z_m
    ax += dq * z + p * r * z
    ay += -dp * z + q * r * z
    az += -(p * p + q * q) * z
    gr = c.gravity_mps2
    fx, fy, fz = ax - gr * rot[6], ay - gr * rot[7], az - gr * rot[8]
    uw, vw, ww = u + q * z, v - p * z, w
    drag_w = -0.5 * rho * c.load_drag_area_m2 * math.sqrt(uw * uw + vw * vw + ww * ww)
    w_e, w_n, _, _ = wind_at(y[2], layer, g)
    out = np.empty(TRUTH_SIZE)
    out[0:14] = k
    out[14], out[15], out[16], out[17] = alpha, beta, lift, drag
    out[18], out[19], out[20] = fx, fy, fz
    m_w = c.load_mass_kg
    out[21], out[22], out[23] = (
        m_w * fx - drag_w * uw,
        m_w * fy - drag_w * vw,
        m_w * fz - drag_w * ww,
    )
    out[24], out[25], out[26] = rot[2] * z, rot[5] * z, rot[8] * z
    out[27] = rot[0] * uw + rot[1] * vw + rot[2] * ww + w_n
    out[28] = rot[3] * uw + rot[4] * vw + rot[5] * ww + w_e
    out[29] = rot[6] * uw + rot[7] * vw + rot[8] * ww
    return out


#: The first index of the load's offset and of its ground velocity in the truth.
LOAD_OFFSET_AT = TRUTH_LOAD_OFFSET.start
LOAD_GROUND_VELOCITY_AT = TRUTH_LOAD_GROUND_VELOCITY.start


def load_position_enu_m(y, truth):
    """The load W's east, north and altitude, m: O's (state ``y``) plus W's offset (``truth``)."""
    at = LOAD_OFFSET_AT
    return y[1] + truth[at + 1], y[0] + truth[at], y[2] - truth[at + 2]


def load_ground_velocity_enu_mps(truth):
    """The load W's velocity over ground in ``map`` (east, north, up), m/s, from the truth."""
    at = LOAD_GROUND_VELOCITY_AT
    return truth[at + 1], truth[at], -truth[at + 2]


def map_axes(rot):
    """The ``parafoil`` axes (FLU) as ``map`` (ENU) unit vectors, from the body-to-NED ``R``.

    The columns of R are the body's FRD axes in NED: x as it is, y and z reversed (FLU), each
    written east, north, up.
    """
    return (
        (rot[3], rot[0], -rot[6]),
        (-rot[4], -rot[1], rot[7]),
        (-rot[5], -rot[2], rot[8]),
    )


#: The functions :mod:`.compiled` compiles (after :mod:`.guided`'s), in calling order.
COMPILED = (
    'rotation',
    'body_loads',
    'solve6',
    'rigid_slopes',
    'load_altitude_m',
    'climb_rate_mps',
    'rigid_rk4_stages',
    'rigid_rk4_step',
    'rigid_step_error',
    'rigid_step_to_ground',
    'rigid_advance',
    'rigid_truth',
    'load_position_enu_m',
    'load_ground_velocity_enu_mps',
    'map_axes',
)
