"""Many drops' glides stepped together: the lockstep loop's kernels, on the one definition.

The lockstep closed loop (:mod:`parafoil_sim.guidance.lockstep`) flies many drops tick by
tick; from full opening on (the point mass past t_f2, the rigid body once it has started)
each tick of each drop is one call here for all of them: the plant's own advance
(:func:`.kernels.guided_advance`, :func:`.rigid_body.rigid_advance`: the steppers' loops,
at their glide step) and then what the navigation instruments read of the state, from the
functions the one-flight truth is made of (:mod:`.kinematics`, :func:`.rigid_body.rigid_truth`,
:func:`.atmosphere.pressure_at_pa`). Nothing is written here but the loop over the drops and
where each value goes: :mod:`.compiled` compiles these from this text like every engine.

A drop's arrays are indexed by its number ``i`` (all the drops of the batch, ``t`` (n,),
``y`` (n, state size), ``landed`` (n,), the brakes held ``left``, ``right`` (n,), the field
the magnetometer reads ``field_enu_ut`` (n, 3), the constants ``cs``, ``gs`` (sequences of
n: a numba typed list when compiled)); ``flights`` lists the drops to step, their targets
``targets`` and their rows of ``out`` (len(flights), :data:`TRUTH_COLUMNS`) follow it.
"""

import math

from .atmosphere import pressure_at_pa
from .dynamics import FULLY_OPEN, stage_at
from .guided import guided_force, guided_slopes, wind_at, wind_layer
from .kernels import guided_advance
from .kinematics import body_axes, ground_velocity_enu_mps, in_body
from .rigid_body import (
    load_ground_velocity_enu_mps,
    load_position_enu_m,
    map_axes,
    rigid_advance,
    rigid_truth,
    rotation,
    TRUTH_RISER_FORCE,
)

#: The columns of ``out``: the load's east, north and altitude (m, from the deploy point),
#: its velocity over ground in ``map`` (m/s), the field the magnetometer reads in
#: ``parafoil`` (uT), the static pressure (Pa), the stage of the model and 1 where the state
#: is finite (else 0: the loop refuses it).
EAST, NORTH, ALTITUDE = 0, 1, 2
VELOCITY_EAST, VELOCITY_NORTH, VELOCITY_UP = 3, 4, 5
FIELD_X, FIELD_Y, FIELD_Z = 6, 7, 8
PRESSURE, STAGE, FINITE = 9, 10, 11
TRUTH_COLUMNS = 12
RISER_AT = TRUTH_RISER_FORCE.start


def write_truth(out, j, position, ground, axes, field, stage, finite):
    """Row ``j`` of ``out``: the navigation truth of one drop (the columns above)."""
    out[j, EAST], out[j, NORTH], out[j, ALTITUDE] = position[0], position[1], position[2]
    out[j, VELOCITY_EAST], out[j, VELOCITY_NORTH] = ground[0], ground[1]
    out[j, VELOCITY_UP] = ground[2]
    magnetic = in_body(axes, field)
    out[j, FIELD_X], out[j, FIELD_Y], out[j, FIELD_Z] = magnetic[0], magnetic[1], magnetic[2]
    out[j, PRESSURE] = pressure_at_pa(position[2])
    out[j, STAGE] = stage
    out[j, FINITE] = 1.0 if finite else 0.0


def point_mass_ticks(flights, t, y, landed, targets, step_s, cs, gs, left, right, field_enu_ut,
                     out):  # fmt: skip
    """Advance each point-mass drop of ``flights`` to its target, its navigation truth to ``out``.

    The steps are :class:`.guided_stepper.GuidedStepper`'s from full opening on (``step_s``
    its glide step), the brakes held over the call acting (full opening); the truth is
    :class:`.kinematics.PointMassKinematics`'s at the state, and the state is finite where
    the flight loop takes it so (speed, path angle, altitude and opening force).
    """
    for j in range(flights.shape[0]):
        i = flights[j]
        c, g = cs[i], gs[i]
        start = (y[i, 0], y[i, 1], y[i, 2], y[i, 3], y[i, 4], y[i, 5], y[i, 6], y[i, 7])
        ti, state, li, _, _ = guided_advance(
            t[i], start, landed[i], targets[j], step_s, c, g, left[i], right[i]
        )
        t[i], landed[i] = ti, li
        for k in range(8):
            y[i, k] = state[k]
        stage = stage_at(ti, c)
        force = guided_force(stage, ti, state, c, g, left[i], right[i])[1]
        v, theta, psi, h, phi = state[0], state[1], state[2], state[3], state[6]
        finite = (
            math.isfinite(v) and math.isfinite(theta) and math.isfinite(h)
            and math.isfinite(force)
        )  # fmt: skip
        sin_t, cos_t = math.sin(theta), math.cos(theta)
        sin_p, cos_p = math.sin(psi), math.cos(psi)
        layer = wind_layer(h, -v * math.sin(theta), g)
        w_e, w_n, _, _ = wind_at(h, layer, g)
        ground = ground_velocity_enu_mps(v, sin_t, cos_t, sin_p, cos_p, w_e, w_n)
        field = (field_enu_ut[i, 0], field_enu_ut[i, 1], field_enu_ut[i, 2])
        position = (state[4], state[5], h)
        write_truth(out, j, position, ground, body_axes(psi, theta, phi), field, stage, finite)


def rigid_ticks(flights, t, y, landed, targets, step_s, cs, gs, left, right, field_enu_ut, out):
    """Advance each rigid-body drop of ``flights`` to its target, its navigation truth to ``out``.

    The body's steps (:class:`.rigid_stepper.RigidBodyStepper`'s once it has started:
    ``step_s`` its glide step), the truth at the load W (:class:`.rigid_stepper.
    RigidBodyKinematics`); the state is finite where its 14 components and the riser force
    are.
    """
    for j in range(flights.shape[0]):
        i = flights[j]
        c, g = cs[i], gs[i]
        ti, state, li, _ = rigid_advance(
            t[i], y[i].copy(), landed[i], targets[j], step_s, c, g, left[i], right[i]
        )
        t[i], landed[i] = ti, li
        y[i, :] = state
        truth = rigid_truth(state, c, g, left[i], right[i])
        finite = True
        for k in range(state.shape[0]):
            finite = finite and math.isfinite(state[k])
        for k in range(RISER_AT, RISER_AT + 3):  # the riser force: the sample's opening force
            finite = finite and math.isfinite(truth[k])
        axes = map_axes(rotation(state[3], state[4], state[5], state[6]))
        field = (field_enu_ut[i, 0], field_enu_ut[i, 1], field_enu_ut[i, 2])
        write_truth(out, j, load_position_enu_m(state, truth), load_ground_velocity_enu_mps(truth),
                    axes, field, FULLY_OPEN, finite)  # fmt: skip


def point_mass_track(t, y, c, g, targets, left, right, step_s, out):
    """Fly one point-mass drop through ``targets`` (s, rising): its track to ``out`` (n, 6).

    Leg ``k`` ends on ``targets[k]`` with the brakes ``left[k]``, ``right[k]`` held over it
    (:func:`.kernels.guided_advance`, steps of at most ``step_s``); row ``k`` of ``out`` is the
    load's east, north and altitude (m) and its velocity over ground (east, north, up, m/s:
    the slopes of the position, :func:`.guided.guided_slopes`, fully open) there. The fit's
    model (:mod:`parafoil_sim.calibration.descent_fit`), in one call a flight.
    """
    landed = False
    for k in range(targets.shape[0]):
        t, y, landed, _, c = guided_advance(t, y, landed, targets[k], step_s, c, g, left[k],
                                            right[k])  # fmt: skip
        layer = wind_layer(y[3], -y[0] * math.sin(y[1]), g)
        slopes = guided_slopes(FULLY_OPEN, layer, t, y, c, g, left[k], right[k])
        out[k, EAST], out[k, NORTH], out[k, ALTITUDE] = y[4], y[5], y[3]
        out[k, VELOCITY_EAST], out[k, VELOCITY_NORTH] = slopes[4], slopes[5]
        out[k, VELOCITY_UP] = slopes[3]


def rigid_track(t, y, c, g, targets, left, right, step_s, out):
    """Fly one rigid body through ``targets`` as :func:`point_mass_track`: the load W's track.

    Each leg is :func:`.rigid_body.rigid_advance`'s; row ``k`` of ``out`` is W's position
    and velocity over ground (:func:`.rigid_body.rigid_truth` with the leg's brakes) there.
    """
    landed = False
    for k in range(targets.shape[0]):
        t, y, landed, _ = rigid_advance(t, y, landed, targets[k], step_s, c, g, left[k],
                                        right[k])  # fmt: skip
        truth = rigid_truth(y, c, g, left[k], right[k])
        position = load_position_enu_m(y, truth)
        ground = load_ground_velocity_enu_mps(truth)
        out[k, EAST], out[k, NORTH], out[k, ALTITUDE] = position[0], position[1], position[2]
        out[k, VELOCITY_EAST], out[k, VELOCITY_NORTH] = ground[0], ground[1]
        out[k, VELOCITY_UP] = ground[2]


#: The functions :mod:`.compiled` compiles (after :mod:`.kinematics`'), in calling order.
COMPILED = ('write_truth', 'point_mass_ticks', 'rigid_ticks', 'point_mass_track', 'rigid_track')
