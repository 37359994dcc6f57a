"""The guided descent's two CSV inputs: a brake schedule and a wind profile.

A brake schedule has the columns ``time_s``, ``left``, ``right`` (each row holds until the
next); a wind profile ``altitude_m``, ``east_mps``, ``north_mps`` (linear between rows). A
file with a missing column, a cell that is not a number or a row that breaks a rule is
refused with an :class:`~parafoil_sim.model.parameters.InputError` that names the file, the
row and the rule, as is a file of more rows than its limit (:data:`MAX_BRAKE_ROWS`,
:data:`MAX_WIND_PROFILE_ROWS`) or with a cell the csv module cannot read.
``simulate_opening`` (``--brakes``, ``--wind-profile``) and ``landing_dispersion``
(``wind_profile`` of its configuration) read them here.
"""

import csv
import math
from pathlib import Path

from .model.guided import BrakeSchedule, WindProfile
from .model.parameters import InputError

#: The most rows of a brake schedule file: a 10 Hz command held for 1000 s. The solver
#: integrates each row's span on its own, about 2 ms a row (10 000 rows: 21 s on the 2-core
#: machine; 10^6 ran past 180 s).
MAX_BRAKE_ROWS = 10_000
#: The most rows of a wind-profile file: one every 20 m up to the model's 20 km (a sounding
#: reports tens to hundreds of levels). The wind's gradient jumps at every row, where the
#: solver stops and watches every row again (1000 rows: 8 s a drop; 10^6 ran past 180 s).
MAX_WIND_PROFILE_ROWS = 1_000


def read_columns(
    path: Path, columns: tuple[str, ...], max_rows: int, what: str
) -> list[tuple[float, ...]]:
    """The rows of a CSV with a header holding ``columns``, as floats; refused by name.

    A file of more than ``max_rows`` rows (``what`` it is) is refused when the next row is
    read, as is a cell the csv module cannot read (one of more than 131 072 characters).
    """
    try:
        with Path(path).open(newline='') as stream:
            reader = csv.DictReader(stream)
            try:
                return _rows(path, reader, columns, max_rows, what)
            except csv.Error as error:
                raise InputError(f'{path}, line {reader.line_num}: {error}') from None
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f'{path}: cannot be read ({error})') from None


def _rows(path, reader, columns, max_rows, what) -> list[tuple[float, ...]]:
    missing = [c for c in columns if c not in (reader.fieldnames or ())]
    if missing:
        raise InputError(f'{path}: no column {missing[0]!r} (needs {", ".join(columns)})')
    rows = []
    for k, row in enumerate(reader, start=2):
        if len(rows) == max_rows:
            raise InputError(f'{path}: more than {max_rows} rows, the most a {what} takes')
        values = []
        for c in columns:
            try:
                value = float(row[c])
            except (TypeError, ValueError):
                message = f'{path}, line {k}: {c} = {_cell(row[c])} is not a number'
                raise InputError(message) from None
            if not math.isfinite(value):
                raise InputError(f'{path}, line {k}: {c} = {value} is not finite')
            values.append(value)
        rows.append(tuple(values))
    if not rows:
        raise InputError(f'{path}: no rows')
    return rows


def _cell(text) -> str:
    """A cell as it reads in a refusal: its repr, cut to 40 characters."""
    shown = repr(text)
    return shown if len(shown) <= 40 else shown[:37] + '...'


def read_brakes(path: Path) -> BrakeSchedule:
    """The brake schedule of ``--brakes``."""
    rows = read_columns(path, ('time_s', 'left', 'right'), MAX_BRAKE_ROWS, 'brake schedule')
    try:
        return BrakeSchedule(*zip(*rows, strict=True))
    except InputError as error:
        raise InputError(f'{path}: {error}') from None


def read_wind_profile(path: Path) -> WindProfile:
    """The wind profile of ``--wind-profile``."""
    rows = read_columns(
        path, ('altitude_m', 'east_mps', 'north_mps'), MAX_WIND_PROFILE_ROWS, 'wind profile'
    )
    try:
        return WindProfile(*zip(*rows, strict=True))
    except InputError as error:
        raise InputError(f'{path}: {error}') from None
