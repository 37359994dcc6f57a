"""One rigid-body drop stepped in simulated time: the second plant of the flight loop.

:class:`RigidBodyStepper` flies the opening as the point mass does (a
:class:`.guided_stepper.GuidedStepper`, the paper's model, a reefed stage included) and,
from just after full opening as flown (t_f2 belongs to filling; a reefed drop's is known at
disreef), the body of :mod:`.rigid_body` from the point mass's state at t_f2
(:func:`start_state`): fixed
RK4 steps (:func:`.rigid_body.rigid_advance`, compiled by :mod:`.compiled`), cut at a row of
the wind profile and at touchdown of the load, ending exactly on the requested time. Its
:attr:`~RigidBodyStepper.kinematics` is the truth the sensors read, from the body's own
state: at the load W, orientation and rates the body's (``parafoil`` is the body, FLU),
both read from the one rotation of the state's quaternion (:func:`.rigid_body.rotation`).
"""

from dataclasses import dataclass
import math
from typing import Optional

import numpy as np

from . import compiled
from .dynamics import FULLY_OPEN, Stage
from .guided import GuidedInputs, GuidedSample
from .guided_stepper import checked_command, GuidedStepper
from .kinematics import in_body, Kinematics, PointMassKinematics
from .parameters import OpeningInputs
from .rigid_body import (
    AIR_VELOCITY,
    ATTITUDE,
    attitude_quaternion,
    BODY_RATES,
    DISTANCE,
    euler_angles,
    load_ground_velocity_enu_mps,
    load_position_enu_m,
    map_axes,
    RigidConstants,
    rotation,
    STATE_SIZE,
    TRUTH_ALPHA,
    TRUTH_BETA,
    TRUTH_DRAG,
    TRUTH_LIFT,
    TRUTH_RISER_FORCE,
    TRUTH_SLOPES,
    TRUTH_SPECIFIC_FORCE,
)
from .stepper import DEFAULT_STEP_S, GLIDE_STEP_S


@dataclass(frozen=True)
class RigidBodySample(GuidedSample):
    """A state of the rigid body: the guided sample's fields of O, and the body's state.

    ``velocity_mps``, ``path_angle_rad``, ``heading_rad`` are those of O's velocity through
    the air, ``bank_rad`` the roll, ``acceleration_mps2`` the rate of the airspeed and
    ``opening_force_n`` the magnitude of the force the risers put on the load.
    ``body_state`` is the 14 components of :mod:`.rigid_body` (its attitude a quaternion:
    :data:`.rigid_body.ATTITUDE`), ``truth`` what the sensors read there
    (:func:`.rigid_body.rigid_truth`). The Euler angles are derived from the quaternion's
    rotation (:func:`.rigid_body.euler_angles`).
    """

    body_state: tuple = ()
    truth: tuple = ()  # rigid_body.rigid_truth at the state: the TRUTH_* slices

    @property
    def rotation(self) -> tuple:
        """The body-to-world (NED) rotation, by rows (:func:`.rigid_body.rotation`)."""
        return rotation(*self.body_state[ATTITUDE])

    @property
    def euler_rad(self) -> tuple[float, float, float]:
        """``(phi, theta, psi)``: roll, pitch, yaw (Z-Y-X), rad."""
        return euler_angles(self.rotation)

    @property
    def roll_rad(self) -> float:
        """Roll phi, rad, positive right wing down, in (-pi, pi]."""
        return self.euler_rad[0]

    @property
    def pitch_rad(self) -> float:
        """Pitch theta, rad, positive nose up, in [-pi/2, pi/2]."""
        return self.euler_rad[1]

    @property
    def yaw_rad(self) -> float:
        """Yaw psi, rad, clockwise from north, in (-pi, pi]."""
        return self.euler_rad[2]

    @property
    def yaw_rate_radps(self) -> float:
        """D psi / dt, rad/s: ``(q sin(phi) + r cos(phi)) / cos(theta)`` (Z-Y-X kinematics).

        An output: the state turns by its quaternion. At 90 deg of pitch the yaw has no rate
        (the angle itself is not defined there).
        """
        phi, theta, _ = self.euler_rad
        _, q, r = self.body_rates_radps
        return (q * math.sin(phi) + r * math.cos(phi)) / math.cos(theta)

    @property
    def body_rates_radps(self) -> tuple[float, float, float]:
        """``(p, q, r)`` in body axes (FRD), rad/s."""
        return tuple(self.body_state[BODY_RATES])


def start_state(sample: GuidedSample) -> np.ndarray:
    """The body's state at full opening from the point mass's (rigid_body.md, "When it flies").

    O at the point mass's position, roll and pitch 0, yaw the heading, the velocity through
    the air ``(v cos(theta), 0, v sin(theta))`` in body axes, rates 0, s carried on.
    """
    v, theta = sample.velocity_mps, sample.path_angle_rad
    y = np.zeros(STATE_SIZE)
    y[0], y[1], y[2] = sample.north_m, sample.east_m, sample.altitude_m
    y[ATTITUDE] = attitude_quaternion(0.0, 0.0, sample.heading_rad)
    y[AIR_VELOCITY] = v * math.cos(theta), 0.0, v * math.sin(theta)
    y[DISTANCE] = sample.downrange_m
    return y


def map_orientation_xyzw(attitude) -> tuple[float, float, float, float]:
    """Quaternion ``(x, y, z, w)`` of ``parafoil`` in ``map``, from the state's quaternion.

    ``q_map = q_ENU<-NED (x) e (x) q_FRD<-FLU``: the two constant turns are half turns, about
    ``(1, 1, 0) / sqrt 2`` (NED to ENU) and about x (FLU to FRD).
    """
    e0, e1, e2, e3 = attitude
    k = math.sqrt(0.5) / math.sqrt(e0 * e0 + e1 * e1 + e2 * e2 + e3 * e3)
    return (k * (e1 + e2), k * (e1 - e2), k * (e0 - e3), k * (e0 + e3))


def flu(vector) -> tuple[float, float, float]:
    """An FRD vector in FLU (``parafoil``): ``(x, -y, -z)``."""
    return (float(vector[0]), -float(vector[1]), -float(vector[2]))


class RigidBodyKinematics:
    """The truth of the rigid body's states, at the load W (rigid_body.md, "End, sensors").

    Before full opening (a :class:`GuidedSample` that is not a :class:`RigidBodySample`) the
    point mass's truth.
    """

    def __init__(self, inputs: OpeningInputs, point_mass: PointMassKinematics) -> None:
        self.inputs = inputs
        self._point_mass = point_mass

    def at(self, state) -> Kinematics:
        """The truth at one of the plant's samples (W's position, the body's attitude).

        The riser force is the truth's ``m_w (a_W - g) - F_W``; the centre of mass O's
        position is the state's, its velocity over ground the rate of that position.
        """
        if not isinstance(state, RigidBodySample):
            return self._point_mass.at(state)
        y, k = state.body_state, state.truth
        rot = state.rotation
        phi, _, psi = euler_angles(rot)
        p, q, r = state.body_rates_radps
        axes = map_axes(rot)
        east, north, h = load_position_enu_m(y, k)
        ground_enu = load_ground_velocity_enu_mps(k)
        centre_enu = (k[1], k[0], k[2])  # the slopes of O's north, east and h: over ground
        return Kinematics(
            state.time_s,
            k[TRUTH_DRAG],
            k[TRUTH_LIFT],
            flu(k[TRUTH_SPECIFIC_FORCE]),
            (p, -q, -r),
            east,
            north,
            h,
            in_body(axes, ground_enu),
            ground_enu,
            math.degrees(psi) % 360.0,
            math.degrees(phi),
            map_orientation_xyzw(y[ATTITUDE]),
            axes,
            state.left_brake,
            state.right_brake,
            flu(k[TRUTH_RISER_FORCE]),
            (y[1], y[0], y[2]),
            in_body(axes, centre_enu),
            k[TRUTH_ALPHA],
            k[TRUTH_BETA],
        )


class RigidBodyStepper:
    """Step one rigid-body drop forward in simulated time (see the module's docstring).

    ``step_s`` is the opening's step (the point mass's), ``glide_step_s`` the body's RK4
    step after full opening. The brake command is held between calls of :meth:`advance_to`
    and acts from full opening on, at once (the body's dynamics are the lag).
    """

    def __init__(
        self,
        inputs: OpeningInputs,
        guided: Optional[GuidedInputs] = None,
        step_s: float = DEFAULT_STEP_S,
        engine: Optional[compiled.Engine] = None,
        glide_step_s: float = GLIDE_STEP_S,
    ) -> None:
        self.inputs = inputs
        self.guided = guided or GuidedInputs()
        self.engine = compiled.engine() if engine is None else engine
        self.opening = GuidedStepper(inputs, self.guided, step_s, self.engine, glide_step_s)
        self.constants = RigidConstants.from_inputs(inputs)
        self.guided_constants = self.guided.constants(inputs)
        self.glide_step_s = float(glide_step_s)
        self.command = (0.0, 0.0)
        self.steps_taken = 0
        self._y: Optional[np.ndarray] = None  # the body's state, from full opening on
        self._t = 0.0
        self._landed = False
        self.kinematics = RigidBodyKinematics(inputs, self.opening.kinematics)

    @property
    def time_s(self) -> float:
        """Simulated time of the current state, s."""
        return self.opening.time_s if self._y is None else self._t

    @property
    def t_f2_s(self) -> float:
        """End of filling as flown, s: the point mass's; the body starts just after it.

        A reefed drop's is infinite until disreef t_r1, its airspeed there then setting t_d and
        t_f2.
        """
        return self.opening.t_f2_s

    @property
    def landed(self) -> bool:
        """True once the load reached the ground."""
        return self.opening.landed if self._y is None else self._landed

    @property
    def state(self) -> Optional[np.ndarray]:
        """The body's state (14 components), None before full opening."""
        return None if self._y is None else self._y.copy()

    def restore(self, t_s: float, state: np.ndarray, landed: bool) -> None:
        """Take the body's state (14 components) at ``t_s`` back, flown elsewhere.

        The lockstep loop (:mod:`parafoil_sim.guidance.lockstep`) flies the bodies of many
        drops with this stepper's kernel (:func:`.rigid_body.rigid_advance`) once each has
        started (:attr:`state` not None) and hands the last state back.
        """
        if self._y is None:
            raise ValueError('the body has not started: nothing to restore')
        self._t, self._y, self._landed = float(t_s), np.array(state, dtype=float), bool(landed)

    def set_command(self, left: float, right: float) -> None:
        """Hold the brake command ``(left, right)``, each in [0, 1], from the current time."""
        self.command = checked_command(left, right)

    def advance_to(self, t_s: float) -> GuidedSample:
        """Advance the state to simulated time ``t_s`` (not before the current time)."""
        if not math.isfinite(t_s):
            raise ValueError(f'target time {t_s} is not finite')
        if self._y is None:
            before = self.opening.steps_taken
            if math.isinf(self.opening.t_f2_s):  # a reefed drop: t_f2 is known at disreef t_r1
                self.opening.advance_to(min(float(t_s), self.opening.kinematics.constants.t_r1_s))
            t_f2 = self.opening.t_f2_s
            if not self.opening.landed:
                self.opening.advance_to(min(float(t_s), t_f2))
            self.steps_taken += self.opening.steps_taken - before
            if self.opening.landed or float(t_s) <= t_f2:  # t_f2 itself belongs to filling
                return self.opening.sample()
            self._y = start_state(self.opening.sample())
            self._t = self.opening.time_s
        left, right = self.command
        self._t, self._y, self._landed, steps = self.engine.rigid_advance(
            self._t, self._y, self._landed, float(t_s), self.glide_step_s, self.constants,
            self.guided_constants, left, right,
        )  # fmt: skip
        self.steps_taken += steps
        return self.sample()

    def sample(self) -> GuidedSample:
        """The current state: the point mass's before full opening, the body's after."""
        if self._y is None:
            return self.opening.sample()
        y = self._y
        left, right = self.command
        truth = tuple(
            self.engine.rigid_truth(y, self.constants, self.guided_constants, left, right)
        )
        rot = rotation(*y[ATTITUDE])
        u, v, w = y[AIR_VELOCITY]
        air = (
            rot[0] * u + rot[1] * v + rot[2] * w,
            rot[3] * u + rot[4] * v + rot[5] * w,
            rot[6] * u + rot[7] * v + rot[8] * w,
        )
        speed = math.sqrt(air[0] ** 2 + air[1] ** 2 + air[2] ** 2)
        du, dv, dw = truth[TRUTH_SLOPES][AIR_VELOCITY]
        accel = (u * du + v * dv + w * dw) / speed
        riser = truth[TRUTH_RISER_FORCE]
        return RigidBodySample(
            time_s=self._t,
            velocity_mps=speed,
            path_angle_rad=math.asin(air[2] / speed),
            heading_rad=math.atan2(air[1], air[0]),
            altitude_m=float(y[2]),
            east_m=float(y[1]),
            north_m=float(y[0]),
            bank_rad=euler_angles(rot)[0],
            downrange_m=float(y[DISTANCE]),
            acceleration_mps2=accel,
            opening_force_n=math.sqrt(riser[0] ** 2 + riser[1] ** 2 + riser[2] ** 2),
            stage=Stage(FULLY_OPEN),
            landed=self._landed,
            left_brake=left,
            right_brake=right,
            body_state=tuple(y.tolist()),
            truth=truth,
        )
