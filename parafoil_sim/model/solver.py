"""One drop, solved accurately, stage by stage, with the peak resolved.

The inflation law has kinks at t_f1 and t_f2 (and, with a reefed stage, at t_r1 and t_d), so
each stage is its own initial value problem: no step crosses a kink. A reefed drop stops at
disreef t_r1 and goes on with t_d and t_f2 from the speed there
(:func:`.dynamics.disreef_constants`); each segment keeps the constants it was solved with.
Each stage is integrated by adaptive Dormand-Prince 5(4)
(:func:`.kernels.integrate_stage`, tolerance 1e-10) on the one definition of the equations,
compiled; touchdown ends the window at the root of h on the dense output. The peak of the
opening force is located on the dense output of the stage that holds it (a 512-point grid,
then a golden-section search to 1e-9 s), well below 0.1 % in force and 1 ms in time.
"""

from dataclasses import asdict, dataclass, field
import functools
import math
from typing import Optional

import numpy as np

from . import compiled
from .atmosphere import G0_MPS2
from .dynamics import DropConstants, initial_state, Stage
from .parameters import DEFAULT_GLIDE_DURATION_S, OpeningInputs

__all__ = [
    'DEFAULT_GLIDE_DURATION_S',
    'DEFAULT_OUTPUT_STEP_S',
    'DropResult',
    'DropSummary',
    'Segment',
    'SolverError',
    'simulate_drop',
]

DEFAULT_OUTPUT_STEP_S = 0.005
_RTOL = 1e-10
_ATOL = np.array([1e-9, 1e-9, 1e-8, 1e-8])  # u, w (m/s), h, x (m)
_MAX_STEPS = 2_000_000
_PEAK_GRID_POINTS = 512


class SolverError(RuntimeError):
    """The integrator did not succeed."""


@dataclass(frozen=True)
class DropSummary:
    """The summary figures of one drop.

    ``altitude_loss_opening_m`` and ``path_angle_full_open_deg`` are None for a drop that
    landed before full opening (t_f2). ``t_f2_s`` is the flight's (with a reefed stage, timed
    by the speed at disreef; None for a reefed drop that landed before disreef).
    :meth:`as_dict` gives the JSON/CSV keys.
    """

    peak_force_n: float
    peak_time_s: float
    peak_load_factor: float
    peak_stage: Stage
    t_f1_s: float
    t_f2_s: Optional[float]
    velocity_at_peak_mps: float
    altitude_loss_opening_m: Optional[float]
    path_angle_full_open_deg: Optional[float]
    final_time_s: float
    final_speed_mps: float
    final_path_angle_deg: float
    final_altitude_m: float
    landed: bool

    def as_dict(self) -> dict:
        """The figures as a plain mapping, ``peak_stage`` as its name (``initial_inflation``)."""
        values = asdict(self)
        values['peak_stage'] = self.peak_stage.name.lower()
        return values


@dataclass(frozen=True)
class Segment:
    """The solution over one stage: its time span and its dense output (Dormand-Prince)."""

    stage: Stage
    t_start_s: float
    t_end_s: float
    step_start_s: np.ndarray = field(repr=False)
    step_s: np.ndarray = field(repr=False)
    step_state: np.ndarray = field(repr=False)
    step_dense: np.ndarray = field(repr=False)

    def evaluate(self, t_s, constants: Optional[DropConstants] = None) -> np.ndarray:
        """Rows ``(u, w, h, x, dv/dt, F_k)`` at the times ``t_s`` (clipped to the segment).

        ``constants``: default (and normally) those the segment was solved with.
        """
        constants = self._constants if constants is None else constants
        times = np.atleast_1d(np.asarray(t_s, dtype=float))
        out = np.empty((6, len(times)))
        self.engine.segment_series(int(self.stage), *self.dense_output, times, constants, out)
        return out

    @property
    def dense_output(self) -> tuple:
        """Step starts, lengths, states, coefficients and the span, in the kernels' order."""
        return (self.step_start_s, self.step_s, self.step_state, self.step_dense, self.t_start_s,
                self.t_end_s)  # fmt: skip

    def states(self, t_s) -> np.ndarray:
        """Rows ``(u, w, h, x)`` at the times ``t_s`` (clipped to the segment), no forces."""
        times = np.atleast_1d(np.asarray(t_s, dtype=float))
        out = np.empty((4, len(times)))
        self.engine.segment_states(*self.dense_output, times, out)
        return out

    def state(self, t_s):
        """State rows ``(v, theta, h, x)`` at ``t_s`` (float or array) inside the segment."""
        u, w, h, x = self.states(t_s)
        state = np.array([np.hypot(u, w), np.arctan2(w, u), h, x])
        return state[:, 0] if np.ndim(t_s) == 0 else state

    def force_n(self, t_s, constants: Optional[DropConstants] = None):
        """Opening force at ``t_s`` (float or array) inside the segment, N."""
        force = self.evaluate(t_s, constants)[5]
        return float(force[0]) if np.ndim(t_s) == 0 else force

    _constants: DropConstants = field(default=None, repr=False)

    @property
    def constants(self) -> DropConstants:
        """The constants the segment was solved with (from disreef on: its t_d and t_f2)."""
        return self._constants

    #: The implementation that made the segment, which also evaluates it.
    engine: Optional[compiled.Engine] = field(default=None, repr=False, compare=False)


class _Column:
    """A column of a drop's time series: evaluated on the dense output when first read.

    The columns are read together (:meth:`DropResult.columns`, once a result), so a caller
    that reads only the summary (``simulate_opening --json``) never evaluates them.
    """

    def __set_name__(self, owner, name: str) -> None:
        self.name = name

    def __get__(self, result: Optional['DropResult'], owner=None) -> np.ndarray:
        return self if result is None else result.columns[self.name]


@dataclass(frozen=True)
class DropResult:
    """Time series and summary figures of one drop.

    ``time_s`` is the series' grid; the columns on it (``velocity_mps``, ``path_angle_rad``,
    ``altitude_m``, ``downrange_m``, ``acceleration_mps2``, ``opening_force_n``, ``stage``)
    are evaluated on the segments' dense output when first read.
    """

    inputs: OpeningInputs
    time_s: np.ndarray
    summary: DropSummary
    segments: tuple = field(repr=False, default=())
    #: ``(t, F)`` of the largest opening force of each segment, in their order.
    segment_peaks: tuple = field(repr=False, default=())

    velocity_mps = _Column()
    path_angle_rad = _Column()
    altitude_m = _Column()
    downrange_m = _Column()
    acceleration_mps2 = _Column()
    opening_force_n = _Column()
    stage = _Column()

    @functools.cached_property
    def columns(self) -> dict[str, np.ndarray]:
        """The time series on ``time_s``, by column name (evaluated once)."""
        return _series(self.segments, self.time_s)

    def state_at(self, t_s: float) -> np.ndarray:
        """Accurate state ``(v, theta, h, x)`` at any time of the window (dense output)."""
        return _segment_at(self.segments, t_s).state(t_s)

    def force_at(self, t_s: float) -> float:
        """Accurate opening force at any time of the window, N."""
        return float(_segment_at(self.segments, t_s).force_n(t_s))


def simulate_drop(
    inputs: OpeningInputs,
    glide_duration_s: float = DEFAULT_GLIDE_DURATION_S,
    output_step_s: float = DEFAULT_OUTPUT_STEP_S,
    engine: Optional[compiled.Engine] = None,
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
    engine
        The implementation that runs: default the compiled one (:func:`.compiled.engine`),
        :func:`.compiled.plain_python` for the uncompiled definition.

    Raises
    ------
    SolverError
        If the integrator fails in any stage.
    """
    if not (math.isfinite(glide_duration_s) and glide_duration_s >= 0.0):
        raise ValueError(f'glide_duration_s = {glide_duration_s} must be finite and >= 0')
    if not (math.isfinite(output_step_s) and output_step_s > 0.0):
        raise ValueError(f'output_step_s = {output_step_s} must be finite and > 0')
    engine = compiled.engine() if engine is None else engine
    constants = DropConstants.from_inputs(inputs)
    segments = _integrate_stages(inputs, constants, glide_duration_s, engine)
    peaks = _segment_peaks(segments, engine)
    peak_time, peak_force = _largest(peaks)
    end = segments[-1].t_end_s
    flown = segments[-1].constants  # with a reefed stage, t_f2 from the speed at disreef
    grid = np.unique(
        np.concatenate(
            [
                np.arange(0.0, end, output_step_s),
                [s.t_start_s for s in segments],
                [min(flown.t_f1_s, end), min(flown.t_f2_s, end), peak_time, end],
            ]
        )
    )
    summary = _summary(inputs, flown, segments, peak_time, peak_force)
    return DropResult(
        inputs=inputs, time_s=grid, summary=summary, segments=tuple(segments), segment_peaks=peaks
    )


def _integrate_stages(inputs, constants, glide_duration_s, engine) -> list:
    y = np.array(initial_state(inputs.row()))
    t = 0.0
    segments = []
    if engine.deployed_on_ground(y[2], y[1], constants):
        return [_segment(Stage.INITIAL_INFLATION, 0.0, 0.0, y, constants, engine)]
    for stage in Stage:  # in flight order; without a reefed stage its two last no time
        if engine.disreef_pending(constants, t):  # at t_r1: the times from the speed there
            constants = engine.disreef_constants(constants, math.hypot(y[0], y[1]))
        t_end = engine.stage_end_s(int(stage), constants, glide_duration_s)
        if t_end <= t:
            continue
        segment, y, event = integrate_piece(stage, t, t_end, y, constants, engine)
        segments.append(segment)
        t = segment.t_end_s
        if event >= 0:  # touchdown
            break
    return segments


def integrate_piece(
    stage: int,
    t_s: float,
    t_end_s: float,
    y: np.ndarray,
    constants: DropConstants,
    engine: compiled.Engine,
) -> tuple[Segment, np.ndarray, int]:
    """One stage from ``t_s`` to ``t_end_s`` (or touchdown): ``(segment, y_final, event)``.

    Dormand-Prince 5(4) at the solver's tolerance (:func:`.kernels.integrate_stage`) on
    ``engine``; ``y`` is the state ``(u, w, h, x)`` at ``t_s``; ``event`` 0 at touchdown, -1
    at ``t_end_s``.

    Raises
    ------
    SolverError
        If the integrator fails (too many steps, or a step too small).
    """
    n, t_old, h, y_old, q, t_final, y_final, event = engine.integrate_stage(
        int(stage), t_s, t_end_s, y, constants, _RTOL, _ATOL, _MAX_STEPS
    )
    if n < 0:
        reason = 'too many steps' if n == -1 else 'step size too small'
        name = Stage(stage).name.lower()
        raise SolverError(f'integration failed in stage {name}: {reason}')
    segment = Segment(
        Stage(stage), t_s, float(t_final), t_old[:n], h[:n], y_old[:n], q[:n], constants, engine
    )
    return segment, y_final, event


def _segment(stage, t_s, t_end_s, y, constants, engine) -> Segment:
    """A segment of zero length holding the state ``y``."""
    return Segment(
        stage,
        t_s,
        t_end_s,
        np.array([t_s]),
        np.array([0.0]),
        np.asarray(y, dtype=float)[None, :],
        np.zeros((1, 4, 4)),
        constants,
        engine,
    )


def _segment_peaks(segments, engine) -> tuple:
    """The largest opening force of each segment and its time: ``((t, F), ...)``."""
    peaks = []
    for s in segments:
        constants = s.constants
        if s.t_end_s <= s.t_start_s:
            t_s, f_n = s.t_start_s, s.force_n(s.t_start_s)
        else:
            t_s, f_n = engine.segment_peak(
                int(s.stage),
                *s.dense_output,
                constants,
                _PEAK_GRID_POINTS,
                1e-9 * max(1.0, s.t_end_s),
            )
        peaks.append((float(t_s), float(f_n)))
    return tuple(peaks)


def _largest(peaks) -> tuple:
    """The first largest of ``((t, F), ...)``: ``(t, F)``."""
    best_t, best_f = 0.0, -np.inf
    for t_s, f_n in peaks:
        if f_n > best_f:
            best_t, best_f = t_s, f_n
    return best_t, best_f


def stage_peak(result: 'DropResult', stages) -> Optional[tuple]:
    """The largest opening force over the segments of ``stages`` and its time: ``(t, F)``.

    None if the drop flew none of them (a reefed drop landed before disreef, say).
    """
    pairs = zip(result.segments, result.segment_peaks, strict=True)
    chosen = [peak for segment, peak in pairs if segment.stage in stages]
    return _largest(chosen) if chosen else None


def _series(segments, grid) -> dict:
    parts, stages = [], []
    start = 0
    for k, segment in enumerate(segments):
        last = k == len(segments) - 1
        stop = len(grid) if last else int(np.searchsorted(grid, segment.t_end_s, side='left'))
        parts.append(segment.evaluate(grid[start:stop]))
        stages.append(np.full(stop - start, int(segment.stage)))
        start = stop
    u, w, h, x, accel, force = np.concatenate(parts, axis=1)
    return {
        'velocity_mps': np.hypot(u, w),
        'path_angle_rad': np.arctan2(w, u),
        'altitude_m': h,
        'downrange_m': x,
        'acceleration_mps2': accel,
        'opening_force_n': force,
        'stage': np.concatenate(stages),
    }


def _segment_at(segments, t_s: float) -> Segment:
    """The first segment that holds ``t_s`` (a kink time belongs to the earlier stage)."""
    for segment in segments:
        if t_s <= segment.t_end_s:
            return segment
    return segments[-1]


def _summary(inputs, flown, segments, peak_time, peak_force) -> DropSummary:
    peak_segment = _segment_at(segments, peak_time)
    at_peak = peak_segment.state(peak_time)
    end = segments[-1].t_end_s
    t_f2 = flown.t_f2_s
    at_open = _segment_at(segments, t_f2).state(t_f2) if t_f2 <= end else None
    final = segments[-1].state(end)
    return DropSummary(
        peak_force_n=peak_force,
        peak_time_s=peak_time,
        peak_load_factor=peak_force / (inputs.load_mass_kg * G0_MPS2),
        peak_stage=peak_segment.stage,
        t_f1_s=flown.t_f1_s,
        t_f2_s=t_f2 if math.isfinite(t_f2) else None,
        velocity_at_peak_mps=float(at_peak[0]),
        altitude_loss_opening_m=(
            inputs.deploy_altitude_m - float(at_open[2]) if at_open is not None else None
        ),
        path_angle_full_open_deg=(
            math.degrees(float(at_open[1])) if at_open is not None else None
        ),
        final_time_s=end,
        final_speed_mps=float(final[0]),
        final_path_angle_deg=math.degrees(float(final[1])),
        final_altitude_m=float(final[2]),
        landed=bool(final[2] <= inputs.ground_altitude_m + 1e-6),
    )
