"""What the offline command lines share: model inputs as options, numbers, CSV cells.

Every model input of :data:`INPUT_SPECS` becomes an option named like it
(``--load-mass-kg``), read as text so that the model's own check names the input in its
message (``load_mass_kg = 'two' is not a number``).
"""

import argparse
import csv
from pathlib import Path
from typing import Any, Iterable, Mapping

from ..cli import option_name
from ..model.parameters import INPUT_SPECS, InputError


def add_input_options(parser: argparse.ArgumentParser, title: str, help_suffix: str = '') -> None:
    """Add one ``--name X`` option per model input, in a group called ``title``."""
    group = parser.add_argument_group(title)
    for spec in INPUT_SPECS:
        group.add_argument(
            option_name(spec.name),
            dest=spec.name,
            type=str,
            default=None,
            metavar='X',
            help=f'{spec.description}, {spec.unit_label}, {spec.bound_text()} '
            f'(default {spec.default:g}){help_suffix}',
        )


def number(name: str, text: str) -> float:
    """``text`` as a float, or :class:`InputError` naming ``name``."""
    try:
        return float(text)
    except (TypeError, ValueError):
        raise InputError(f'{name} = {text!r} is not a number') from None


def input_overrides(args: argparse.Namespace) -> dict[str, float]:
    """The model inputs given on the command line, as numbers (not yet bound-checked)."""
    given = {s.name: getattr(args, s.name) for s in INPUT_SPECS}
    return {name: number(name, text) for name, text in given.items() if text is not None}


def cell(value: Any) -> Any:
    """A CSV cell: floats to 9 significant digits, None blank."""
    if value is None:
        return ''
    return f'{value:.9g}' if isinstance(value, float) else value


def write_csv(path: Path, header: Iterable[str], rows: Iterable[Iterable[Any]]) -> None:
    """Write a CSV through a temporary file in the same folder, renamed when complete."""
    path = Path(path)
    tmp = path.with_name(path.name + '.tmp')
    try:
        with tmp.open('w', newline='') as stream:
            writer = csv.writer(stream)
            writer.writerow(list(header))
            for row in rows:
                writer.writerow([cell(v) for v in row])
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def jsonable(values: Mapping[str, Any]) -> dict[str, Any]:
    """Convert numpy scalars to Python floats, for ``json.dumps``."""
    return {k: (float(v) if hasattr(v, 'dtype') else v) for k, v in values.items()}
