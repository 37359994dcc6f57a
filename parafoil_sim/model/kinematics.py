"""The truth of one state: how the load moves, turns and is pushed, in ``map`` and ``parafoil``.

What the sensors read (:mod:`parafoil_sim.sensors`) is computed from this, never from the
state directly: the plant gives :class:`Kinematics`, the sensor models turn it into the
readings of an IMU, a GNSS receiver, a barometer, a magnetometer and a riser load cell.

Frames
    ``map``: east-north-up (REP 103) about the deploy point, z the altitude. ``parafoil``:
    the body frame, FLU: x along the velocity through the air, y to the left, z up; it is
    ``map`` rotated by the heading (yaw ``pi/2 - psi`` about z, psi clockwise from north),
    then the path angle theta about y (positive turns x downwards), then the bank phi about x
    (positive: right wing down). Lift lies along ``parafoil`` z at any bank.

Specific force
    What an accelerometer on the point mass reads: the non-gravitational force over the mass,
    the aerodynamic force ``(-D, 0, L) / M`` in ``parafoil`` (drag against the air-relative
    velocity, lift along body z), ``|f| = sqrt(D^2 + L^2) / M``. D and L are ``q (CA)_D``
    and ``q (CA)_L`` from the 1976 density, the inflation law and the brakes at the state.

Body rate
    The ``parafoil`` frame turns with the heading, the path and the bank. From the Euler
    rates of the yaw-pitch-roll sequence above (``dpsi/dt``, ``dtheta/dt``, ``dphi/dt`` of
    the model at the state)::

        p = dphi/dt + dpsi/dt sin(theta)
        q = dtheta/dt cos(phi) - dpsi/dt cos(theta) sin(phi)
        r = -dtheta/dt sin(phi) - dpsi/dt cos(theta) cos(phi)

    At zero bank and a constant heading this is the path-angle rate about y.

Wind
    The opening is computed in the air mass. A constant wind is a Galilean change of frame:
    the equations in a frame moving with the air are those of still air, so forces, speeds
    and angles do not change and the ground position gains ``wind * t``.

Ground velocity
    The velocity over ground in ``map`` (ENU): the air velocity ``v`` along the heading and
    the path angle plus the wind at the altitude, ``(v cos(theta) sin(psi) + w_E,
    v cos(theta) cos(psi) + w_N, -v sin(theta))``; the time derivative of the ground
    position.
"""

import math
from typing import NamedTuple, Optional, Protocol

from .dynamics import aero_forces_n, DropConstants, FULLY_OPEN, stage_at
from .guided import (
    brake_effect,
    guided_force,
    guided_slopes,
    GuidedConstants,
    GuidedInputs,
    GuidedSample,
    wind_at,
    wind_layer,
)
from .kernels import guided_advance
from .parameters import OpeningInputs

Vector = tuple[float, float, float]


class Kinematics(NamedTuple):
    """The truth at one state. Vectors in ``parafoil`` unless named ``_enu``.

    ``east_m``, ``north_m`` are the ground position from the deploy point (with wind drift);
    ``body_axes`` the ``parafoil`` axes as ``map`` unit vectors (:func:`body_axes`),
    ``orientation_xyzw`` the same turn as a quaternion. A named tuple: one is built per tick.
    """

    time_s: float
    drag_n: float
    lift_n: float
    specific_force_mps2: Vector
    body_rate_radps: Vector
    east_m: float
    north_m: float
    altitude_m: float
    ground_velocity_mps: Vector
    ground_velocity_enu_mps: Vector
    heading_deg: float
    bank_deg: float
    orientation_xyzw: tuple[float, float, float, float]
    body_axes: tuple[Vector, Vector, Vector]
    left_brake: float
    right_brake: float
    #: The force the risers put on the load, N (the load's mass times the specific force at
    #: the load, less the load's own aerodynamic force: zero for the point mass, whose load
    #: rides the system's acceleration with its drag lumped into the system's).
    riser_force_n: Vector
    #: The centre of mass O (the odometry's): ground position ``(east, north, altitude)``
    #: and velocity over ground in ``parafoil``; the point mass's are its one point's.
    centre_enu_m: Vector
    centre_ground_velocity_mps: Vector
    #: Angle of attack and sideslip at the canopy, rad (rigid_body.md); None for the point
    #: mass, which flies no attitude of its own.
    angle_of_attack_rad: Optional[float]
    sideslip_rad: Optional[float]


class KinematicsSource(Protocol):
    """What a plant gives the sensors: the truth at any of its states."""

    inputs: OpeningInputs

    def at(self, state: GuidedSample) -> Kinematics:
        """The truth at ``state``, one of the plant's samples."""
        ...


class PointMassKinematics:
    """The truth of the point mass's states (:mod:`.guided`): see the module's docstring.

    ``constants`` and ``guided_constants`` are the drop's (``DropConstants.from_inputs``,
    ``GuidedInputs.constants``): the stepper that flies the drop passes its own, so they are
    computed once per drop. :attr:`constants` is public: the stepper of a reefed drop sets it
    at disreef to the constants as flown from there (:func:`.dynamics.disreef_constants`: its
    t_d and t_f2; the laws before disreef do not read them).
    """

    def __init__(
        self,
        inputs: OpeningInputs,
        guided: GuidedInputs,
        constants: Optional[DropConstants] = None,
        guided_constants: Optional[GuidedConstants] = None,
    ) -> None:
        self.inputs = inputs
        self.guided = guided
        self.constants = DropConstants.from_inputs(inputs) if constants is None else constants
        self._g = guided.constants(inputs) if guided_constants is None else guided_constants
        self._mass_kg = inputs.total_mass_kg
        self._load_kg = inputs.load_mass_kg
        heading = math.radians(guided.track_heading_deg)
        self._sin_psi, self._cos_psi = math.sin(heading), math.cos(heading)
        self._remembered: Optional[tuple] = None  # (sample, its truth): remember()

    def ground_en_m(self, time_s: float, downrange_m: float) -> tuple[float, float]:
        """East and north of the load from the deploy point, m: air track plus wind drift."""
        g = self.guided
        east = downrange_m * self._sin_psi + g.wind_east_mps * time_s
        north = downrange_m * self._cos_psi + g.wind_north_mps * time_s
        return east, north

    def guided_sample(self, state) -> GuidedSample:
        """A vertical-plane state (the opening's solver and stepper) as a guided one.

        ``state`` a :class:`.stepper.DropSample` (not imported: the stepper imports the
        compiled engine, which compiles this module).

        Heading ``track_heading_deg``, no bank, no brakes, the ground position the air track
        plus the constant wind's drift.
        """
        east, north = self.ground_en_m(state.time_s, state.downrange_m)
        return GuidedSample(
            time_s=state.time_s,
            velocity_mps=state.velocity_mps,
            path_angle_rad=state.path_angle_rad,
            heading_rad=math.atan2(self._sin_psi, self._cos_psi),
            altitude_m=state.altitude_m,
            east_m=east,
            north_m=north,
            bank_rad=0.0,
            downrange_m=state.downrange_m,
            acceleration_mps2=state.acceleration_mps2,
            opening_force_n=state.opening_force_n,
            stage=state.stage,
            landed=state.landed,
            left_brake=0.0,
            right_brake=0.0,
        )

    def remember(self, state: GuidedSample, truth: tuple) -> None:
        """Hold ``truth``, :func:`point_mass_truth` at ``state``, for :meth:`at` of that sample.

        The stepper computes it in the call that flies to ``state`` (:func:`guided_tick`),
        on the constants it then gives :attr:`constants`: :meth:`at` of that very sample takes
        it instead of computing it again (the same function of the same numbers).
        """
        self._remembered = (state, truth)

    def at(self, state) -> Kinematics:
        """The truth at a :class:`GuidedSample` (or a vertical-plane :class:`DropSample`)."""
        if not isinstance(state, GuidedSample):
            state = self.guided_sample(state)
        remembered = self._remembered
        h, left, right = state.altitude_m, state.left_brake, state.right_brake
        if remembered is not None and remembered[0] is state:
            truth = remembered[1]
        else:
            y = (
                state.velocity_mps, state.path_angle_rad, state.heading_rad, float(h),
                state.east_m, state.north_m, state.bank_rad, state.downrange_m,
            )  # fmt: skip
            truth = point_mass_truth(
                int(state.stage), state.time_s, y, self.constants, self._g, left, right
            )
        drag_n, lift_n, rates, ground, axes, ground_body, orientation = truth
        drag, lift = drag_n / self._mass_kg, lift_n / self._mass_kg
        m_w = self._load_kg
        return Kinematics(  # by position (a tick's cost): the fields in their order
            state.time_s,
            drag_n,
            lift_n,
            (-drag, 0.0, lift),
            rates,
            state.east_m,
            state.north_m,
            h,
            ground_body,
            ground,
            math.degrees(state.heading_rad) % 360.0,
            math.degrees(state.bank_rad),
            orientation,
            axes,
            left,
            right,
            (m_w * -drag, 0.0, m_w * lift),
            (state.east_m, state.north_m, h),
            ground_body,
            None,
            None,
        )


def acting_brakes(stage, left, right):
    """The brakes acting in ``stage`` under the command ``(left, right)``.

    None before full opening, the command from then on.
    """
    if stage != FULLY_OPEN:
        return 0.0, 0.0
    return left, right


def point_mass_truth(stage, t_s, y, c, g, left, right):
    """The numbers of the point mass's truth at ``y = (v, theta, psi, h, E, N, phi, s)``.

    ``(drag_n, lift_n, body rate, ground velocity ENU, body axes, ground velocity in
    parafoil, orientation_xyzw)`` in ``stage``, with the brakes ``(left, right)`` acting
    (:func:`acting_brakes`): what :meth:`PointMassKinematics.at` is made of (the module's
    docstring). A function of floats and the drop's constants, so that the stepper's one
    compiled call a tick computes it (:func:`guided_tick`).
    """
    v, theta, psi, h, phi = y[0], y[1], y[2], y[3], y[6]
    _, drag_factor, lift_factor = brake_effect(stage, left, right, g)
    u, w = v * math.cos(theta), v * math.sin(theta)
    drag_n, lift_n = aero_forces_n(stage, t_s, u, w, h, c)
    drag_n, lift_n = drag_n * drag_factor, lift_n * lift_factor
    layer = wind_layer(h, -v * math.sin(theta), g)
    slopes = guided_slopes(stage, layer, t_s, y, c, g, left, right)
    dtheta, dpsi, dphi = slopes[1], slopes[2], slopes[6]
    sin_t, cos_t = math.sin(theta), math.cos(theta)
    sin_f, cos_f = math.sin(phi), math.cos(phi)
    sin_p, cos_p = math.sin(psi), math.cos(psi)
    rate_x = dphi + dpsi * sin_t
    rate_y = dtheta * cos_f - dpsi * cos_t * sin_f
    rate_z = -dtheta * sin_f - dpsi * cos_t * cos_f
    w_e, w_n, _, _ = wind_at(h, layer, g)
    ground = ground_velocity_enu_mps(v, sin_t, cos_t, sin_p, cos_p, w_e, w_n)
    axes = body_axes(psi, theta, phi)
    wind = (w_e, w_n, 0.0)  # in parafoil: the airspeed along x plus the wind's components
    ground_body = (v + dot(axes[0], wind), dot(axes[1], wind), dot(axes[2], wind))
    orientation = orientation_xyzw(psi, theta, phi)
    return drag_n, lift_n, (rate_x, rate_y, rate_z), ground, axes, ground_body, orientation


def guided_tick(t, y, landed, t_target, step_s, c, g, left, right):
    """One tick of the point mass in one call: advance, then the sample's figures and truth.

    :func:`.kernels.guided_advance` to ``t_target`` under the command ``(left, right)``; then
    at the state reached its stage (:func:`.dynamics.stage_at`), the brakes acting there
    (:func:`acting_brakes`), its acceleration and opening force (:func:`.guided.guided_force`)
    and its truth (:func:`point_mass_truth`). ``(t, y, landed, steps, c, stage, left, right,
    accel, force, truth)``, ``c`` the constants from then on (a reefed drop's change at
    disreef). :class:`.guided_stepper.GuidedStepper`'s one compiled call a tick: each call
    unpacks the drop's constants anew (some 8 us a call), so there is one.
    """
    t, y, landed, steps, c = guided_advance(t, y, landed, t_target, step_s, c, g, left, right)
    stage = stage_at(t, c)
    left, right = acting_brakes(stage, left, right)
    accel, force = guided_force(stage, t, y, c, g, left, right)
    truth = point_mass_truth(stage, t, y, c, g, left, right)
    return t, y, landed, steps, c, stage, left, right, accel, force, truth


def orientation_xyzw(heading_rad: float, path_angle_rad: float, bank_rad: float) -> tuple:
    """Quaternion ``(x, y, z, w)`` of ``parafoil`` in ``map`` (ENU).

    ``q = q_z(pi/2 - psi) q_y(theta) q_x(phi)``: yaw from east to the heading, then the path
    angle about the new y (positive turns x downwards), then the bank about x.
    """
    yaw = 0.5 * (0.5 * math.pi - heading_rad)
    pitch, roll = 0.5 * path_angle_rad, 0.5 * bank_rad
    cz, sz = math.cos(yaw), math.sin(yaw)
    cy, sy = math.cos(pitch), math.sin(pitch)
    cx, sx = math.cos(roll), math.sin(roll)
    return (
        cz * cy * sx - sz * sy * cx,
        cz * sy * cx + sz * cy * sx,
        sz * cy * cx - cz * sy * sx,
        cz * cy * cx + sz * sy * sx,
    )


def body_axes(heading_rad: float, path_angle_rad: float, bank_rad: float) -> tuple:
    """The ``parafoil`` axes x, y, z as ENU unit vectors.

    x along the air velocity, z the lift's direction (the up-normal tilted right by the
    bank), y = z cross x (to the left); the rows of the rotation's transpose.
    """
    sin_t, cos_t = math.sin(path_angle_rad), math.cos(path_angle_rad)
    sin_p, cos_p = math.sin(heading_rad), math.cos(heading_rad)
    sin_f, cos_f = math.sin(bank_rad), math.cos(bank_rad)
    x = (cos_t * sin_p, cos_t * cos_p, -sin_t)
    up_normal = (sin_t * sin_p, sin_t * cos_p, cos_t)
    right = (cos_p, -sin_p, 0.0)
    z = (
        cos_f * up_normal[0] + sin_f * right[0],
        cos_f * up_normal[1] + sin_f * right[1],
        cos_f * up_normal[2] + sin_f * right[2],
    )
    # y = z cross x: minus the right wing, -sin(phi) up_normal + cos(phi) right
    y = (
        -(-sin_f * up_normal[0] + cos_f * right[0]),
        -(-sin_f * up_normal[1] + cos_f * right[1]),
        -(-sin_f * up_normal[2] + cos_f * right[2]),
    )
    return x, y, z


def ground_velocity_enu_mps(v, sin_theta, cos_theta, sin_psi, cos_psi, wind_east, wind_north):
    """The point mass's velocity over ground in ``map``: its air velocity plus the wind, m/s.

    ``v`` along the heading psi and the path angle theta (given by their sines and cosines),
    the wind ``(w_E, w_N)`` at the altitude (the module's docstring, "Ground velocity").
    """
    return (
        v * cos_theta * sin_psi + wind_east,
        v * cos_theta * cos_psi + wind_north,
        -v * sin_theta,
    )


def dot(a, b) -> float:
    """The dot product of two 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def in_body(axes: tuple, vector_enu: tuple) -> Vector:
    """An ENU vector's components along the ``parafoil`` axes (:func:`body_axes`)."""
    return (dot(axes[0], vector_enu), dot(axes[1], vector_enu), dot(axes[2], vector_enu))


#: The functions :mod:`.compiled` compiles (after :mod:`.rigid_body`'s), in calling order:
#: the truth the lockstep loop reads of many drops (:mod:`.fleet`) is this module's.
COMPILED = ('dot', 'in_body', 'body_axes', 'ground_velocity_enu_mps', 'orientation_xyzw')
COMPILED += ('acting_brakes', 'point_mass_truth', 'guided_tick')
