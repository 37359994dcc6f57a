"""The ``brake_command`` input of ``opening_node``, without ROS: check, hold, count.

A GNC stack sends ``std_msgs/Float64MultiArray`` with ``data = [left, right]`` (ros2_control's
forward command convention), each in [0, 1] (0 brakes off, 1 fully pulled). The node hands
every message's ``data`` to :meth:`BrakeCommands.offer`: a valid command is held until the
next valid one (and reaches the model, which applies it from full opening on); anything else
(another length, NaN or inf, a value outside [0, 1], not numbers) is ignored and counted,
and never stops a drop. The counts go to /diagnostics; the node warns, throttled.
"""

from dataclasses import dataclass
import math
from typing import Any, Optional, Sequence

#: The node's warning about an ignored command: at most one per this many seconds.
WARN_THROTTLE_S = 1.0


@dataclass(frozen=True)
class BrakeCommand:
    """One valid brake command: left and right brake, each in [0, 1]."""

    left: float
    right: float


def check_command(data: Sequence[Any]) -> tuple[Optional[BrakeCommand], str]:
    """Return ``(command, '')`` for valid ``data``, or ``(None, why)``."""
    try:
        values = [float(x) for x in data]
    except (TypeError, ValueError):
        return None, f'brake_command data {list(data)!r} is not numbers'
    if len(values) != 2:
        return None, f'brake_command needs data = [left, right], got {len(values)} values'
    for side, value in zip(('left', 'right'), values, strict=True):
        if not math.isfinite(value):
            return None, f'brake_command {side} = {value} is not finite'
        if not 0.0 <= value <= 1.0:
            return None, f'brake_command {side} = {value!r} is outside [0, 1]'
    return BrakeCommand(*values), ''


class BrakeCommands:
    """The last valid brake command and the counts of accepted and ignored ones."""

    def __init__(self) -> None:
        self.command = BrakeCommand(0.0, 0.0)
        self.accepted = 0
        self.ignored = 0
        self.last_refusal = ''

    def offer(self, data: Sequence[Any]) -> Optional[str]:
        """Take a command's data: hold it if valid (return None), else count it and say why."""
        command, why = check_command(data)
        if command is None:
            self.ignored += 1
            self.last_refusal = why
            return why
        self.accepted += 1
        self.command = command
        return None

    def diagnostic_values(self) -> tuple[tuple[str, str], ...]:
        """The ``(key, value)`` pairs for /diagnostics."""
        return (
            ('brake_command', f'{self.command.left:g}, {self.command.right:g}'),
            ('brake_commands_accepted', str(self.accepted)),
            ('brake_commands_ignored', str(self.ignored)),
            ('brake_command_last_ignored', self.last_refusal or '-'),
        )
