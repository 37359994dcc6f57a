"""Tables of drops: read a conditions YAML and run every row through the solver."""

from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Optional

from ..cli import read_yaml_file
from ..model.parameters import DEFAULT_GLIDE_DURATION_S, InputError, OpeningInputs
from ..model.solver import DropResult, simulate_drop

#: Summary figures printed for each row of a table, in order.


@dataclass(frozen=True)
class Condition:
    """One row of a conditions table: an id, a group label and validated inputs."""

    condition_id: int
    group: str
    inputs: OpeningInputs
    overrides: Mapping[str, float]


def load_conditions(path: Path, base: Optional[OpeningInputs] = None) -> list:
    """Read ``conditions:`` rows from a YAML file; inputs not given keep ``base``.

    Raises
    ------
    ConfigError
        If the file cannot be read, is not UTF-8 text or not YAML (one line).
    InputError
        If a row names an unknown input or a bad value; the message names the file, the row
        and the input.
    """
    base = OpeningInputs() if base is None else base
    document = read_yaml_file(Path(path), 'conditions table (YAML)')
    rows = document.get('conditions') if isinstance(document, dict) else None
    if not isinstance(rows, list) or not rows:
        raise InputError(f'{path}: expected a non-empty list under "conditions"')
    conditions = []
    for number, row in enumerate(rows, start=1):
        if not isinstance(row, dict):
            raise InputError(f'{path}: row {number} is not a mapping')
        values = dict(row)
        condition_id = values.pop('id', number)
        group = str(values.pop('group', 'all'))
        try:
            inputs = base.replace(**values)
        except InputError as error:
            raise InputError(f'{path}: condition {condition_id}: {error}') from None
        conditions.append(Condition(int(condition_id), group, inputs, values))
    return conditions


def run_conditions(
    conditions: list, glide_duration_s: float = DEFAULT_GLIDE_DURATION_S
) -> list[DropResult]:
    """Simulate every condition; returns the results in the same order."""
    return [simulate_drop(c.inputs, glide_duration_s=glide_duration_s) for c in conditions]
