"""Many drops at once: the peak opening force of an N x D array of inputs, vectorised.

The SALib model contract: ``peak_forces(X)`` takes an ``(N, D)`` array whose columns are
model inputs (by default the five of the paper's Table 4: load mass, canopy area, speed,
altitude and angle) and returns N peak forces and N peak times. Inputs that are not columns
are held at ``base``.

Each drop is integrated with classical Runge-Kutta on its own grid, stage by stage in the
stage's normalised time, so that every drop has its kinks t_f1 and t_f2 exactly on grid
points and no step crosses one. The peak is the largest grid value refined by a parabola
through its neighbours. Step counts are fixed per stage, not tuned per input: the tests check
the result against the adaptive single-drop solver to 0.1 %.

For speed (the Sobol study evaluates tens of thousands of drops) the RK4 of a chunk runs in
preallocated buffers with in-place numpy operations, evaluates the inflation law
(:func:`aero_areas_m2`) once per stage time for all drops, and below the tropopause (proved
per chunk by an energy bound) takes the troposphere density through log1p and exp. The
arithmetic is that of :func:`component_derivatives`; the peaks agree with a straightforward
version built on it to about 1e-15.
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional, Sequence

import numpy as np

from .atmosphere import (
    density_kgpm3,
    G0_MPS2,
    RHO0_KGPM3,
    TROPOPAUSE_M,
    TROPOSPHERE_DENSITY_EXPONENT,
    TROPOSPHERE_TOP_M,
)
from .dynamics import aero_areas_m2, DropConstants, Stage
from .parameters import check_wing_loading, InputError, OpeningInputs, SPECS_BY_NAME
from .solver import DEFAULT_GLIDE_DURATION_S

#: The columns of the paper's Sobol study (its Table 4), in its order.
PAPER_STUDY_INPUTS: tuple[str, ...] = (
    'load_mass_kg',
    'canopy_area_m2',
    'deploy_speed_mps',
    'deploy_altitude_m',
    'deploy_angle_deg',
)

STEPS_INITIAL_INFLATION = 80
STEPS_FILLING = 30
MIN_STEPS_GLIDE = 100
#: Glide steps are set per chunk so that the fastest rate times the step stays below this.
GLIDE_RATE_STEP_PRODUCT = 0.5
#: During the opening, more steps than the fixed counts only where RK4 would be unstable.
STABLE_RATE_STEP_PRODUCT = 2.0
DEFAULT_CHUNK_SIZE = 4096


@dataclass(frozen=True)
class BatchPeaks:
    """Peak opening force (N) and its time (s), one element per drop."""

    peak_force_n: np.ndarray
    peak_time_s: np.ndarray


def validate_columns(samples: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """Return ``samples`` as a float (N, D) array, or raise :class:`InputError`.

    The message names the input, the first offending row and its value.
    """
    x = np.asarray(samples, dtype=float)
    if x.ndim != 2 or x.shape[1] != len(names):
        raise InputError(f'samples must be an N x {len(names)} array, got shape {x.shape}')
    for j, name in enumerate(names):
        if name not in SPECS_BY_NAME:
            raise InputError(f'unknown model input {name!r}')
        spec = SPECS_BY_NAME[name]
        col = x[:, j]
        bad = ~np.isfinite(col)
        if spec.lower is not None:
            bad |= (col <= spec.lower) if spec.lower_open else (col < spec.lower)
        if spec.upper is not None:
            bad |= (col >= spec.upper) if spec.upper_open else (col > spec.upper)
        if bad.any():
            row = int(np.argmax(bad))
            try:
                spec.check(col[row])
            except InputError as error:
                raise InputError(f'row {row}: {error}') from None
    return x


def peak_forces(
    samples: np.ndarray,
    names: Sequence[str] = PAPER_STUDY_INPUTS,
    base: Optional[OpeningInputs] = None,
    glide_duration_s: float = DEFAULT_GLIDE_DURATION_S,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    progress: Optional[Callable[[int], None]] = None,
) -> BatchPeaks:
    """Peak opening force and peak time of every row of ``samples``.

    Parameters
    ----------
    samples
        ``(N, D)`` array; column j is the model input ``names[j]`` in its own unit.
    names
        The model inputs of the columns.
    base
        Values of the inputs that are not columns (default: the validation case).
    glide_duration_s
        Simulated time after full opening, s, as in :func:`simulate_drop`.
    chunk_size
        Drops integrated together; bounds the memory to a few MB per chunk.
    progress
        Called with the number of drops finished after each chunk.
    """
    x = validate_columns(samples, names)
    base = OpeningInputs() if base is None else base
    if len(set(names)) != len(names):
        raise InputError(f'an input appears twice among the columns {list(names)}')
    column = {name: x[:, j] for j, name in enumerate(names)}
    mass = column.get('load_mass_kg', base.load_mass_kg)
    check_wing_loading(
        mass + column.get('parafoil_mass_kg', base.parafoil_mass_kg),
        column.get('canopy_area_m2', base.canopy_area_m2),
    )
    force = np.empty(len(x))
    time = np.empty(len(x))
    for start in range(0, len(x), max(int(chunk_size), 1)):
        stop = min(start + int(chunk_size), len(x))
        values = base.as_dict()
        values.update({name: x[start:stop, j] for j, name in enumerate(names)})
        force[start:stop], time[start:stop] = _chunk_peaks(values, glide_duration_s)
        if progress is not None:
            progress(stop - start)
    return BatchPeaks(peak_force_n=force, peak_time_s=time)


def _constants(values: dict) -> tuple:
    area = np.asarray(values['canopy_area_m2'], dtype=float)
    speed = np.asarray(values['deploy_speed_mps'], dtype=float)
    diameter = np.sqrt(4.0 * area / math.pi)
    t_f1 = values['lambda_initial'] * diameter / speed
    t_f2 = t_f1 + values['lambda_filling'] * diameter / speed
    constants = DropConstants(
        load_mass_kg=values['load_mass_kg'],
        total_mass_kg=values['load_mass_kg'] + values['parafoil_mass_kg'],
        drag_area_initial_m2=values['drag_area_initial_ratio'] * area,
        drag_area_spread_m2=values['drag_area_spread_ratio'] * area,
        drag_area_full_m2=values['drag_area_full_ratio'] * area,
        lift_area_full_m2=values['lift_area_full_ratio'] * area,
        inflation_exponent=values['inflation_exponent'],
        t_f1_s=t_f1,
        t_f2_s=t_f2,
    )
    return constants, t_f1, t_f2


def _chunk_peaks(values: dict, glide_duration_s: float) -> tuple:
    n = max(np.size(v) for v in values.values())
    c, t_f1, t_f2 = _constants(values)
    theta = np.radians(values['deploy_angle_deg'])
    speed = np.broadcast_to(np.asarray(values['deploy_speed_mps'], dtype=float), (n,))
    altitude = np.broadcast_to(np.asarray(values['deploy_altitude_m'], dtype=float), (n,))
    y = np.empty((3, n))  # (u, w, h): downrange and downward speed, altitude
    y[0] = speed * np.cos(theta)
    y[1] = speed * np.sin(theta)
    y[2] = altitude
    t_f1 = np.broadcast_to(t_f1, (n,))
    t_f2 = np.broadcast_to(t_f2, (n,))
    # Energy bound: drag only removes energy and lift does no work, so no drop climbs above
    # h_k + v_k^2 / (2 g). Below the tropopause the density is one power of the altitude.
    ceiling_m = float(np.max(altitude + speed * speed / (2.0 * G0_MPS2)))
    kernel = _Kernel(n, c, troposphere=ceiling_m + 1.0 < TROPOPAUSE_M)
    best_t = np.zeros(n)
    # The sample at line stretch always counts, even for a drop deployed on the ground.
    best_f = kernel.force_at(Stage.INITIAL_INFLATION, np.zeros(n), y, out=np.empty(n))
    landed = (y[2] <= 0.0) & (y[1] > 0.0)
    largest_drag_m2 = np.maximum(c.drag_area_initial_m2, c.drag_area_spread_m2)
    stages = [
        (Stage.INITIAL_INFLATION, np.zeros(n), t_f1, STEPS_INITIAL_INFLATION, largest_drag_m2),
        (Stage.FILLING, t_f1, t_f2 - t_f1, STEPS_FILLING, None),
    ]
    for stage, t0, duration, steps, drag_m2 in stages:
        # The fixed count, or more where a drop is so stiff (a light load under a large
        # canopy, a long stage) that classical RK4 would diverge: its stability limit is a
        # rate times step of 2.8 on the real axis, kept below STABLE_RATE_STEP_PRODUCT.
        steps = max(steps, _glide_steps(y, c, duration, drag_m2, 0, STABLE_RATE_STEP_PRODUCT))
        landed = kernel.integrate_stage(stage, t0, duration, steps, y, landed, best_f, best_t)
    if glide_duration_s > 0.0:
        steps = _glide_steps(y, c, glide_duration_s)
        duration = np.full(n, glide_duration_s)
        kernel.integrate_stage(Stage.FULLY_OPEN, t_f2, duration, steps, y, landed, best_f, best_t)
    return best_f, best_t


def _glide_steps(
    y, c, duration_s, drag_m2=None, least=MIN_STEPS_GLIDE, product=GLIDE_RATE_STEP_PRODUCT
) -> int:
    # Steps over ``duration_s`` (s, per drop or one) so that the fastest rate of any drop
    # times the step stays below ``product``; areas of the full canopy by default.
    drag_m2 = c.drag_area_full_m2 if drag_m2 is None else drag_m2
    v = np.maximum(np.hypot(y[0], y[1]), 1e-3)
    rate = (
        density_kgpm3(y[2]) * v * (drag_m2 + c.lift_area_full_m2) / c.total_mass_kg
        + 2.0 * G0_MPS2 / v
    )
    needed = float(np.nanmax(rate * duration_s)) / product
    return int(min(max(least, math.ceil(needed)), 200_000))


def troposphere_density_kgpm3(altitude_m: np.ndarray, out: np.ndarray) -> np.ndarray:
    """The troposphere law of :func:`density_kgpm3` (h < 11 km) written into ``out``."""
    return np.multiply(_troposphere_density_ratio(altitude_m, out), RHO0_KGPM3, out=out)


def _troposphere_density_ratio(altitude_m: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Density ratio (1 - h / h_top)^e below 11 km, as exp(e log1p(-h / h_top)), into ``out``.

    The same power as :func:`density_kgpm3`, evaluated through numpy's vectorised log1p and
    exp, which are faster than its general power (agreement to a few ulp, see the tests).
    """
    np.multiply(altitude_m, -1.0 / TROPOSPHERE_TOP_M, out=out)
    np.log1p(out, out=out)
    out *= TROPOSPHERE_DENSITY_EXPONENT
    return np.exp(out, out=out)


class _Kernel:
    """Classical RK4 of the component equations for one chunk, in preallocated buffers.

    The equations of :func:`component_derivatives`, evaluated without temporaries: every
    array operation writes into a buffer of the chunk, and the state and the four stage slopes
    are ``(3, n)`` arrays ``(u, w, h)``. The inflation law is :func:`aero_areas_m2` of the
    dynamics module, called once per stage time with every drop's own time.
    """

    def __init__(self, n: int, c: DropConstants, troposphere: bool):
        self.n = n
        self.c = c
        self.troposphere = troposphere
        # -q / (M v) = -rho v / (2 M) = (rho / rho_0) v * (-rho_0 / (2 M)); the sign saves
        # a negation per slope.
        self.q_coefficient = -0.5 * RHO0_KGPM3 / np.asarray(c.total_mass_kg, dtype=float)
        self.k = np.empty((4, 3, n))
        self.stage_y = np.empty((3, n))
        self.speed = np.empty(n)
        self.neg_q_over_mv = np.empty(n)
        self.tmp = np.empty(n)

    def areas(self, stage: Stage, t_s) -> tuple:
        """Drag and lift areas (m^2) at times ``t_s`` (s, one per drop) within ``stage``."""
        return aero_areas_m2(stage, t_s, self.c)

    def slope(self, y: np.ndarray, drag, lift, k: np.ndarray) -> None:
        """``k = (du/dt, dw/dt, dh/dt)`` at ``y``; leaves v and -q / (M v) in buffers."""
        u, w, h = y
        v, nq, tmp = self.speed, self.neg_q_over_mv, self.tmp
        np.multiply(u, u, out=v)
        np.multiply(w, w, out=tmp)
        v += tmp
        np.sqrt(v, out=v)
        if self.troposphere:
            _troposphere_density_ratio(h, out=nq)
        else:
            np.multiply(density_kgpm3(h), 1.0 / RHO0_KGPM3, out=nq)
        nq *= v
        nq *= self.q_coefficient  # -q / (M v) = -rho v / (2 M)
        du, dw, dh = k
        # du/dt = q ((CA)_L w - (CA)_D u) / (M v) = -q/(M v) ((CA)_D u - (CA)_L w)
        np.multiply(u, drag, out=du)
        # dw/dt = g - q ((CA)_D w + (CA)_L u) / (M v) = g + -q/(M v) ((CA)_D w + (CA)_L u)
        np.multiply(w, drag, out=dw)
        if not (isinstance(lift, float) and lift == 0.0):
            np.multiply(w, lift, out=tmp)
            du -= tmp
            np.multiply(u, lift, out=tmp)
            dw += tmp
        du *= nq
        dw *= nq
        dw += G0_MPS2
        np.negative(w, out=dh)

    def opening_force(self, y: np.ndarray, drag, out: np.ndarray) -> np.ndarray:
        """Eq. 2 at ``y`` into ``out``, from the buffers :meth:`slope` left there, N."""
        u, w, _ = y
        v, nq, tmp, f = self.speed, self.neg_q_over_mv, self.tmp, out
        # a = dv/dt = g sin(theta) - (q / (M v)) v (CA)_D, sin(theta) = w / v, cos = u / v
        np.divide(w, v, out=tmp)
        tmp *= G0_MPS2
        np.multiply(nq, v, out=f)
        f *= drag
        f += tmp  # a
        f /= v  # a / v
        np.multiply(f, u, out=tmp)  # a cos(theta)
        f *= w  # a sin(theta)
        np.subtract(G0_MPS2, f, out=f)
        f *= f
        tmp *= tmp
        f += tmp
        np.sqrt(f, out=f)
        f *= self.c.load_mass_kg
        return f

    def force_at(self, stage: Stage, t_s, y: np.ndarray, out: np.ndarray) -> np.ndarray:
        """Opening force (N) at times ``t_s`` and states ``y`` within ``stage``, into ``out``."""
        areas = self.areas(stage, t_s)
        self.slope(y, *areas, self.k[0])
        return self.opening_force(y, areas[0], out=out)

    def step(self, stage, t, dt, y, start_areas, out, mid_areas=None, end_areas=None):
        """One RK4 step of ``dt`` from ``(t, y)`` into ``out``; ``k[0]`` holds the slope at y.

        Areas at ``t``, ``t + dt / 2`` and ``t + dt`` are those given, or evaluated here.
        """
        k1, k2, k3, k4 = self.k
        ys = self.stage_y
        half_dt = 0.5 * dt
        if mid_areas is None:
            mid_areas = self.areas(stage, t + half_dt)
        if end_areas is None:
            end_areas = self.areas(stage, t + dt)
        np.multiply(k1, half_dt, out=ys)
        ys += y
        self.slope(ys, *mid_areas, k2)
        np.multiply(k2, half_dt, out=ys)
        ys += y
        self.slope(ys, *mid_areas, k3)
        np.multiply(k3, dt, out=ys)
        ys += y
        self.slope(ys, *end_areas, k4)
        # y_next = y + dt / 6 (k1 + 2 k2 + 2 k3 + k4), accumulated in k2
        k2 += k3
        k2 *= 2.0
        k2 += k1
        k2 += k4
        k2 *= dt / 6.0
        np.add(y, k2, out=out)

    def integrate_stage(self, stage, t0, duration, steps, y, landed, best_f, best_t):
        """RK4 over one stage on each drop's grid, ``y`` in place; updates the running peak.

        Returns the updated ``landed`` mask. A drop that touches down within a step has the
        force at touchdown counted (as the solver's window ends there); it keeps its last
        state and its later samples count as -inf.
        """
        dt = duration / steps
        half_dt = 0.5 * dt
        forces = np.empty((steps + 1, self.n))
        y_next = np.empty_like(y)
        any_landed = bool(landed.any())
        t = t0 + 0.0 * dt
        start_areas = self.areas(stage, t)
        for i in range(steps + 1):
            self.slope(y, *start_areas, self.k[0])
            f = self.opening_force(y, start_areas[0], out=forces[i])
            if any_landed:
                f[landed] = -np.inf
            if i == steps:
                break
            # Each drop's own stage times; the inflation law is evaluated once per time.
            t_end = t0 + (i + 1) * dt
            mid_areas = self.areas(stage, t + half_dt)
            end_areas = self.areas(stage, t_end)
            self.step(stage, t, dt, y, start_areas, y_next, mid_areas, end_areas)
            touching = y_next[2] <= 0.0
            if touching.any():
                touching &= ~landed
                if touching.any():
                    self._touchdown_peak(stage, t, dt, y, y_next, touching, best_f, best_t)
                    landed = landed | touching
                    any_landed = True
            if any_landed:
                np.copyto(y, y_next, where=~landed)  # a landed drop keeps its last state
            else:
                y[...] = y_next
            t, start_areas = t_end, end_areas
        _refine_peak(forces, t0, dt, best_f, best_t)
        return landed

    def _touchdown_peak(self, stage, t, dt, y, y_next, touching, best_f, best_t) -> None:
        """Count the force at touchdown (h = 0), which ends the window as in the solver.

        The step to the ground is the fraction of the step that is linear in h, taken again
        by RK4 from the start of the step for the drops that touch down.
        """
        idx = np.nonzero(touching)[0]
        sub_c = DropConstants(
            **{
                name: (np.broadcast_to(value, touching.shape)[idx] if np.ndim(value) else value)
                for name, value in vars(self.c).items()
            }
        )
        sub = _Kernel(len(idx), sub_c, self.troposphere)
        t_sub = np.broadcast_to(t, touching.shape)[idx]
        y_sub = y[:, idx]
        dt_sub = np.broadcast_to(dt, touching.shape)[idx]
        dt_sub = dt_sub * y_sub[2] / (y_sub[2] - y_next[2, idx])
        start_areas = sub.areas(stage, t_sub)
        sub.slope(y_sub, *start_areas, sub.k[0])
        y_land = np.empty_like(y_sub)
        sub.step(stage, t_sub, dt_sub, y_sub, start_areas, y_land)
        y_land[2] = 0.0
        force = sub.force_at(stage, t_sub + dt_sub, y_land, out=np.empty(len(idx)))
        better = force > best_f[idx]
        best_f[idx[better]] = force[better]
        best_t[idx[better]] = (t_sub + dt_sub)[better]


def _refine_peak(force, t0, dt, best_f, best_t) -> None:
    """Largest grid value of each drop, refined by the parabola through three grid points.

    The parabola is centred on the largest sample, or next to it when that sample is the
    first or last of the stage (a peak against a kink), and its vertex is used only where it
    lies among the three points and above the largest sample.
    """
    steps = force.shape[0] - 1
    cols = np.arange(force.shape[1])
    i = np.argmax(force, axis=0)
    f_max = force[i, cols]
    j = np.clip(i, 1, max(steps - 1, 1))
    fm, f0, fp = (force[np.clip(j + d, 0, steps), cols] for d in (-1, 0, 1))
    with np.errstate(divide='ignore', invalid='ignore', over='ignore'):
        curvature = fm - 2.0 * f0 + fp  # NaN where a landed drop left -inf samples
        offset = 0.5 * (fm - fp) / curvature
        vertex = f0 - 0.25 * (fm - fp) * offset
    ok = (steps >= 2) & np.isfinite(vertex) & (curvature < 0.0) & (np.abs(offset) <= 1.0)
    ok &= vertex >= f_max
    peak = np.where(ok, vertex, f_max)
    when = t0 + np.where(ok, j + offset, i) * dt
    better = peak > best_f
    best_f[better] = peak[better]
    best_t[better] = when[better]
