"""simulate_opening: one drop, or a table of drops, offline (no ROS graph).

Every model input is an option named like the parameter (``--load-mass-kg 200``). Bad input
is refused with a message naming the input and exit status 2, before any file is written.
"""

import argparse
import csv
import json
import math
from pathlib import Path
import sys
from typing import Optional, Sequence

from ..model.parameters import INPUT_SPECS, InputError, OpeningInputs
from ..model.solver import DEFAULT_GLIDE_DURATION_S, simulate_drop, SolverError
from .conditions import load_conditions, run_conditions, TABLE_FIGURES

EXIT_BAD_INPUT = 2
SERIES_COLUMNS = (
    'time_s',
    'velocity_mps',
    'path_angle_rad',
    'altitude_m',
    'downrange_m',
    'acceleration_mps2',
    'opening_force_n',
    'stage',
)


def option_name(input_name: str) -> str:
    """Command-line option of a model input: ``load_mass_kg`` -> ``--load-mass-kg``."""
    return '--' + input_name.replace('_', '-')


def build_parser() -> argparse.ArgumentParser:
    """The argument parser; its options come from the model's input list."""
    parser = argparse.ArgumentParser(
        prog='simulate_opening',
        description='Simulate the opening of a ram-air parafoil offline. Defaults are the '
        "paper's validation case.",
    )
    model = parser.add_argument_group('model inputs (defaults: the validation case)')
    for spec in INPUT_SPECS:
        model.add_argument(
            option_name(spec.name),
            dest=spec.name,
            type=str,
            default=None,
            metavar='X',
            help=f'{spec.description}, {spec.unit_label}, {spec.bound_text()} '
            f'(default {spec.default:g})',
        )
    parser.add_argument(
        '--glide-duration-s',
        type=str,
        default=str(DEFAULT_GLIDE_DURATION_S),
        metavar='X',
        help='simulated time after full opening, s (default %(default)s)',
    )
    parser.add_argument('--json', action='store_true', help='print the summary as JSON')
    parser.add_argument(
        '--csv',
        type=Path,
        metavar='FILE',
        help='write the time series (or the table with --conditions) as CSV',
    )
    parser.add_argument(
        '--plot',
        type=Path,
        metavar='FILE',
        help='write a PNG figure (with --conditions: one per group, FILE_<group>.png)',
    )
    parser.add_argument(
        '--conditions',
        type=Path,
        metavar='FILE.yaml',
        help='run a table of drops (e.g. config/paper_conditions.yaml)',
    )
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Console entry point; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        glide_s = _glide_duration(args.glide_duration_s)
        overrides = {s.name: getattr(args, s.name) for s in INPUT_SPECS}
        overrides = {k: _number(k, v) for k, v in overrides.items() if v is not None}
        inputs = OpeningInputs.from_mapping(overrides)
        for path in (args.csv, args.plot):
            _check_writable(path)
        if args.conditions is not None:
            return _run_table(args, inputs, glide_s)
        result = simulate_drop(inputs, glide_duration_s=glide_s)
    except InputError as error:
        print(f'simulate_opening: error: {error}', file=sys.stderr)
        return EXIT_BAD_INPUT
    except SolverError as error:
        print(f'simulate_opening: solver failed: {error}', file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(_jsonable({'inputs': inputs.as_dict(), **result.summary}), indent=2))
    else:
        print(_summary_text(result.summary))
    if args.csv is not None:
        _write_csv(
            args.csv,
            SERIES_COLUMNS,
            zip(*(getattr(result, c) for c in SERIES_COLUMNS), strict=True),
        )
    if args.plot is not None:
        from .plots import plot_drop

        plot_drop(result, args.plot)
        print(f'plot written to {args.plot}', file=sys.stderr)
    return 0


def _run_table(args, base: OpeningInputs, glide_s: float) -> int:
    conditions = load_conditions(args.conditions, base)
    results = run_conditions(conditions, glide_duration_s=glide_s)
    varied = sorted({k for c in conditions for k in c.overrides})
    header = ['id', 'group', *varied, *TABLE_FIGURES]
    rows = [
        [
            c.condition_id,
            c.group,
            *(c.inputs.as_dict()[k] for k in varied),
            *(r.summary[f] for f in TABLE_FIGURES),
        ]
        for c, r in zip(conditions, results, strict=True)
    ]
    if args.json:
        print(
            json.dumps([_jsonable(dict(zip(header, row, strict=True))) for row in rows], indent=2)
        )
    else:
        print(_table_text(header, rows))
    if args.csv is not None:
        _write_csv(args.csv, header, rows)
    if args.plot is not None:
        from .plots import group_plot_path, plot_group

        for group in dict.fromkeys(c.group for c in conditions):
            members = [i for i, c in enumerate(conditions) if c.group == group]
            changing = [
                k for k in varied if len({conditions[i].inputs.as_dict()[k] for i in members}) > 1
            ]
            path = group_plot_path(args.plot, group)
            plot_group(
                [results[i] for i in members],
                (changing or varied)[0],
                path,
                title=f'conditions {conditions[members[0]].condition_id}-'
                f'{conditions[members[-1]].condition_id}: {group}',
            )
            print(f'plot written to {path}', file=sys.stderr)
    return 0


def _number(name: str, text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise InputError(f'{name} = {text!r} is not a number') from None


def _glide_duration(text: str) -> float:
    value = _number('glide_duration_s', text)
    if not (math.isfinite(value) and value >= 0.0):
        raise InputError(f'glide_duration_s = {value} must be finite and >= 0 s')
    return value


def _check_writable(path: Optional[Path]) -> None:
    if path is None:
        return
    parent = path.resolve().parent
    if not parent.is_dir():
        raise InputError(f'output directory {parent} does not exist')
    if path.is_dir():
        raise InputError(f'output {path} is a directory')


def _write_csv(path: Path, header, rows) -> None:
    tmp = path.with_name(path.name + '.tmp')
    with tmp.open('w', newline='') as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        for row in rows:
            writer.writerow([_cell(v) for v in row])
    tmp.replace(path)
    print(f'CSV written to {path}', file=sys.stderr)


def _cell(value):
    return f'{value:.9g}' if isinstance(value, float) else value


def _jsonable(values: dict) -> dict:
    return {k: (float(v) if hasattr(v, 'dtype') else v) for k, v in values.items()}


def _summary_text(summary: dict) -> str:
    width = max(len(k) for k in summary)
    lines = []
    for key, value in summary.items():
        text = f'{value:.6g}' if isinstance(value, float) else str(value)
        lines.append(f'{key:<{width}}  {text}')
    return '\n'.join(lines)


def _table_text(header, rows) -> str:
    cells = [[_cell(v) if not isinstance(v, float) else f'{v:.6g}' for v in r] for r in rows]
    widths = [max(len(str(h)), *(len(str(r[i])) for r in cells)) for i, h in enumerate(header)]
    lines = ['  '.join(f'{h:>{w}}' for h, w in zip(header, widths, strict=True))]
    lines += ['  '.join(f'{v!s:>{w}}' for v, w in zip(r, widths, strict=True)) for r in cells]
    return '\n'.join(lines)


if __name__ == '__main__':
    sys.exit(main())
