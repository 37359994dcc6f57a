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
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional, Sequence

import numpy as np

from .atmosphere import density_kgpm3, G0_MPS2
from .dynamics import component_derivatives, DropConstants, force_from_direction_n, Stage
from .parameters import InputError, OpeningInputs, SPECS_BY_NAME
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
    y = np.empty((3, n))  # (u, w, h): downrange and downward speed, altitude
    y[0] = values['deploy_speed_mps'] * np.cos(theta)
    y[1] = values['deploy_speed_mps'] * np.sin(theta)
    y[2] = values['deploy_altitude_m']
    t_f1 = np.broadcast_to(t_f1, (n,))
    t_f2 = np.broadcast_to(t_f2, (n,))
    stages = [
        (Stage.INITIAL_INFLATION, np.zeros(n), t_f1, STEPS_INITIAL_INFLATION),
        (Stage.FILLING, t_f1, t_f2 - t_f1, STEPS_FILLING),
    ]
    best_t = np.zeros(n)
    # The sample at line stretch always counts, even for a drop deployed on the ground.
    accel = component_derivatives(Stage.INITIAL_INFLATION, 0.0, y[0], y[1], y[2], c)[3]
    best_f = force_from_direction_n(accel, np.cos(theta), np.sin(theta), c.load_mass_kg)
    best_f = np.array(np.broadcast_to(best_f, (n,)), dtype=float)
    landed = (y[2] <= 0.0) & (y[1] > 0.0)
    for stage, t0, duration, steps in stages:
        y, landed = _integrate_stage(stage, t0, duration, steps, y, c, landed, best_f, best_t)
    if glide_duration_s > 0.0:
        steps = _glide_steps(y, c, glide_duration_s)
        duration = np.full(n, glide_duration_s)
        _integrate_stage(Stage.FULLY_OPEN, t_f2, duration, steps, y, c, landed, best_f, best_t)
    return best_f, best_t


def _glide_steps(y: np.ndarray, c: DropConstants, glide_duration_s: float) -> int:
    v = np.maximum(np.hypot(y[0], y[1]), 1e-3)
    rate = (
        density_kgpm3(y[2]) * v * (c.drag_area_full_m2 + c.lift_area_full_m2) / c.total_mass_kg
        + 2.0 * G0_MPS2 / v
    )
    needed = glide_duration_s * float(np.max(rate)) / GLIDE_RATE_STEP_PRODUCT
    return int(min(max(MIN_STEPS_GLIDE, math.ceil(needed)), 200_000))


def _integrate_stage(stage, t0, duration, steps, y, c, landed, best_f, best_t):
    """RK4 over one stage on each drop's own grid; updates the running peak in place."""
    dt = duration / steps
    force = np.empty((steps + 1, y.shape[1]))
    for i in range(steps + 1):
        t = t0 + i * dt
        k1, accel = _rates(stage, t, y, c)
        force[i] = np.where(landed, -np.inf, _force(accel, y, c))
        if i == steps:
            break
        y_next = _rk4_step(stage, t, y, dt, c, k1)
        touching = ~landed & (y_next[2] <= 0.0)
        if touching.any():
            _touchdown_peak(stage, t, dt, y, y_next, touching, c, best_f, best_t)
        landed = landed | touching
        y = np.where(landed, y, y_next)
    _refine_peak(force, t0, dt, best_f, best_t)
    return y, landed


def _rates(stage, t, y, c):
    *rates, accel = component_derivatives(stage, t, y[0], y[1], y[2], c)
    return np.array(rates), accel


def _force(accel, y, c):
    inverse_speed = 1.0 / np.sqrt(y[0] * y[0] + y[1] * y[1])
    return force_from_direction_n(
        accel, y[0] * inverse_speed, y[1] * inverse_speed, c.load_mass_kg
    )


def _rk4_step(stage, t, y, dt, c, k1):
    k2 = _rates(stage, t + 0.5 * dt, y + 0.5 * dt * k1, c)[0]
    k3 = _rates(stage, t + 0.5 * dt, y + 0.5 * dt * k2, c)[0]
    k4 = _rates(stage, t + dt, y + dt * k3, c)[0]
    return y + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)


def _touchdown_peak(stage, t, dt, y, y_next, touching, c, best_f, best_t) -> None:
    """Count the force at touchdown (h = 0), which ends the window as in the solver."""
    idx = np.nonzero(touching)[0]
    sub = DropConstants(
        **{
            name: (np.broadcast_to(value, touching.shape)[idx] if np.ndim(value) else value)
            for name, value in vars(c).items()
        }
    )
    t_sub = np.broadcast_to(t, touching.shape)[idx]
    dt_sub = np.broadcast_to(dt, touching.shape)[idx]
    y_sub = y[:, idx]
    dt_sub = dt_sub * y_sub[2] / (y_sub[2] - y_next[2, idx])  # linear in h within the step
    y_land = _rk4_step(stage, t_sub, y_sub, dt_sub, sub, _rates(stage, t_sub, y_sub, sub)[0])
    y_land[2] = 0.0
    force = _force(_rates(stage, t_sub + dt_sub, y_land, sub)[1], y_land, sub)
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
