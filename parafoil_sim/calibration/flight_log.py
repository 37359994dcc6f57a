"""A recorded flight as the descent fit reads it: fixes, ground velocities, brakes, times.

Whatever the source (the project's MCAP, a foreign MCAP or rosbag2 folder, a PX4 ULog; the
readers are :mod:`.log_readers`), a flight becomes one :class:`FlightLog`: times in seconds
since the first fix, positions east, north of the first fix and the altitude (m, a local
tangent plane, :class:`parafoil_sim.model.geodesy.LocalTangentPlane`), ground velocities
east, north, up (m/s), the two brakes in [0, 1] as a step schedule, and, when the source
says, the attitude (roll, pitch, heading, rad) and body rates, full opening and touchdown.
Pure numpy.
"""

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..cli import UsageError
from ..model.geodesy import LocalTangentPlane

#: A brake change smaller than this is noise, not a new step of the schedule.
BRAKE_CHANGE = 1e-3


@dataclass(frozen=True)
class FlightLog:
    """One recorded flight (see the module's docstring); arrays sorted by time."""

    source: str
    fix_time_s: np.ndarray
    position_enu_m: np.ndarray  # (n, 3): east, north of the first fix, altitude
    velocity_time_s: np.ndarray
    velocity_enu_mps: np.ndarray  # (m, 3): east, north, up over ground
    brake_time_s: np.ndarray
    brakes: np.ndarray  # (k, 2): left, right, each holding until the next row
    attitude_time_s: np.ndarray  # the IMU's times; may be empty
    attitude_rad: np.ndarray  # (r, 3): roll, pitch (nose up), heading (clockwise from north)
    rates_frd_radps: np.ndarray  # (r, 3): body rates p, q, r (forward, right, down)
    glide_start_s: Optional[float] = None  # full opening, when the log says
    end_s: Optional[float] = None  # touchdown or end of the drop, when the log says

    def attitude_at(self, time_s: float) -> tuple[np.ndarray, np.ndarray]:
        """Attitude and body rates recorded nearest ``time_s`` (within 0.5 s), else zeros."""
        if self.attitude_time_s.size:
            k = int(np.argmin(np.abs(self.attitude_time_s - time_s)))
            if abs(self.attitude_time_s[k] - time_s) <= 0.5:
                return self.attitude_rad[k], self.rates_frd_radps[k]
        return np.zeros(3), np.zeros(3)

    def brakes_at(self, time_s: np.ndarray) -> np.ndarray:
        """The brakes ``(left, right)`` held at each of ``time_s`` (zero before the first row)."""
        index = np.searchsorted(self.brake_time_s, time_s, side='right') - 1
        held = np.zeros((len(time_s), 2))
        known = index >= 0
        held[known] = self.brakes[index[known]]
        return held


def acting_brakes(time_s, brakes) -> tuple[np.ndarray, np.ndarray]:
    """The step schedule of brake samples that each show the brakes of the step ending there.

    The node's ``brake_state`` shows at each tick the brakes that acted over the step that
    ends at that tick: a command the node takes between ticks k - 1 and k acts from tick
    k - 1 on and is first shown at tick k. So each sample's values act from the sample
    before it (the first sample's, before it: dropped unless it is the only one). Rows
    sorted by time: ``(times, values)``, values ``(n, 2)``.
    """
    t = np.asarray(time_s, dtype=float)
    values = np.asarray(brakes, dtype=float).reshape(-1, 2)
    order = np.argsort(t, kind='stable')
    t, values = t[order], values[order]
    if t.size < 2:
        return t, values
    return t[:-1], values[1:]


def flight_log(
    source: str,
    fix_time_s,
    latitude_deg,
    longitude_deg,
    altitude_m,
    velocity_time_s,
    velocity_enu_mps,
    brake_time_s,
    brakes,
    attitude_time_s=(),
    attitude_rad=(),
    rates_frd_radps=(),
    glide_start_s: Optional[float] = None,
    end_s: Optional[float] = None,
) -> FlightLog:
    """A :class:`FlightLog` from geodetic fixes and times on one clock (any origin, s).

    Times become seconds since the first fix; the plane's origin is the first fix. The
    brakes are clipped to [0, 1] and kept where they change (by more than
    :data:`BRAKE_CHANGE`). Raises :class:`UsageError` on a log that has no fix, no velocity,
    no brake or values that are not finite.
    """
    fix_t = np.asarray(fix_time_s, dtype=float)
    if fix_t.size == 0:
        raise UsageError(f'{source}: no GNSS fix in the log')
    vel_t = np.asarray(velocity_time_s, dtype=float)
    if vel_t.size == 0:
        raise UsageError(f'{source}: no ground velocity in the log')
    brake_t = np.asarray(brake_time_s, dtype=float)
    if brake_t.size == 0:
        raise UsageError(f'{source}: no brake positions in the log')
    lat, lon, alt = (np.asarray(a, dtype=float) for a in (latitude_deg, longitude_deg, altitude_m))
    order = np.argsort(fix_t, kind='stable')
    fix_t, lat, lon, alt = fix_t[order], lat[order], lon[order], alt[order]
    if not np.all(np.isfinite(np.concatenate([fix_t, lat, lon, alt]))):
        raise UsageError(f'{source}: a GNSS fix that is not finite')
    plane = LocalTangentPlane(float(lat[0]), float(lon[0]))
    en = np.array([plane.en_m(a, b, h) for a, b, h in zip(lat, lon, alt, strict=True)])
    position = np.column_stack([en[:, 0], en[:, 1], alt])
    velocity = np.asarray(velocity_enu_mps, dtype=float).reshape(-1, 3)
    order = np.argsort(vel_t, kind='stable')
    vel_t, velocity = vel_t[order], velocity[order]
    if not np.all(np.isfinite(velocity)):
        raise UsageError(f'{source}: a ground velocity that is not finite')
    values = np.asarray(brakes, dtype=float).reshape(-1, 2)
    order = np.argsort(brake_t, kind='stable')
    brake_t, values = brake_t[order], values[order]
    if not np.all(np.isfinite(values)):
        raise UsageError(f'{source}: a brake position that is not finite')
    keep = [0]
    for k in range(1, len(values)):
        if np.max(np.abs(values[k] - values[keep[-1]])) > BRAKE_CHANGE:
            keep.append(k)
    zero = fix_t[0]
    attitude_t = np.asarray(attitude_time_s, dtype=float)
    attitude = np.asarray(attitude_rad, dtype=float).reshape(-1, 3)
    rates = np.asarray(rates_frd_radps, dtype=float).reshape(-1, 3)
    if rates.shape != attitude.shape:  # a source without a gyro: rates unknown, taken as 0
        rates = np.zeros_like(attitude)
    return FlightLog(
        source=source,
        fix_time_s=fix_t - zero,
        position_enu_m=position,
        velocity_time_s=vel_t - zero,
        velocity_enu_mps=velocity,
        brake_time_s=brake_t[keep] - zero,
        brakes=np.clip(values[keep], 0.0, 1.0),
        attitude_time_s=attitude_t - zero,
        attitude_rad=attitude,
        rates_frd_radps=rates,
        glide_start_s=None if glide_start_s is None else glide_start_s - zero,
        end_s=None if end_s is None else end_s - zero,
    )


@dataclass(frozen=True)
class Window:
    """The part of a log the fit uses: ``[from_s, to_s]`` in the log's seconds."""

    from_s: float
    to_s: float

    def holds(self, time_s: np.ndarray) -> np.ndarray:
        """True where ``time_s`` lies in the window."""
        return (time_s >= self.from_s) & (time_s <= self.to_s)


def window_of(log: FlightLog, from_s: Optional[float], to_s: Optional[float]) -> Window:
    """The fit's window: the options, else the glide (full open to touchdown) the log shows.

    Without the phase in the log (a foreign log) the default is the whole log. Raises
    :class:`UsageError` for a window that holds no glide (no fix in it, or empty).
    """
    first, last = float(log.fix_time_s[0]), float(log.fix_time_s[-1])
    start = from_s if from_s is not None else (log.glide_start_s or first)
    end = to_s if to_s is not None else (log.end_s if log.end_s is not None else last)
    end = min(end, last)
    if not end > start:
        raise UsageError(
            f'the window {start:g} s to {end:g} s holds no glide (the log has fixes from '
            f'{first:g} s to {last:g} s)'
        )
    return Window(float(start), float(end))


@dataclass(frozen=True)
class Observations:
    """The log's measurements in the window, averaged over bins of about ``bin_s``.

    White noise averages down over a bin; the model, evaluated at each bin's mean time,
    differs from its own average over a bin of 0.2 s by a_perp dt^2 / 24, 8 mm in a turn of
    5 m/s^2 (below the averaged GNSS noise).
    """

    position_time_s: np.ndarray
    position_enu_m: np.ndarray
    velocity_time_s: np.ndarray
    velocity_enu_mps: np.ndarray


def _binned(time_s: np.ndarray, values: np.ndarray, window: Window, bin_s: float):
    """Means over bins of consecutive samples, as many as the median spacing puts in ``bin_s``.

    Counted in samples, not cut at times: a sample on a bin's edge cannot fall on either side
    by rounding (the same flight read from two formats gives the same bins).
    """
    inside = window.holds(time_s)
    t, v = time_s[inside], values[inside]
    if t.size < 2:
        return t, v.reshape(-1, 3)
    spacing = float(np.median(np.diff(t)))
    each = max(1, int(round(bin_s / spacing))) if spacing > 0.0 else 1
    starts = np.arange(0, t.size, each)
    counts = np.diff(np.concatenate([starts, [t.size]]))
    mean_t = np.add.reduceat(t, starts) / counts
    mean_v = np.add.reduceat(v, starts, axis=0) / counts[:, None]
    return mean_t, mean_v


def observations(log: FlightLog, window: Window, bin_s: float) -> Observations:
    """The window's fixes and velocities, each averaged over bins of ``bin_s`` seconds."""
    pt, pv = _binned(log.fix_time_s, log.position_enu_m, window, bin_s)
    vt, vv = _binned(log.velocity_time_s, log.velocity_enu_mps, window, bin_s)
    if pt.size < 2:
        raise UsageError(f'the window {window.from_s:g} s to {window.to_s:g} s holds no glide')
    return Observations(pt, pv, vt, vv)
