"""The node's health status for ``/diagnostics``, without ROS.

Once a second the node asks :func:`drop_status` for one status, ``parafoil_opening: drop``,
and copies it into a ``diagnostic_msgs/DiagnosticStatus``. The level is WARN while a drop runs
and the achieved tick rate over the last second is under :data:`WARN_RATE_FRACTION` of
``update_rate_hz``; OK otherwise.
"""

from dataclasses import dataclass
import enum
from typing import Optional

from parafoil_sim.node.brake_commands import BrakeCommands
from parafoil_sim.node.drop_session import DropSession
from parafoil_sim.node.drop_settings import IDLE

STATUS_NAME = 'parafoil_opening: drop'
#: WARN below this fraction of update_rate_hz.
WARN_RATE_FRACTION = 0.95
#: The first half second of a drop is too short a window to judge the rate.
MIN_WINDOW_S = 0.5


class Level(enum.IntEnum):
    """diagnostic_msgs/DiagnosticStatus levels used here."""

    OK = 0
    WARN = 1


@dataclass(frozen=True)
class DropStatus:
    """One diagnostic status: level, message and ``(key, value)`` pairs."""

    level: Level
    message: str
    values: tuple[tuple[str, str], ...]


def drop_status(
    session: Optional[DropSession],
    wall_now_s: float,
    drops_completed: int,
    brakes: Optional[BrakeCommands] = None,
    prediction=None,
) -> DropStatus:
    """The status of the node's current (or last) drop at monotonic wall time ``wall_now_s``.

    With ``brakes``, its values follow: the held command and the counts of accepted and
    ignored brake commands. With the drop's deploy ``prediction``
    (:class:`~.drop_session.Prediction`) of a drop with a snatch, the model's snatch peak
    and its time and the peak line force follow (``snatch_force_n``, ``snatch_time_s``,
    ``peak_line_force_n``); of a reefed drop, its reefed and disreef peaks and their times
    (``reefed_peak_force_n``, ``reefed_peak_time_s``, ``disreef_peak_force_n``,
    ``disreef_peak_time_s``; the disreef's only for a drop that reaches disreef). With the
    rigid body flying (after full opening), the angle of attack and the sideslip at the
    canopy at the last tick, deg (``angle_of_attack_deg``, ``sideslip_deg``; absent for the
    point mass, which has no attitude of its own, and before full opening).
    """
    active = session is not None and not session.finished
    phase = IDLE if session is None else session.phase
    sim_time_s = 0.0 if session is None else session.time_s
    late = 0 if session is None else session.late_ticks
    target_hz = 0.0 if session is None else session.settings.update_rate_hz
    rate_hz = session.achieved_rate_hz(wall_now_s) if active else 0.0
    level, message = Level.OK, f'{phase}: no drop running'
    if active:
        message = f'{phase}: {rate_hz:.1f} Hz of {target_hz:g} Hz'
        judged = wall_now_s - session.wall_start_s >= MIN_WINDOW_S
        if judged and rate_hz < WARN_RATE_FRACTION * target_hz:
            level = Level.WARN
            message += f' (under {WARN_RATE_FRACTION:.0%})'
    values = (
        ('phase', phase),
        ('simulated_time_s', f'{sim_time_s:.6f}'),
        ('achieved_rate_hz', f'{rate_hz:.2f}'),
        ('update_rate_hz', f'{target_hz:g}'),
        ('late_ticks', str(late)),
        ('drops_completed', str(drops_completed)),
    )
    if brakes is not None:
        values += brakes.diagnostic_values()
    if prediction is not None and prediction.snatch_force_n is not None:
        values += (
            ('snatch_force_n', f'{prediction.snatch_force_n:.3f}'),
            ('snatch_time_s', f'{prediction.snatch_time_s:.6f}'),
            ('peak_line_force_n', f'{prediction.peak_line_force_n:.3f}'),
        )
    if prediction is not None and prediction.reefed_peak_force_n is not None:
        values += (
            ('reefed_peak_force_n', f'{prediction.reefed_peak_force_n:.3f}'),
            ('reefed_peak_time_s', f'{prediction.reefed_peak_time_s:.6f}'),
        )
    if prediction is not None and prediction.disreef_peak_force_n is not None:
        values += (
            ('disreef_peak_force_n', f'{prediction.disreef_peak_force_n:.3f}'),
            ('disreef_peak_time_s', f'{prediction.disreef_peak_time_s:.6f}'),
        )
    truth = None if session is None else session.telemetry
    if truth is not None and truth.angle_of_attack_deg is not None:
        values += (
            ('angle_of_attack_deg', f'{truth.angle_of_attack_deg:.4f}'),
            ('sideslip_deg', f'{truth.sideslip_deg:.4f}'),
        )
    landing = None if session is None else session.landing
    if landing is not None:
        values += tuple((f'landing_{k}', f'{v:.6f}') for k, v in landing.as_dict().items())
    return DropStatus(level, message, values)
