"""The outputs of one drop (:class:`.outputs.DropOutputs`) from the adaptive solver.

The peaks come from the dense output of each stage (a grid, then a golden section to 1e-9 s),
the glide time is the root, on the dense output, of the last entry into the glide band. A
drop that landed before the end of its window is continued below the ground (the solver's
own Dormand-Prince 5(4), :func:`.kernels.integrate_stage`, at its rtol 1e-10, on the same
equations with no ground) only to see whether its path angle stays in the band: the glide
criterion is a property of the flight (docs/outputs.md).
"""

import math
from typing import Optional, Sequence

import numpy as np

from .atmosphere import density_at_kgpm3
from .dynamics import DropConstants, glide_path_angle_rad, initial_state, SnatchConstants, Stage
from .kernels import SNATCH_STEPS
from .outputs import DropOutputs, GLIDE_BAND_DEG
from .parameters import DEFAULT_GLIDE_DURATION_S, OpeningInputs
from .solver import DropResult, integrate_piece, stage_peak

#: Spacing of the grid on which the glide band is searched before the entry is refined, s.
_SEARCH_STEP_S = 0.002
#: Grid times evaluated together when the grid is read back from the end of the window.
_SCAN_CHUNK = 256
#: Points per stage on which the riser force's peak is searched before a golden section.
_PEAK_GRID_POINTS = 512


def line_stretch_dynamic_pressure_pa(inputs: OpeningInputs) -> float:
    """q_k = rho(h_k) v_k^2 / 2, Pa."""
    return 0.5 * float(density_at_kgpm3(inputs.deploy_altitude_m)) * inputs.deploy_speed_mps**2


def solver_outputs(
    result: DropResult, glide_duration_s: float = DEFAULT_GLIDE_DURATION_S
) -> DropOutputs:
    """The outputs of one drop solved by :func:`~parafoil_sim.model.solver.simulate_drop`.

    ``glide_duration_s`` must be the one the drop was solved with: it ends the glide window.
    The outputs are evaluated by the engine that solved the drop (compiled or plain).
    Peaks come from the dense output (a grid, then a golden section to 1e-9 s); the glide
    time is the root, on the dense output, of the last entry into the band. A drop that
    landed before the end of the window is continued below the ground (the solver's own
    integrator and tolerance, on the same equations with no ground) only to see whether its
    path angle stays in the band.
    """
    inputs = result.inputs
    summary = result.summary
    segments = result.segments
    constants = segments[-1].constants  # as flown: t_f2 after disreef
    q_k = line_stretch_dynamic_pressure_pa(inputs)
    end = segments[-1].t_end_s
    open_loss = summary.altitude_loss_opening_m
    glide_time = None
    if open_loss is not None:
        glide_time = _glide_time(inputs, constants, segments, end, glide_duration_s)
    glide_loss = None
    if glide_time is not None:
        glide_loss = inputs.deploy_altitude_m - float(result.state_at(glide_time)[2])
    line_force, snatch_force, snatch_time, snatch_duration = snatch_outputs(result)
    return DropOutputs(
        peak_force_n=summary.peak_force_n,
        peak_time_s=summary.peak_time_s,
        peak_load_factor=summary.peak_load_factor,
        peak_riser_force_n=_peak_riser_force(segments),
        altitude_loss_opening_m=open_loss,
        altitude_loss_to_glide_m=glide_loss,
        time_to_glide_s=glide_time,
        opening_shock_factor=summary.peak_force_n / (q_k * inputs.drag_area_spread_m2),
        dynamic_pressure_at_line_stretch_pa=q_k,
        peak_line_force_n=line_force,
        snatch_force_n=snatch_force,
        snatch_time_s=snatch_time,
        snatch_duration_s=snatch_duration,
        **reefed_outputs(result),
    )


#: The stages of each of the reefed stage's two peaks (opening_stages.md): 1-2 and 3-4.
REEFED_PEAK_STAGES = (Stage.INITIAL_INFLATION, Stage.REEFED)
DISREEF_PEAK_STAGES = (Stage.DISREEF, Stage.FILLING)


def reefed_outputs(result: DropResult) -> dict[str, Optional[float]]:
    """The reefed stage's two peaks of a drop: ``reefed_peak_*`` and ``disreef_peak_*``.

    The largest F_k over the initial inflation and the reefed stage, and over the disreef
    inflation and the filling, from the peaks the solver located on each segment's dense
    output; None without a reefed stage (and the disreef's for a drop landed before it).
    """
    names = ('reefed_peak', 'disreef_peak')
    values: dict[str, Optional[float]] = {}
    reefed = result.inputs.reefing_drag_area_ratio > 0.0
    for name, stages in zip(names, (REEFED_PEAK_STAGES, DISREEF_PEAK_STAGES), strict=True):
        peak = stage_peak(result, stages) if reefed else None
        values[f'{name}_force_n'] = None if peak is None else peak[1]
        values[f'{name}_time_s'] = None if peak is None else peak[0]
    return values


def snatch_outputs(
    result: DropResult,
) -> tuple[float, Optional[float], Optional[float], Optional[float]]:
    """``(peak_line_force_n, snatch_force_n, snatch_time_s, snatch_duration_s)`` of a drop.

    The snatch's tension is its closed form (:func:`.dynamics.snatch_summary`); the line
    force F_k + T over the snatch is searched by the kernel the batch uses
    (:func:`.kernels.snatch_line_peak`), on the engine that solved the drop. Without a snatch
    the line force is the peak force and the rest None.
    """
    engine = result.segments[0].engine
    inputs = result.inputs
    s = SnatchConstants.from_inputs(inputs)
    peak = result.summary.peak_force_n
    if s.speed_mps <= 0.0:
        return peak, None, None, None
    c = DropConstants.from_inputs(inputs)
    u, w, h, _ = initial_state(inputs.row())
    line_force, _ = engine.snatch_line_peak(c, s, u, w, h, SNATCH_STEPS)
    force, time, duration = engine.snatch_summary(s)
    return max(peak, float(line_force)), float(force), float(time), float(duration)


def _riser_force_n(engine, stage: int, t_s: float, state: Sequence[float], c) -> float:
    drag_n, lift_n = engine.aero_forces_n(stage, t_s, state[0], state[1], state[2], c)
    return c.load_mass_kg * math.hypot(drag_n, lift_n) / c.total_mass_kg


def _peak_riser_force(segments) -> float:
    best = -math.inf
    for s in segments:
        c = s.constants
        if s.t_end_s <= s.t_start_s:
            rows = s.states(s.t_start_s)
            best = max(best, _riser_force_n(s.engine, int(s.stage), s.t_start_s, rows[:, 0], c))
            continue
        times = np.linspace(s.t_start_s, s.t_end_s, _PEAK_GRID_POINTS)
        rows = s.states(times)
        forces = [
            _riser_force_n(s.engine, int(s.stage), t, rows[:, k], c) for k, t in enumerate(times)
        ]
        i = int(np.argmax(forces))

        def riser(t, s=s, c=c):
            return _riser_force_n(s.engine, int(s.stage), t, s.states(t)[:, 0], c)

        lo, hi = times[max(i - 1, 0)], times[min(i + 1, len(times) - 1)]
        best = max(best, forces[i], _golden_max(riser, lo, hi, 1e-9 * max(1.0, s.t_end_s)))
    return best


def _golden_max(function, lo: float, hi: float, xtol: float) -> float:
    ratio = 0.5 * (math.sqrt(5.0) - 1.0)
    a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
    fa, fb = function(a), function(b)
    while hi - lo > xtol:
        if fa >= fb:
            hi, b, fb = b, a, fa
            a = hi - ratio * (hi - lo)
            fa = function(a)
        else:
            lo, a, fa = a, b, fb
            b = lo + ratio * (hi - lo)
            fb = function(b)
    return max(fa, fb)


def _band_excess_rad(inputs: OpeningInputs, path_angle_rad):
    """|theta - theta_s| - band: <= 0 inside the glide band."""
    return np.abs(path_angle_rad - glide_path_angle_rad(inputs)) - math.radians(GLIDE_BAND_DEG)


def _glide_time(inputs, c, segments, end_s, glide_duration_s) -> Optional[float]:
    t_f2 = c.t_f2_s
    window_end = t_f2 + glide_duration_s
    if end_s < window_end and not _stays_in_band_below_ground(inputs, c, segments, window_end):
        return None  # out of the band after touchdown: the glide comes, if ever, underground
    glide = [s for s in segments if s.stage == Stage.FULLY_OPEN and s.t_end_s > s.t_start_s]
    if not glide:
        at_open = segments[-1].state(min(t_f2, end_s))
        return t_f2 if _band_excess_rad(inputs, at_open[1]) <= 0.0 else None
    segment = glide[0]
    count = max(int(math.ceil((segment.t_end_s - t_f2) / _SEARCH_STEP_S)), 1)
    times = np.linspace(t_f2, segment.t_end_s, count + 1)
    k = _last_outside(lambda chunk: _band_excess_rad(inputs, segment.state(chunk)[1]), times)
    if k == len(times) - 1:
        return None  # out of the band at the end of the window: no glide in it
    if k is None:
        return t_f2

    def band(t):
        return float(_band_excess_rad(inputs, segment.state(t)[1]))

    return float(_bisect_root(band, float(times[k]), float(times[k + 1])))


def _last_outside(excess, times: np.ndarray) -> Optional[int]:
    """The last index of ``times`` at which ``excess`` (of an array of times) is > 0, or None.

    Read back from the end, :data:`_SCAN_CHUNK` times at a time: a drop is evaluated only
    from the end of its window back to its last time out of the band.
    """
    stop = len(times)
    while stop > 0:
        start = max(stop - _SCAN_CHUNK, 0)
        outside = np.flatnonzero(excess(times[start:stop]) > 0.0)
        if outside.size:
            return start + int(outside[-1])
        stop = start
    return None


def _bisect_root(function, lo: float, hi: float) -> float:
    """Root of ``function`` between ``lo`` (> 0) and ``hi`` (<= 0), to 1e-9 s."""
    while hi - lo > 1e-9 * max(1.0, hi):
        mid = 0.5 * (lo + hi)
        if function(mid) > 0.0:
            lo = mid
        else:
            hi = mid
    return hi


def _stays_in_band_below_ground(inputs, c, segments, window_end_s) -> bool:
    """Whether a landed drop, continued below the ground to the end of its window, stays in band.

    Stage by stage on the same equations, by the solver's own integrator at its tolerance
    (:func:`.solver.integrate_piece`), with no ground: the constants' ground altitude is
    -inf, so no step ends at touchdown.
    """
    last = segments[-1]
    engine = last.engine
    t = last.t_end_s
    y = last.states(t)[:, 0]
    if _band_excess_rad(inputs, math.atan2(y[1], y[0])) > 0.0:
        return False
    no_ground = c._replace(ground_altitude_m=-math.inf)
    for stage in Stage:
        stage_end = window_end_s if stage == Stage.FULLY_OPEN else c.stage_end_s(stage, 0.0)
        if stage_end <= t:
            continue
        piece, y, _ = integrate_piece(stage, t, stage_end, y, no_ground, engine)
        count = max(int(math.ceil((stage_end - t) / _SEARCH_STEP_S)), 1)
        u, w = piece.states(np.linspace(t, stage_end, count + 1))[:2]
        if np.any(_band_excess_rad(inputs, np.arctan2(w, u)) > 0.0):
            return False
        t = stage_end
    return True
