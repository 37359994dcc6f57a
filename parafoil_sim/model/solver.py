"""One drop, solved accurately with scipy's ``solve_ivp``, stage by stage.

The inflation law has kinks at t_f1 and t_f2, so each stage is its own initial value problem:
no step of the integrator crosses a kink. The peak of the opening force is then located on
the dense output of the stage that holds it, to well below 0.1 % in force and 1 ms in time.
"""

from dataclasses import dataclass, field
import math

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from .atmosphere import G0_MPS2
from .dynamics import derivatives, DropConstants, opening_force_n, Stage
from .parameters import OpeningInputs

DEFAULT_GLIDE_DURATION_S = 10.0
DEFAULT_OUTPUT_STEP_S = 0.005
_RTOL = 1e-10
_ATOL = np.array([1e-9, 1e-11, 1e-8, 1e-8])
_PEAK_GRID_POINTS = 512


class SolverError(RuntimeError):
    """The integrator did not succeed; the message is the solver's own."""


@dataclass(frozen=True)
class Segment:
    """The solution over one stage: its time span and its dense output."""

    stage: Stage
    t_start_s: float
    t_end_s: float
    dense: object = field(repr=False)

    def state(self, t_s):
        """State rows ``(v, theta, h, x)`` at ``t_s`` (float or array) inside the segment."""
        return self.dense(np.clip(t_s, self.t_start_s, self.t_end_s))

    def force_n(self, t_s, constants: DropConstants):
        """Opening force at ``t_s`` (float or array) inside the segment, N."""
        v, theta, h, _ = self.state(t_s)
        accel = derivatives(self.stage, t_s, v, theta, h, constants)[0]
        return opening_force_n(accel, theta, constants.load_mass_kg)


@dataclass(frozen=True)
class DropResult:
    """Time series and summary figures of one drop."""

    inputs: OpeningInputs
    time_s: np.ndarray
    velocity_mps: np.ndarray
    path_angle_rad: np.ndarray
    altitude_m: np.ndarray
    downrange_m: np.ndarray
    acceleration_mps2: np.ndarray
    opening_force_n: np.ndarray
    stage: np.ndarray
    summary: dict
    segments: tuple = field(repr=False, default=())

    def state_at(self, t_s: float) -> np.ndarray:
        """Accurate state ``(v, theta, h, x)`` at any time of the window (dense output)."""
        return _segment_at(self.segments, t_s).state(t_s)

    def force_at(self, t_s: float) -> float:
        """Accurate opening force at any time of the window, N."""
        constants = DropConstants.from_inputs(self.inputs)
        return float(_segment_at(self.segments, t_s).force_n(t_s, constants))


def simulate_drop(
    inputs: OpeningInputs,
    glide_duration_s: float = DEFAULT_GLIDE_DURATION_S,
    output_step_s: float = DEFAULT_OUTPUT_STEP_S,
) -> DropResult:
    """Simulate one drop from line stretch to the end of the glide or touchdown.

    Parameters
    ----------
    inputs
        The validated model inputs.
    glide_duration_s
        Simulated time after full opening (t_f2) before the drop ends, s.
    output_step_s
        Spacing of the returned time series, s; t_f1, t_f2 and the peak are always in it.

    Raises
    ------
    SolverError
        If ``solve_ivp`` reports failure in any stage.
    """
    if not (math.isfinite(glide_duration_s) and glide_duration_s >= 0.0):
        raise ValueError(f'glide_duration_s = {glide_duration_s} must be finite and >= 0')
    if not (math.isfinite(output_step_s) and output_step_s > 0.0):
        raise ValueError(f'output_step_s = {output_step_s} must be finite and > 0')
    constants = DropConstants.from_inputs(inputs)
    segments = _integrate_stages(inputs, constants, glide_duration_s)
    peak_time, peak_force = _locate_peak(segments, constants)
    end = segments[-1].t_end_s
    grid = np.unique(
        np.concatenate(
            [
                np.arange(0.0, end, output_step_s),
                [s.t_start_s for s in segments],
                [min(inputs.t_f1_s, end), min(inputs.t_f2_s, end), peak_time, end],
            ]
        )
    )
    columns = _series(segments, constants, grid)
    summary = _summary(inputs, segments, peak_time, peak_force)
    return DropResult(inputs=inputs, summary=summary, segments=tuple(segments), **columns)


def _integrate_stages(inputs, constants, glide_duration_s) -> list:
    ends = (inputs.t_f1_s, inputs.t_f2_s, inputs.t_f2_s + glide_duration_s)
    y = np.array([inputs.deploy_speed_mps, inputs.deploy_angle_rad, inputs.deploy_altitude_m, 0.0])
    t = 0.0
    segments = []
    if y[2] <= 0.0 and math.sin(y[1]) > 0.0:  # deployed on the ground, heading down
        return [Segment(Stage.INITIAL_INFLATION, 0.0, 0.0, _ConstantDense(y))]

    def touchdown(t_s, state, *args):
        return state[2]

    touchdown.terminal = True
    touchdown.direction = -1
    for stage, t_end in zip(Stage, ends, strict=True):
        if t_end <= t:
            continue

        def rhs(t_s, state, stage=stage):
            return derivatives(stage, t_s, state[0], state[1], state[2], constants)

        sol = solve_ivp(
            rhs,
            (t, t_end),
            y,
            method='DOP853',
            rtol=_RTOL,
            atol=_ATOL,
            dense_output=True,
            events=touchdown,
        )
        if not sol.success:
            raise SolverError(f'solve_ivp failed in stage {stage.name.lower()}: {sol.message}')
        segments.append(Segment(stage, t, float(sol.t[-1]), sol.sol))
        t, y = float(sol.t[-1]), sol.y[:, -1]
        if sol.status == 1:  # touchdown
            break
    return segments


class _ConstantDense:
    """Dense output of a window of zero length."""

    def __init__(self, y):
        self._y = np.asarray(y, dtype=float)

    def __call__(self, t_s):
        return self._y if np.ndim(t_s) == 0 else np.repeat(self._y[:, None], len(t_s), axis=1)


def _locate_peak(segments, constants) -> tuple:
    best_t, best_f = 0.0, -np.inf
    for segment in segments:
        if segment.t_end_s <= segment.t_start_s:
            t_s, f_n = segment.t_start_s, float(segment.force_n(segment.t_start_s, constants))
        else:
            t_s, f_n = _segment_peak(segment, constants)
        if f_n > best_f:
            best_t, best_f = t_s, f_n
    return best_t, best_f


def _segment_peak(segment, constants) -> tuple:
    grid = np.linspace(segment.t_start_s, segment.t_end_s, _PEAK_GRID_POINTS)
    force = segment.force_n(grid, constants)
    i = int(np.argmax(force))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    result = minimize_scalar(
        lambda t_s: -float(segment.force_n(t_s, constants)),
        bounds=(lo, hi),
        method='bounded',
        options={'xatol': 1e-9 * max(1.0, segment.t_end_s)},
    )
    if result.success and -result.fun >= force[i]:
        return float(result.x), float(-result.fun)
    return float(grid[i]), float(force[i])


def _series(segments, constants, grid) -> dict:
    parts = {name: [] for name in ('state', 'accel', 'stage', 'time')}
    start = 0
    for k, segment in enumerate(segments):
        last = k == len(segments) - 1
        stop = len(grid) if last else int(np.searchsorted(grid, segment.t_end_s, side='left'))
        t_s = grid[start:stop]
        state = segment.state(t_s)
        accel = derivatives(segment.stage, t_s, state[0], state[1], state[2], constants)[0]
        parts['time'].append(t_s)
        parts['state'].append(state)
        parts['accel'].append(np.broadcast_to(accel, t_s.shape))
        parts['stage'].append(np.full(t_s.shape, int(segment.stage)))
        start = stop
    state = np.concatenate(parts['state'], axis=1)
    accel = np.concatenate(parts['accel'])
    return {
        'time_s': np.concatenate(parts['time']),
        'velocity_mps': state[0],
        'path_angle_rad': state[1],
        'altitude_m': state[2],
        'downrange_m': state[3],
        'acceleration_mps2': accel,
        'opening_force_n': opening_force_n(accel, state[1], constants.load_mass_kg),
        'stage': np.concatenate(parts['stage']),
    }


def _segment_at(segments, t_s: float) -> Segment:
    """The first segment that holds ``t_s`` (a kink time belongs to the earlier stage)."""
    for segment in segments:
        if t_s <= segment.t_end_s:
            return segment
    return segments[-1]


def _summary(inputs, segments, peak_time, peak_force) -> dict:
    peak_segment = _segment_at(segments, peak_time)
    at_peak = peak_segment.state(peak_time)
    end = segments[-1].t_end_s
    at_open = _segment_at(segments, inputs.t_f2_s).state(inputs.t_f2_s)
    at_open = at_open if inputs.t_f2_s <= end else None  # landed before full opening
    final = segments[-1].state(end)
    return {
        'peak_force_n': peak_force,
        'peak_time_s': peak_time,
        'peak_load_factor': peak_force / (inputs.load_mass_kg * G0_MPS2),
        'peak_stage': peak_segment.stage.name.lower(),
        't_f1_s': inputs.t_f1_s,
        't_f2_s': inputs.t_f2_s,
        'velocity_at_peak_mps': float(at_peak[0]),
        'altitude_loss_opening_m': (
            inputs.deploy_altitude_m - float(at_open[2]) if at_open is not None else None
        ),
        'path_angle_full_open_deg': (
            math.degrees(float(at_open[1])) if at_open is not None else None
        ),
        'final_time_s': end,
        'final_speed_mps': float(final[0]),
        'final_path_angle_deg': math.degrees(float(final[1])),
        'final_altitude_m': float(final[2]),
        'landed': bool(final[2] <= 1e-6),
    }
