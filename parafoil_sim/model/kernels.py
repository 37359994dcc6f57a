"""The loops of the three engines around the one definition in :mod:`.dynamics`.

Plain Python on floats and numpy arrays, written so that numba compiles them (see
:mod:`.compiled`); no equation is written here, only integrators and searches that call
:func:`~.dynamics.slopes`, :func:`~.dynamics.step_start`,
:func:`~.dynamics.rk4_step_to_ground`, :func:`~.dynamics.force_from_slopes` and the checks.
Run uncompiled, they are the reference path of the tests (a spy on the definition sees every
evaluation).
"""

import math

import numpy as np

from .atmosphere import G0_MPS2
from .dynamics import (
    deployed_on_ground,
    DISREEF,
    disreef_constants,
    disreef_pending,
    drop_constants,
    FILLING,
    force_from_slopes,
    FULLY_OPEN,
    glide_rate_per_s,
    has_reefed_stage,
    INITIAL_INFLATION,
    initial_state,
    path_rates,
    reaches_ground,
    REEFED,
    reefed_rate_per_s,
    rk4_step,
    rk4_step_to_ground,
    slopes,
    snatch_constants,
    snatch_summary,
    snatch_tension_n,
    stage_at,
    stage_end_s,
    STAGE_ORDER,
    state_force_n,
    step_stage,
    step_start,
)
from .guided import crossed_row, guided_slopes, guided_step_to_ground

prange = range  # numba.prange once compiled

# ---------------------------------------------------------------------------------------
# Batch: fixed-step RK4 per drop, stage by stage on each drop's own grid.


def refine_peak(forces, steps):
    """Largest grid value, its (fractional) index and the parabola's error bounds.

    Returns ``(f, position, index_error, force_error)``. The parabola through three grid points
    is centred on the largest sample, or next to it when that is the first or last of the
    stage (a peak against a kink); its vertex is used only where it lies among the three
    points and above the largest sample. With the vertex used, ``index_error`` bounds the
    error of its position (in grid steps) and ``force_error`` that of its value (N), from the
    third difference f''' h^3 (see :func:`peak_error_bounds`); for a grid value they are 0 at
    the stage's ends (the kinks, exact grid times) and infinite inside (a peak the parabola
    does not resolve: the stage is refined).
    """
    i = 0
    for k in range(1, steps + 1):
        if forces[k] > forces[i]:
            i = k
    f_max = forces[i]
    if steps < 2:
        return f_max, float(i), 0.0, 0.0
    j = min(max(i, 1), steps - 1)
    fm, f0, fp = forces[j - 1], forces[j], forces[j + 1]
    curvature = fm - 2.0 * f0 + fp
    # A grid value that is no parabola's vertex is exact in time only on a stage's end (a
    # peak against a kink); inside the stage its error is unknown, so the bound is infinite.
    unknown = 0.0 if i == 0 or i == steps else math.inf
    if not (math.isfinite(curvature) and curvature < 0.0):
        return f_max, float(i), unknown, unknown
    offset = 0.5 * (fm - fp) / curvature
    vertex = f0 - 0.25 * (fm - fp) * offset
    if math.isfinite(vertex) and abs(offset) <= 1.0 and vertex >= f_max:
        index_error, force_error = peak_error_bounds(forces, steps, j, offset, curvature)
        return vertex, j + offset, index_error, force_error
    return f_max, float(i), unknown, unknown


def peak_error_bounds(forces, steps, j, offset, curvature):
    """Error of the parabola's vertex through ``forces[j - 1 : j + 2]``: (index, force).

    With D2 and D3 the second and third differences (grid units), a cubic's vertex taken from
    the parabola is off by (D3 / D2) (1/6 + offset^2 / 2) steps (the central first difference
    carries D3 / 6, the Taylor step from the centre to the peak D3 offset^2 / 2), and its value
    by at most |D3| max|s (s^2 - 1)| / 6 = |D3| / (9 sqrt 3) (interpolation error of the
    parabola within the three points). D3 is taken on both sides of the three points, and the
    larger used, so that a sharp peak (where D3 changes across them: the fourth derivative)
    is not judged by its flatter side; at a stage's end the one side there is. With fewer than
    four points the bounds are infinite (refine).
    """
    if steps < 3:
        return math.inf, math.inf
    third = 0.0
    if j + 2 <= steps:
        third = abs(forces[j + 2] - 3.0 * forces[j + 1] + 3.0 * forces[j] - forces[j - 1])
    if j - 2 >= 0:
        left = abs(forces[j + 1] - 3.0 * forces[j] + 3.0 * forces[j - 1] - forces[j - 2])
        third = max(third, left)
    if not math.isfinite(third):
        return math.inf, math.inf
    index_error = third / abs(curvature) * (1.0 / 6.0 + 0.5 * offset * offset)
    return index_error, third / (9.0 * math.sqrt(3.0))


def grid_time(t0, duration, power, position, steps):
    """Time of grid position ``position`` (of ``steps``) on a stage graded by ``power``, s.

    t = t0 + duration (position / steps)^power: uniform for power 1, finer at the stage's
    start for power > 1.
    """
    if power == 1.0:  # no power on a uniform grid (every stage but a graded first one)
        return t0 + duration * (position / steps)
    return t0 + duration * (position / steps) ** power


def stage_grid_power(stage, c):
    """Grading of a stage's grid: 1/n in initial inflation for n < 1, else 1 (uniform).

    (t/t_f1)^n is singular at t = 0 for n < 1 (its slope is infinite), which costs RK4 its
    order on a uniform grid. On t = t_f1 s^(1/n) the area is linear in s and dt/ds = t_f1
    s^(1/n - 1) / n is smooth, so the drop is as smooth in s as a drop with n = 1 is in t.
    The disreef inflation, ((t - t_r1) / (t_d - t_r1))^n, is graded the same way.
    """
    if (stage == INITIAL_INFLATION or stage == DISREEF) and c.inflation_exponent < 1.0:
        return 1.0 / c.inflation_exponent
    return 1.0


def stage_span(stage, c, u, w, h, glide_s, steps_initial, steps_filling, min_glide, rate_step,
               max_glide):  # fmt: skip
    """Start, length and base step count of a stage's grid: ``(t0, duration, steps)``.

    The glide's count follows its fastest rate (:func:`~.dynamics.glide_rate_per_s`) at its
    start ``(u, w, h)``, between ``min_glide`` and ``max_glide``; the reefed stage's (constant
    coefficients too) by the same rule on its own rate (:func:`~.dynamics.reefed_rate_per_s`),
    the disreef inflation's as the initial inflation's.
    """
    if stage == INITIAL_INFLATION:
        return 0.0, c.t_f1_s, steps_initial
    if stage == FILLING:
        return c.t_d_s, c.t_f2_s - c.t_d_s, steps_filling
    if stage == REEFED:
        duration = c.t_r1_s - c.t_f1_s
        needed = duration * reefed_rate_per_s(u, w, h, c) / rate_step
        return c.t_f1_s, duration, min(max(min_glide, int(math.ceil(needed))), max_glide)
    if stage == DISREEF:
        return c.t_r1_s, c.t_d_s - c.t_r1_s, steps_initial
    needed = glide_s * glide_rate_per_s(u, w, h, c) / rate_step
    return c.t_f2_s, glide_s, min(max(min_glide, int(math.ceil(needed))), max_glide)


def stage_peak(
    forces, steps, duration, power, best_f, landed, peak_time_tol_s, peak_force_rel_tol, max_steps
):  # fmt: skip
    """The stage's largest force and the step count its error bound asks for.

    Returns ``(f_peak, position, next_steps)``: ``next_steps`` is 0 when the grid stands,
    else the count to run the stage again with. A stage is refined only if it holds the
    largest force so far at a parabola vertex whose error bound (:func:`peak_error_bounds`)
    exceeds ``peak_time_tol_s`` or ``peak_force_rel_tol`` of the force (the time bound scales
    as h^2, the force bound as h^3), up to ``max_steps``; a stage that ended at touchdown
    (``landed``) too, unless its largest value is the last before the touchdown.
    """
    f_peak, position, index_error, force_error = refine_peak(forces, steps)
    if f_peak < best_f or steps >= max_steps:
        return f_peak, position, 0
    if landed and not math.isfinite(index_error):
        return f_peak, position, 0  # a peak against the touchdown: the grid value stands
    # the local step at the peak, s: duration d(s^power)/ds / steps
    local_dt = duration * power * (max(position, 0.5) / steps) ** (power - 1.0) / steps
    time_factor = math.sqrt(index_error * local_dt / peak_time_tol_s)
    force_factor = (force_error / (peak_force_rel_tol * f_peak)) ** (1.0 / 3.0)
    factor = max(time_factor, force_factor)
    if factor <= 1.0:
        return f_peak, position, 0
    more = int(math.ceil(1.1 * factor * steps)) if math.isfinite(factor) else 4 * steps
    return f_peak, position, min(more, max_steps)


# ---------------------------------------------------------------------------------------
# The batch's drop, written once: the peak search on each stage's grid, and what else a study
# asks for (the riser force, the altitude at full opening, the glide criterion), in one pass.

#: Whether the drop's loop may follow the riser force and the glide band at all (besides the
#: peak, always followed). :mod:`.compiled` builds ``batch_peaks``, the peak's own kernel,
#: from these same functions with both frozen False (:data:`SPECIALISED`), so that numba
#: drops the followers from its machine code: one source, two compiled copies, the peaks of
#: both equal to the bit.
FOLLOWS_RISER = True
FOLLOWS_GLIDE = True
FOLLOWS_LINE = True
#: Grid steps over the snatch [0, t_s] on which the line force F_k + T is searched.
SNATCH_STEPS = 64


def riser_force_from_slopes(k, c):
    """Riser force m_w |D + L| / M (N) from the slopes: the aerodynamic part of (du, dw)."""
    return c.load_mass_kg * math.sqrt(k[0] * k[0] + (k[1] - G0_MPS2) * (k[1] - G0_MPS2))


def hermite_root(y0, d0, y1, d1, dt):
    """A root in [0, 1] of a cubic Hermite over a step: its fraction of the step.

    Values y0, y1 (of opposite signs, or y1 = 0) and slopes d0, d1 over a step of length
    ``dt``. Bisection on the cubic, 45 halvings (3e-14 of the step).
    """
    lo, hi = 0.0, 1.0
    sign = 1.0 if y0 > 0.0 else -1.0
    for _ in range(45):
        s = 0.5 * (lo + hi)
        if sign * hermite_value(y0, d0, y1, d1, dt, s) > 0.0:
            lo = s
        else:
            hi = s
    return hi


def hermite_value(y0, d0, y1, d1, dt, s):
    """The cubic Hermite interpolant at fraction ``s`` of a step of length ``dt``."""
    s2 = s * s
    s3 = s2 * s
    return (
        (2.0 * s3 - 3.0 * s2 + 1.0) * y0
        + (s3 - 2.0 * s2 + s) * dt * d0
        + (-2.0 * s3 + 3.0 * s2) * y1
        + (s3 - s2) * dt * d1
    )


def stage_run_outputs(
    stage, c, u, w, h, x, t0, duration, steps, power, landed, theta_s, band, riser, glide
):  # fmt: skip
    """RK4 over one stage on its grid: the opening forces, touchdown, and what else is asked.

    The force at every grid point until touchdown; at touchdown (the force there counts: the
    window ends there) its time and force. ``riser`` and ``glide`` say what else to follow:
    the riser force, and the glide band (with ``glide`` the drop is continued below the
    ground after touchdown, ``landed`` on entry or in this stage, for the glide criterion
    only; without, the stage ends at touchdown).
    Returns ``(forces, risers, u, w, h, x, landed_here, t_land, f_land, r_land, entry,
    t_entry, h_entry)``: ``risers`` like ``forces`` (-inf after touchdown); ``entry`` 1 if
    the path angle enters the band |theta - theta_s| <= band in the stage and stays in it to
    the stage's end (``t_entry``, ``h_entry``: the time and altitude of the last entry, roots
    of the cubic Hermite of theta and h over its step), 0 if it never leaves the band, -1 if
    it ends outside.
    """
    riser = riser and FOLLOWS_RISER
    glide = glide and FOLLOWS_GLIDE
    forces = np.full(steps + 1, -np.inf)
    risers = np.full(steps + 1 if riser else 1, -np.inf)
    landed_here = False
    t_land, f_land, r_land = 0.0, -np.inf, -np.inf
    entry, t_entry, h_entry = 0.0, 0.0, 0.0
    theta_prev, rate_prev, h_prev, w_prev, t_prev = 0.0, 0.0, 0.0, 0.0, t0
    t = t0
    for k in range(steps + 1):
        k1, rho = step_start(stage, t, u, w, h, c)
        if not landed:
            forces[k] = force_from_slopes(u, w, k1, c)[1]
            if riser:
                risers[k] = riser_force_from_slopes(k1, c)
        if glide:
            theta = math.atan2(w, u)
            rate = path_rates(u, w, k1[0], k1[1])[2]
            inside = abs(theta - theta_s) <= band
            if k > 0 and inside and abs(theta_prev - theta_s) > band:
                edge = theta_s + band if theta_prev > theta_s else theta_s - band
                dt = t - t_prev
                s = hermite_root(theta_prev - edge, rate_prev, theta - edge, rate, dt)
                entry, t_entry = 1.0, t_prev + s * dt
                h_entry = hermite_value(h_prev, -w_prev, h, -w, dt, s)
            if k == steps and not inside:
                entry = -1.0
            theta_prev, rate_prev, h_prev, w_prev, t_prev = theta, rate, h, w, t
        if k == steps:
            break
        t_next = grid_time(t0, duration, power, k + 1.0, steps)
        if k + 1 == steps:
            t_next = t0 + duration  # the stage ends exactly on its kink
        if landed:
            u, w, h, x = rk4_step(stage, t, u, w, h, x, t_next - t, c, k1, rho)
        else:
            u1, w1, h1, x1, dt_used, touched = rk4_step_to_ground(
                stage, t, u, w, h, x, t_next - t, c, k1, rho
            )
            if touched:  # the force at touchdown counts: the window ends there
                t_land = t + dt_used
                f_land = state_force_n(stage, t_land, u1, w1, h1, c)[1]
                if riser:
                    r_land = riser_force_from_slopes(slopes(stage, t_land, u1, w1, h1, c), c)
                landed, landed_here = True, True
                if not glide:
                    u, w, h, x = u1, w1, h1, x1
                    break
                u, w, h, x = rk4_step(stage, t, u, w, h, x, t_next - t, c, k1, rho)
            else:
                u, w, h, x = u1, w1, h1, x1
        t = t_next
    return (
        forces, risers, u, w, h, x, landed_here, t_land, f_land, r_land, entry, t_entry,
        h_entry,
    )  # fmt: skip


def drop_outputs(
    c, u, w, h, glide_s, steps_initial, steps_filling, min_glide, rate_step, max_glide,
    peak_time_tol_s, peak_force_rel_tol, max_steps, theta_s, band, riser, glide, out, i,
):  # fmt: skip
    """Outputs of one drop by fixed-step RK4 into column ``i`` of ``out`` (7, N).

    Rows: peak force (N), its time (s), the largest riser force (N), the altitude at t_f2
    (m; NaN if the drop lands first), the glide time (s) and the altitude there (m; both NaN
    if the glide is not reached above the ground within the window), and 1 if the path angle
    is in the glide band at the end of the window (whether or not above the ground), else 0;
    rows 11 to 14 with a reefed stage: the largest force of the initial inflation and the
    reefed stage and its time, and of the disreef inflation and the filling and its time
    (NaN without a reefed stage, or a stage not reached). With a reefed stage the drop flies
    its five stages (:data:`~.dynamics.STAGE_ORDER`) and goes on at disreef with the times
    from the speed there (:func:`~.dynamics.disreef_constants`); each stage's peak is refined
    against the largest force of its pair so far, so both pairs' peaks meet the contract.
    Only what ``riser`` (the riser force) and ``glide`` (the glide band, followed in the
    full-open stage, through the ground) ask for is followed; the rows of the others are
    left as NaN. The peak is found whatever is asked, on the same grids with the same
    refinement, so it does not depend on what else is followed.

    Each stage starts on its base step count. If the stage holds the largest force so far at
    a parabola vertex whose error bound (:func:`peak_error_bounds`) exceeds
    ``peak_time_tol_s`` or ``peak_force_rel_tol`` of the force, the stage is run again from
    its start with the count that brings the bound within them (the time bound scales as
    h^2, the force bound as h^3), up to ``max_steps``; a stage that ends at touchdown too,
    unless its largest value is the last before the touchdown (then the touchdown's own force
    is compared).
    """
    riser = riser and FOLLOWS_RISER
    glide = glide and FOLLOWS_GLIDE
    best_f = state_force_n(INITIAL_INFLATION, 0.0, u, w, h, c)[1]
    best_r = riser_force_from_slopes(slopes(INITIAL_INFLATION, 0.0, u, w, h, c), c)
    best_t = 0.0
    out[2, i] = math.nan
    out[3, i] = math.nan
    out[4, i] = math.nan
    out[5, i] = math.nan
    out[6, i] = math.nan
    reefed = has_reefed_stage(c)
    # the largest force of each pair of stages (initial + reefed, disreef + filling), its time
    reefed_f, reefed_t, disreef_f, disreef_t = -np.inf, math.nan, -np.inf, math.nan
    for row in range(11, 15):
        out[row, i] = math.nan
    if deployed_on_ground(h, w, c):
        out[0, i], out[1, i] = best_f, best_t
        if riser:
            out[2, i] = best_r
        if glide:
            out[6, i] = 0.0
        if reefed:
            out[11, i], out[12, i] = best_f, best_t
        return
    x = 0.0
    landed = False
    glide_t, glide_h, glide_state = 0.0, 0.0, -1.0
    for stage in STAGE_ORDER:
        if (stage == REEFED or stage == DISREEF) and not reefed:
            continue
        if landed and not glide:
            break  # the window ended at touchdown and nothing follows the drop below it
        if stage == FULLY_OPEN and glide_s <= 0.0:
            break
        if stage == DISREEF:  # the disreef times from the speed at disreef
            c = disreef_constants(c, math.sqrt(u * u + w * w))
        first_pair = stage == INITIAL_INFLATION or stage == REEFED
        in_pair = reefed and stage != FULLY_OPEN
        threshold = best_f
        if in_pair:
            threshold = min(best_f, reefed_f if first_pair else disreef_f)
        t0, duration, steps = stage_span(
            stage, c, u, w, h, glide_s, steps_initial, steps_filling, min_glide, rate_step,
            max_glide,
        )  # fmt: skip
        power = stage_grid_power(stage, c)
        start = (u, w, h, x)
        f_peak, position = -np.inf, 0.0
        follow_glide = glide and stage == FULLY_OPEN
        while True:
            u, w, h, x = start
            (
                forces, risers, u, w, h, x, landed_here, t_land, f_land, r_land,
                entry_found, entry_t, entry_h,
            ) = stage_run_outputs(
                stage, c, u, w, h, x, t0, duration, steps, power, landed, theta_s, band,
                riser, follow_glide,
            )  # fmt: skip
            if landed:
                break  # after touchdown only the glide is followed: no peak to refine
            f_peak, position, steps_next = stage_peak(
                forces, steps, duration, power, threshold, landed_here, peak_time_tol_s,
                peak_force_rel_tol, max_steps,
            )  # fmt: skip
            if steps_next == 0:
                break
            steps = steps_next
        if not landed:
            if f_peak > best_f:
                best_f, best_t = f_peak, grid_time(t0, duration, power, position, steps)
            if in_pair:
                f_pair, t_pair = f_peak, grid_time(t0, duration, power, position, steps)
                if landed_here and f_land > f_pair:
                    f_pair, t_pair = f_land, t_land
                if first_pair and f_pair > reefed_f:
                    reefed_f, reefed_t = f_pair, t_pair
                elif not first_pair and f_pair > disreef_f:
                    disreef_f, disreef_t = f_pair, t_pair
            if riser:
                r_peak = refine_peak(risers, steps)[0]
                if r_peak > best_r:
                    best_r = r_peak
            if landed_here:
                if f_land > best_f:
                    best_f, best_t = f_land, t_land
                if r_land > best_r:
                    best_r = r_land
                landed = True
        if stage == FILLING and not landed:
            out[3, i] = h
        if stage == FULLY_OPEN:
            glide_state, glide_t, glide_h = entry_found, entry_t, entry_h
    out[0, i], out[1, i] = best_f, best_t
    if riser:
        out[2, i] = best_r
    if reefed_f > -np.inf:
        out[11, i], out[12, i] = reefed_f, reefed_t
    if disreef_f > -np.inf:
        out[13, i], out[14, i] = disreef_f, disreef_t
    if not glide:
        return
    out[6, i] = 1.0 if glide_state >= 0.0 else 0.0
    if glide_state == 0.0:  # in the band from full opening on
        glide_t, glide_h = c.t_f2_s, out[3, i]
    if glide_state >= 0.0 and glide_h > c.ground_altitude_m:
        out[4, i] = glide_t
        out[5, i] = glide_h


def snatch_line_peak(c, s, u, w, h, steps):
    """Largest line force F_k + T over the snatch [0, t_s] and its time: ``(F, t)``.

    The snatch does not change the trajectory (it is internal to the system), so the drop is
    flown from line stretch by the stepper's loop (:func:`advance`, cut at the kinks) to
    each of ``steps + 1`` equally spaced times of the snatch, F_k + T taken there and its
    largest value refined by the parabola of :func:`refine_peak`. A drop that lands within
    the snatch ends it there.
    """
    t_s = snatch_summary(s)[2]
    forces = np.full(steps + 1, -np.inf)
    t, x, landed = 0.0, 0.0, deployed_on_ground(h, w, c)
    dt = t_s / steps
    for k in range(steps + 1):
        t_k = t_s if k == steps else k * dt
        if k > 0:
            t, u, w, h, x, landed, _, c = advance(t, u, w, h, x, landed, t_k, dt, c)
        forces[k] = state_force_n(stage_at(t, c), t, u, w, h, c)[1] + snatch_tension_n(t, s)
        if landed:
            break
    f_line, position, _, _ = refine_peak(forces, steps)
    return f_line, min(position * dt, t_s)


def batch_outputs(
    samples, glide_s, steps_initial, steps_filling, min_glide, rate_step, max_glide,
    peak_time_tol_s, peak_force_rel_tol, max_steps, band, riser, glide, line, out,
):  # fmt: skip
    """Outputs of every row of ``samples`` (N, D) into ``out`` (15, N); drops in parallel.

    A row holds one drop's inputs in :data:`~.input_specs.INPUT_ORDER`; the definition reads
    them (:func:`~.dynamics.drop_constants`, :func:`~.dynamics.initial_state`), this loop
    names none. The rows of ``out``, ``riser`` and ``glide`` as in :func:`drop_outputs`.
    ``band`` is the half-width of the glide band, rad. With ``line``, rows 7 to 10: the
    largest line force F_k + T over the drop (N; the peak force without a snatch), the
    snatch's peak tension (N), its time and the snatch's duration (s; NaN without a snatch).
    Rows 11 to 14, the reefed stage's peaks, as in :func:`drop_outputs`.
    ``batch_peaks`` is this function compiled with nothing but the peak followed
    (:data:`SPECIALISED`).
    """
    line = line and FOLLOWS_LINE
    for i in prange(samples.shape[0]):
        values = samples[i]
        c = drop_constants(values)
        u, w, h, _ = initial_state(values)
        theta_s = math.atan2(c.drag_area_full_m2, c.lift_area_full_m2)
        drop_outputs(
            c, u, w, h, glide_s, steps_initial, steps_filling, min_glide, rate_step, max_glide,
            peak_time_tol_s, peak_force_rel_tol, max_steps, theta_s, band, riser, glide, out, i,
        )  # fmt: skip
        if line:
            out[7, i] = out[0, i]
            out[8, i], out[9, i], out[10, i] = math.nan, math.nan, math.nan
            s = snatch_constants(values)
            if s.speed_mps > 0.0:
                out[8, i], out[9, i], out[10, i] = snatch_summary(s)
                out[7, i] = max(out[0, i], snatch_line_peak(c, s, u, w, h, SNATCH_STEPS)[0])


# ---------------------------------------------------------------------------------------
# Stepper: RK4 steps of at most step_s, cut at the kinks and at the requested time.


def advance(t, u, w, h, x, landed, t_target, step_s, c):
    """Advance one drop to ``t_target``: ``(t, u, w, h, x, landed, steps, c)``.

    Steps are cut at every kink (t_f1, t_r1, t_d, t_f2). A reefed drop that reaches disreef
    t_r1 goes on with the times from the speed there (:func:`~.dynamics.disreef_constants`):
    the constants returned are those from then on (``c`` itself without a reefed stage).
    """
    steps = 0
    while not landed and t < t_target:
        if disreef_pending(c, t):
            c = disreef_constants(c, math.sqrt(u * u + w * w))
        stage = step_stage(t, c)
        end = t_target
        if t < c.t_f1_s < end:
            end = c.t_f1_s
        if t < c.t_r1_s < end:
            end = c.t_r1_s
        if t < c.t_d_s < end:
            end = c.t_d_s
        if t < c.t_f2_s < end:
            end = c.t_f2_s
        end = min(end, t + step_s)
        k1, rho = step_start(stage, t, u, w, h, c)
        u, w, h, x, dt, landed = rk4_step_to_ground(stage, t, u, w, h, x, end - t, c, k1, rho)
        steps += 1
        # exactly on a kink when cut there: the next step is the next stage's
        t = t + dt if landed else end
    if disreef_pending(c, t) and not landed:  # on disreef itself: the times from there on
        c = disreef_constants(c, math.sqrt(u * u + w * w))
    return t, u, w, h, x, landed, steps, c


# ---------------------------------------------------------------------------------------
# Solver: adaptive Dormand-Prince 5(4) per stage with its 4th-order dense output
# (the coefficients of Dormand and Prince 1980, dense output of Shampine 1986).

RK_C = np.array([0.0, 1 / 5, 3 / 10, 4 / 5, 8 / 9, 1.0])
RK_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [1 / 5, 0.0, 0.0, 0.0, 0.0],
        [3 / 40, 9 / 40, 0.0, 0.0, 0.0],
        [44 / 45, -56 / 15, 32 / 9, 0.0, 0.0],
        [19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729, 0.0],
        [9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656],
    ]
)
RK_B = np.array([35 / 384, 0.0, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84])
RK_E = np.array([-71 / 57600, 0.0, 71 / 16695, -71 / 1920, 17253 / 339200, -22 / 525, 1 / 40])
RK_P = np.array(
    [
        [1.0, -8048581381 / 2820520608, 8663915743 / 2820520608, -12715105075 / 11282082432],
        [0.0, 0.0, 0.0, 0.0],
        [
            0.0,
            131558114200 / 32700410799,
            -68118460800 / 10900136933,
            87487479700 / 32700410799,
        ],
        [0.0, -1754552775 / 470086768, 14199869525 / 1410260304, -10690763975 / 1880347072],
        [
            0.0,
            127303824393 / 49829197408,
            -318862633887 / 49829197408,
            701980252875 / 199316789632,
        ],
        [0.0, -282668133 / 205662961, 2019193451 / 616988883, -1453857185 / 822651844],
        [0.0, 40617522 / 29380423, -110615467 / 29380423, 69997945 / 29380423],
    ]
)


def guided_advance(t, y, landed, t_target, step_s, c, g, left, right):
    """Advance one guided drop to ``t_target``: ``(t, y, landed, steps, c)``.

    RK4 steps of at most ``step_s`` (:func:`~.guided.guided_step_to_ground`), cut at every
    kink (t_f1, t_r1, t_d, t_f2), at a row of the wind profile and at touchdown, ending exactly
    on ``t_target``; the brakes ``(left, right)`` are held over the call. A reefed drop that
    reaches disreef t_r1 goes on with the times from its airspeed there
    (:func:`~.dynamics.disreef_constants`), as :func:`advance` does: the constants returned
    are those from then on (``c`` itself without a reefed stage).
    """
    steps = 0
    while not landed and t < t_target:
        if disreef_pending(c, t):
            c = disreef_constants(c, y[0])
        stage = step_stage(t, c)
        # the stage's end (the glide has none of its own: an infinite one)
        end = min(t_target, stage_end_s(stage, c, math.inf))
        reach = end - t <= step_s
        dt = end - t if reach else step_s
        y, taken, landed = guided_step_to_ground(stage, t, y, dt, c, g, left, right)
        whole = taken == dt and not landed
        t = end if reach and whole else t + taken
        steps += 1
    if disreef_pending(c, t) and not landed:  # on disreef itself: the times from there on
        c = disreef_constants(c, y[0])
    return t, y, landed, steps, c


def _rhs(stage, t, y, c, out):
    k = slopes(stage, t, y[0], y[1], y[2], c)
    out[0], out[1], out[2], out[3] = k[0], k[1], k[2], k[3]


def _event_after(y_old, y_new, c):
    """The event a step from ``y_old`` to ``y_new`` reaches: 0 touchdown, -1 none."""
    return 0 if reaches_ground(y_old[2], y_new[2], c.ground_altitude_m) else -1


def _event_value(y_old, y, event, c):
    """Where ``y`` lies from ``event``'s level: positive on the step's start side (above)."""
    return y[2] - c.ground_altitude_m


def dense_state(t_old, h, y_old, q, x, out):
    """State at fraction ``x`` of a step from its dense-output coefficients, into ``out``."""
    for i in range(y_old.shape[0]):
        out[i] = y_old[i] + h * x * (q[i, 0] + x * (q[i, 1] + x * (q[i, 2] + x * q[i, 3])))


def integrate_stage(stage, t0, t_end, y0, c, rtol, atol, max_steps):
    """Dormand-Prince 5(4) from ``t0`` to ``t_end`` within ``stage``, ended by an event.

    Returns ``(n, t_old, h, y_old, q, t_final, y_final, event)``: the n accepted steps
    (start time, length, start state, dense coefficients), the final state and the event that
    ended the integration (-1: none, it reached ``t_end``). The right-hand side is
    ``_rhs(stage, t, y, c, out)`` and the events ``_event_after`` (which event a step
    reaches, -1 for none) and ``_event_value`` (its sign changes at the event): as written,
    the opening's slopes of state ``(u, w, h, x)`` and touchdown, a step in which h crosses
    ``c.ground_altitude_m`` downwards ending the stage at the root of its dense output.
    :mod:`.compiled` compiles this same function again with the guided equations in their
    place (:data:`REBOUND`). ``n`` is -1 after ``max_steps`` steps, -2 for a step too small.
    """
    size = y0.shape[0]
    cap = 256
    t_olds = np.empty(cap)
    hs = np.empty(cap)
    y_olds = np.empty((cap, size))
    qs = np.empty((cap, size, 4))
    k = np.empty((7, size))
    y = y0.copy()
    y_new = np.empty(size)
    y_stage = np.empty(size)
    t = t0
    _rhs(stage, t, y, c, k[0])
    span = t_end - t0
    h_abs = min(1e-3, span)
    n = 0
    event = -1
    while t < t_end and event < 0:
        if n >= max_steps:
            return -1, t_olds, hs, y_olds, qs, t, y, event
        rejected = False
        while True:
            h = min(h_abs, t_end - t)
            for s in range(1, 6):
                for i in range(size):
                    acc = 0.0
                    for j in range(s):
                        acc += RK_A[s, j] * k[j, i]
                    y_stage[i] = y[i] + h * acc
                _rhs(stage, t + RK_C[s] * h, y_stage, c, k[s])
            for i in range(size):
                acc = 0.0
                for j in range(6):
                    acc += RK_B[j] * k[j, i]
                y_new[i] = y[i] + h * acc
            t_new = t + h if h < t_end - t else t_end
            _rhs(stage, t_new, y_new, c, k[6])
            norm = 0.0
            for i in range(size):
                err = 0.0
                for j in range(7):
                    err += RK_E[j] * k[j, i]
                scale = atol[i] + max(abs(y[i]), abs(y_new[i])) * rtol
                norm += (h * err / scale) ** 2
            norm = math.sqrt(norm / size)
            if norm < 1.0:
                factor = 10.0 if norm == 0.0 else min(10.0, 0.9 * norm**-0.2)
                if rejected:
                    factor = min(1.0, factor)
                h_abs = h * factor
                break
            h_abs = h * max(0.2, 0.9 * norm**-0.2)
            rejected = True
            if h_abs < 1e-14 * max(1.0, abs(t)):
                return -2, t_olds, hs, y_olds, qs, t, y, event
        if n == cap:
            cap *= 2
            t_olds = _grow1(t_olds, cap)
            hs = _grow1(hs, cap)
            y_olds = _grow2(y_olds, cap)
            qs = _grow3(qs, cap)
        t_olds[n] = t
        hs[n] = h
        for i in range(size):
            y_olds[n, i] = y[i]
            for m in range(4):
                acc = 0.0
                for j in range(7):
                    acc += k[j, i] * RK_P[j, m]
                qs[n, i, m] = acc
        event = _event_after(y, y_new, c)
        if event >= 0:  # the event's root on the dense output
            lo, hi = 0.0, 1.0
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if mid <= lo or mid >= hi:
                    break
                dense_state(t, h, y, qs[n], mid, y_stage)
                if _event_value(y, y_stage, event, c) > 0.0:
                    lo = mid
                else:
                    hi = mid
            dense_state(t, h, y, qs[n], hi, y_new)
            t_new = t + hi * h
        n += 1
        t = t_new
        for i in range(size):
            y[i] = y_new[i]
            k[0, i] = k[6, i]
    return n, t_olds, hs, y_olds, qs, t, y, event


def _grow1(a, cap):
    out = np.empty(cap)
    out[: a.shape[0]] = a
    return out


def _grow2(a, cap):
    out = np.empty((cap, a.shape[1]))
    out[: a.shape[0]] = a
    return out


def _grow3(a, cap):
    out = np.empty((cap, a.shape[1], a.shape[2]))
    out[: a.shape[0]] = a
    return out


def segment_states(t_olds, hs, y_olds, qs, t_start, t_end, times, out):
    """State at ``times`` of one stage into its first rows of ``out`` (the opening's 4 of >= 4).

    Times are clipped to the stage. The step that holds each time is found by walking
    forward from the previous one (times are sorted).
    """
    n = t_olds.shape[0]
    size = y_olds.shape[1]
    y = np.empty(size)
    j = 0
    for m in range(times.shape[0]):
        t = min(max(times[m], t_start), t_end)
        if m > 0 and t < times[m - 1]:
            j = 0  # unsorted times: search from the first step again
        while j + 1 < n and t_olds[j + 1] <= t:
            j += 1
        if n > 0:
            x = (t - t_olds[j]) / hs[j] if hs[j] > 0.0 else 0.0
            dense_state(t_olds[j], hs[j], y_olds[j], qs[j], x, y)
        for i in range(size):
            out[i, m] = y[i]


def segment_series(stage, t_olds, hs, y_olds, qs, t_start, t_end, times, c, out):
    """State, path acceleration and force at ``times`` of one stage into ``out`` (6, M).

    Rows of ``out``: u, w, h, x (:func:`segment_states`), dv/dt, F_k; times are clipped to
    the stage.
    """
    segment_states(t_olds, hs, y_olds, qs, t_start, t_end, times, out)
    for m in range(times.shape[0]):
        t = min(max(times[m], t_start), t_end)
        accel, force = state_force_n(stage, t, out[0, m], out[1, m], out[2, m], c)
        out[4, m] = accel
        out[5, m] = force


def segment_peak(stage, t_olds, hs, y_olds, qs, t_start, t_end, c, grid_points, xtol):
    """Largest opening force of one stage and its time: a grid, then a golden search."""
    times = np.linspace(t_start, t_end, grid_points)
    out = np.empty((6, grid_points))
    segment_series(stage, t_olds, hs, y_olds, qs, t_start, t_end, times, c, out)
    i = 0
    for m in range(1, grid_points):
        if out[5, m] > out[5, i]:
            i = m
    lo = times[max(i - 1, 0)]
    hi = times[min(i + 1, grid_points - 1)]
    one = np.empty(1)
    probe = np.empty((6, 1))
    ratio = 0.5 * (math.sqrt(5.0) - 1.0)
    a = hi - ratio * (hi - lo)
    b = lo + ratio * (hi - lo)
    one[0] = a
    segment_series(stage, t_olds, hs, y_olds, qs, t_start, t_end, one, c, probe)
    fa = probe[5, 0]
    one[0] = b
    segment_series(stage, t_olds, hs, y_olds, qs, t_start, t_end, one, c, probe)
    fb = probe[5, 0]
    while hi - lo > xtol:
        if fa >= fb:
            hi, b, fb = b, a, fa
            a = hi - ratio * (hi - lo)
            one[0] = a
            segment_series(stage, t_olds, hs, y_olds, qs, t_start, t_end, one, c, probe)
            fa = probe[5, 0]
        else:
            lo, a, fa = a, b, fb
            b = lo + ratio * (hi - lo)
            one[0] = b
            segment_series(stage, t_olds, hs, y_olds, qs, t_start, t_end, one, c, probe)
            fb = probe[5, 0]
    best_t, best_f = times[i], out[5, i]
    if fa > best_f:
        best_t, best_f = a, fa
    if fb > best_f:
        best_t, best_f = b, fb
    return best_t, best_f


#: The functions :mod:`.compiled` compiles, callees before callers; ``batch_peaks`` runs
#: its drops in parallel.
COMPILED = (
    'peak_error_bounds',
    'refine_peak',
    'grid_time',
    'stage_grid_power',
    'stage_span',
    'stage_peak',
    'riser_force_from_slopes',
    'hermite_value',
    'hermite_root',
    'stage_run_outputs',
    'drop_outputs',
    'advance',
    'snatch_line_peak',
    'batch_outputs',
    'guided_advance',
    '_rhs',
    '_event_after',
    '_event_value',
    'dense_state',
    '_grow1',
    '_grow2',
    '_grow3',
    'integrate_stage',
    'segment_states',
    'segment_series',
    'segment_peak',
)
PARALLEL = ('batch_outputs',)
#: Copies compiled from the same source with module constants frozen: name of the copy ->
#: (the functions copied, callees before callers, the last being the copy; the constants).
#: ``batch_peaks`` is ``batch_outputs`` following the peak alone: with the followers frozen
#: off numba removes them, which the study's peak-only runs measure (bench/bench_outputs.py).
SPECIALISED = {
    'batch_peaks': (
        ('stage_run_outputs', 'drop_outputs', 'batch_outputs'),
        {'FOLLOWS_RISER': False, 'FOLLOWS_GLIDE': False, 'FOLLOWS_LINE': False},
    ),
}


# ---------------------------------------------------------------------------------------
# The guided solver: :func:`integrate_stage` compiled again with the guided equations
# (:func:`~.guided.guided_slopes`) and their events in place of the opening's (REBOUND).


def guided_rhs(stage, t, y, p, out):
    """The slopes of ``y = (v, theta, psi, h, E, N, phi, s)`` into ``out``.

    ``p = (layer, c, g, left, right)``: the wind profile's layer, the drop's and the guided
    constants and the brakes, held over the integration (:func:`~.guided.guided_slopes`).
    """
    layer, c, g, left, right = p
    state = (y[0], y[1], y[2], y[3], y[4], y[5], y[6], y[7])
    k = guided_slopes(stage, layer, t, state, c, g, left, right)
    for i in range(8):
        out[i] = k[i]


def guided_event_after(y_old, y_new, p):
    """The event a step reaches first: 0 touchdown, ``k + 1`` profile row k, -1 none.

    Touchdown where h goes down to or through ``ground_altitude_m``; a row of the wind
    profile (two rows or more) where h crosses it strictly (:func:`~.guided.crossed_row`:
    a step that starts on a row does not end there again); of both, the one nearer the
    step's start altitude (a row on the ground: touchdown).
    """
    c, g = p[1], p[2]
    h0, h1 = y_old[3], y_new[3]
    event, gap = -1, math.inf
    if reaches_ground(h0, h1, c.ground_altitude_m):
        event, gap = 0, h0 - c.ground_altitude_m
    row = crossed_row(h0, h1, g)
    if row >= 0 and abs(h0 - g.profile_altitudes_m[row]) < gap:
        event = row + 1
    return event


def guided_event_value(y_old, y, event, p):
    """Altitude of ``y`` from ``event``'s level, positive on the side the step started on."""
    if event == 0:
        return y[3] - p[1].ground_altitude_m
    level = p[2].profile_altitudes_m[event - 1]
    return y[3] - level if y_old[3] > level else level - y[3]


COMPILED += ('guided_rhs', 'guided_event_after', 'guided_event_value')
#: Copies of a function compiled from its same source with some of the functions it calls
#: bound to others: name of the copy -> (the function copied, {name called: name bound}).
#: ``integrate_guided`` is :func:`integrate_stage` on the guided equations and events.
REBOUND = {
    'integrate_guided': (
        'integrate_stage',
        {
            '_rhs': 'guided_rhs',
            '_event_after': 'guided_event_after',
            '_event_value': 'guided_event_value',
        },
    ),
}
