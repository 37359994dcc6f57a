"""The guided descent's two CSV inputs: a brake schedule and a wind profile.

A brake schedule has the columns ``time_s``, ``left``, ``right`` (each row holds until the
next); a wind profile ``altitude_m``, ``east_mps``, ``north_mps`` (linear between rows). A
file with a missing column, a cell that is not a number or a row that breaks a rule is
refused with an :class:`~parafoil_sim.model.parameters.InputError` that names the file, the
row and the rule. ``simulate_opening`` (``--brakes``, ``--wind-profile``) and
``landing_dispersion`` (``wind_profile`` of its configuration) read them here.
"""

import csv
import math
from pathlib import Path

from .model.guided import BrakeSchedule, WindProfile
from .model.parameters import InputError


def read_columns(path: Path, columns: tuple[str, ...]) -> list[tuple[float, ...]]:
    """The rows of a CSV with a header holding ``columns``, as floats; refused by name."""
    try:
        with Path(path).open(newline='') as stream:
            reader = csv.DictReader(stream)
            missing = [c for c in columns if c not in (reader.fieldnames or ())]
            if missing:
                raise InputError(f'{path}: no column {missing[0]!r} (needs {", ".join(columns)})')
            rows = []
            for k, row in enumerate(reader, start=2):
                values = []
                for c in columns:
                    try:
                        value = float(row[c])
                    except (TypeError, ValueError):
                        message = f'{path}, line {k}: {c} = {row[c]!r} is not a number'
                        raise InputError(message) from None
                    if not math.isfinite(value):
                        raise InputError(f'{path}, line {k}: {c} = {value} is not finite')
                    values.append(value)
                rows.append(tuple(values))
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f'{path}: cannot be read ({error})') from None
    if not rows:
        raise InputError(f'{path}: no rows')
    return rows


def read_brakes(path: Path) -> BrakeSchedule:
    """The brake schedule of ``--brakes``."""
    rows = read_columns(path, ('time_s', 'left', 'right'))
    try:
        return BrakeSchedule(*zip(*rows, strict=True))
    except InputError as error:
        raise InputError(f'{path}: {error}') from None


def read_wind_profile(path: Path) -> WindProfile:
    """The wind profile of ``--wind-profile``."""
    rows = read_columns(path, ('altitude_m', 'east_mps', 'north_mps'))
    try:
        return WindProfile(*zip(*rows, strict=True))
    except InputError as error:
        raise InputError(f'{path}: {error}') from None
