"""The ``brake_command`` input of ``opening_node``, without ROS: check, hold, count.

A GNC stack sends ``std_msgs/Float64MultiArray`` with ``data = [left, right]`` (ros2_control's
forward command convention), each in [0, 1] (0 brakes off, 1 fully pulled). The node hands
every message's ``data`` to :meth:`BrakeCommands.offer`: a valid command is held until the
next valid one (and reaches the model, which applies it from full opening on); anything else
(another length, NaN or inf, a value outside [0, 1], not numbers) is ignored and counted by
its :class:`Refusal`, and never stops a drop. The counts go to /diagnostics; the node warns
once per diagnostics period with the counts since the last warning
(:meth:`BrakeCommands.take_warning`).

An ignored command costs what a valid one does (issue 28): :meth:`~BrakeCommands.offer`
checks the length of the message's own array first (a 10 000-element array is never
converted), compares the two values once, and only counts; the words of a refusal are made
when /diagnostics or the warning asks for them, from the last ignored data it holds.
"""

from dataclasses import dataclass
import enum
import math
import reprlib
from typing import Any, Optional, Sequence


@dataclass(frozen=True)
class BrakeCommand:
    """One valid brake command: left and right brake, each in [0, 1]."""

    left: float
    right: float


class Refusal(enum.Enum):
    """Why a brake command is ignored; the value is its /diagnostics key's suffix."""

    LENGTH = 'length'
    NOT_FINITE = 'not_finite'
    OUT_OF_RANGE = 'out_of_range'
    NOT_NUMBERS = 'not_numbers'


def refusal_of(data: Sequence[Any]) -> Optional[Refusal]:
    """Why ``data`` is no valid command, or None: its length first, then its two values."""
    try:
        if len(data) != 2:
            return Refusal.LENGTH
        left, right = data
        if 0.0 <= left <= 1.0 and 0.0 <= right <= 1.0:  # NaN fails every comparison
            float(left), float(right)  # a number type that compares but does not convert
            return None
        if math.isfinite(left) and math.isfinite(right):
            return Refusal.OUT_OF_RANGE
        return Refusal.NOT_FINITE
    except (TypeError, ValueError):
        return Refusal.NOT_NUMBERS


def describe_refusal(data: Sequence[Any], refusal: Refusal) -> str:
    """The one line that says why ``data`` was ignored (each value printed exactly)."""
    if refusal is Refusal.LENGTH:
        return f'brake_command needs data = [left, right], got {len(data)} values'
    if refusal is Refusal.NOT_NUMBERS:
        return f'brake_command data {reprlib.repr(list(data))} is not numbers'
    for side, value in zip(('left', 'right'), data, strict=True):
        if refusal is Refusal.NOT_FINITE and not math.isfinite(value):
            return f'brake_command {side} = {value!r} is not finite'
        if refusal is Refusal.OUT_OF_RANGE and not 0.0 <= value <= 1.0:
            return f'brake_command {side} = {float(value)!r} is outside [0, 1]'
    raise ValueError(f'{data!r} is not refused for {refusal}')


def check_command(data: Sequence[Any]) -> tuple[Optional[BrakeCommand], str]:
    """Return ``(command, '')`` for valid ``data``, or ``(None, why)``."""
    refusal = refusal_of(data)
    if refusal is not None:
        return None, describe_refusal(data, refusal)
    left, right = data
    return BrakeCommand(float(left), float(right)), ''


class BrakeCommands:
    """The last valid brake command and the counts of accepted and ignored ones."""

    def __init__(self) -> None:
        self.command = BrakeCommand(0.0, 0.0)
        self.accepted = 0
        #: Ignored commands by reason, since the start.
        self.ignored_by = dict.fromkeys(Refusal, 0)
        self._last: Optional[tuple[Sequence[Any], Refusal]] = None
        self._warned_by = dict.fromkeys(Refusal, 0)

    def offer(self, data: Sequence[Any]) -> bool:
        """Take a command's data: hold it if valid (return True), else count it (False)."""
        refusal = refusal_of(data)
        if refusal is None:
            self.accepted += 1
            left, right = data
            self.command = BrakeCommand(float(left), float(right))
            return True
        self.ignored_by[refusal] += 1
        self._last = (data, refusal)
        return False

    @property
    def ignored(self) -> int:
        """Ignored commands, all reasons, since the start."""
        return sum(self.ignored_by.values())

    @property
    def last_refusal(self) -> str:
        """Why the last ignored command was ignored, or ``''``."""
        return '' if self._last is None else describe_refusal(*self._last)

    def take_warning(self) -> Optional[str]:
        """The warning for the commands ignored since the last call, or None if there were none.

        The node calls it once per diagnostics period: one line however many were ignored.
        """
        new = {r: self.ignored_by[r] - self._warned_by[r] for r in Refusal}
        if not any(new.values()):
            return None
        self._warned_by = dict(self.ignored_by)
        counts = ', '.join(f'{n} {r.value.replace("_", " ")}' for r, n in new.items() if n)
        return (
            f'ignored: {sum(new.values())} brake_command messages since the last warning'
            f' ({counts});'
            f' {self.ignored} so far; the last: {self.last_refusal}'
        )

    def diagnostic_values(self) -> tuple[tuple[str, str], ...]:
        """The ``(key, value)`` pairs for /diagnostics."""
        return (
            ('brake_command', f'{self.command.left:g}, {self.command.right:g}'),
            ('brake_commands_accepted', str(self.accepted)),
            ('brake_commands_ignored', str(self.ignored)),
            *((f'brake_commands_ignored_{r.value}', str(self.ignored_by[r])) for r in Refusal),
            ('brake_command_last_ignored', self.last_refusal or '-'),
        )
