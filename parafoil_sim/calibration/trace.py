"""A measured opening-force trace: times since line stretch and forces, read from CSV."""

import csv
from dataclasses import dataclass
import math
from pathlib import Path

import numpy as np

from ..cli import UsageError

DEFAULT_TIME_COLUMN = 'time_s'
DEFAULT_FORCE_COLUMN = 'force_n'


@dataclass(frozen=True)
class Trace:
    """A checked trace: strictly increasing times >= 0 (s) and finite forces (N)."""

    time_s: np.ndarray
    force_n: np.ndarray
    source: str = ''

    def __post_init__(self) -> None:
        t, f = self.time_s, self.force_n
        if t.shape != f.shape or t.ndim != 1 or len(t) == 0:
            raise UsageError(f'{self.source}: expected one time and one force per row')
        for name, values in (('time', t), ('force', f)):
            bad = ~np.isfinite(values)
            if bad.any():
                row = int(np.argmax(bad))
                raise UsageError(
                    f'{self.source}: data row {row + 1}: {name} {values[row]} is not finite'
                )
        if t[0] < 0.0:
            raise UsageError(
                f'{self.source}: data row 1: time {t[0]} s is before line stretch (< 0)'
            )
        steps = np.diff(t) <= 0.0
        if steps.any():
            row = int(np.argmax(steps)) + 2
            raise UsageError(
                f'{self.source}: data row {row}: time {t[row - 1]} s does not increase '
                f'(previous {t[row - 2]} s)'
            )

    @property
    def peak_index(self) -> int:
        """Index of the largest measured force."""
        return int(np.argmax(self.force_n))


def read_trace(
    path: Path, time_column: str = DEFAULT_TIME_COLUMN, force_column: str = DEFAULT_FORCE_COLUMN
) -> Trace:
    """Read a CSV with a header; raise :class:`UsageError` naming the file, row and column."""
    path = Path(path)
    try:
        with path.open(newline='', encoding='utf-8') as stream:
            reader = csv.DictReader(stream)
            header = reader.fieldnames or []
            for column, option in (
                (time_column, '--time-column'),
                (force_column, '--force-column'),
            ):
                if column not in header:
                    known = ', '.join(header) or 'none'
                    raise UsageError(f'{path}: no column {column!r} ({option}); columns: {known}')
            times, forces = [], []
            for number, row in enumerate(reader, start=1):
                times.append(_value(path, number, time_column, row.get(time_column)))
                forces.append(_value(path, number, force_column, row.get(force_column)))
    except (OSError, UnicodeDecodeError, csv.Error) as error:
        raise UsageError(f'{path}: cannot read the trace: {error}') from None
    if not times:
        raise UsageError(f'{path}: the trace has no data rows')
    return Trace(np.array(times), np.array(forces), source=str(path))


def _value(path: Path, number: int, column: str, text) -> float:
    try:
        value = float(text)
    except (TypeError, ValueError):
        raise UsageError(f'{path}: data row {number}: {column} {text!r} is not a number') from None
    if not math.isfinite(value):
        raise UsageError(f'{path}: data row {number}: {column} {text!r} is not finite')
    return value
