"""simulate_opening: one drop, or a table of drops, offline (no ROS graph).

Every model input is an option named like the parameter (``--load-mass-kg 200``). Bad input
is refused with a message naming the input and exit status 2, before any file is written;
an existing output file is never overwritten (:func:`parafoil_sim.cli.refuse_existing_outputs`).
Beside the model's peak it prints Pflanz's hand estimate for the same inputs
(:mod:`.pflanz`).
"""

import argparse
import json
import math
from pathlib import Path
import sys
from typing import Any, Optional, Sequence

import numpy as np

from ..cli import ConfigError, ExitStatus, OneLineParser, refuse_existing_outputs, UsageError
from ..model import compiled
from ..model.dynamics import snatch_tension_n, SnatchConstants, Stage
from ..model.guided_solver import solve_guided
from ..model.input_specs import check_descent_model, DESCENT_MODEL_DEFAULT
from ..model.parameters import GLIDE_DURATION_SPEC, InputError, OpeningInputs
from ..model.rigid_stepper import RigidBodySample
from ..model.solver import simulate_drop, SolverError
from ..model.solver_outputs import solver_outputs
from ..model.stepper import DropSample
from ..model_options import add_descent_model_option, add_input_options, input_overrides, number
from ..result_files import jsonable, write_csv
from ..sensors.landing import landing_summary
from ..sensors.telemetry import Telemetry, TELEMETRY_COLUMNS
from .body_flight import BODY_COLUMNS, BodyColumns, FinalMotion, fly_plant, PlantFlight
from .conditions import load_conditions, run_conditions
from .guided_options import (
    add_guided_options,
    final_figures,
    guided_brakes,
    guided_setup,
    landing_keys,
)
from .pflanz import pflanz_estimate

PROG = 'simulate_opening'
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
#: Figures of each row of a conditions table, in order. t_f1_s / t_f2_s are blank (null)
#: for a drop that touched down before reaching them.
TABLE_COLUMNS = (
    'peak_force_n',
    'peak_time_s',
    'peak_stage',
    't_f1_s',
    't_f2_s',
    'landed',
    'pflanz_peak_force_n',
    'pflanz_x1',
)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser; its options come from the model's input list."""
    parser = OneLineParser(
        prog=PROG,
        description='Simulate the opening of a ram-air parafoil offline. Defaults are the '
        "paper's validation case. Existing output files are never overwritten.",
    )
    add_input_options(parser, 'model inputs (defaults: the validation case)')
    add_guided_options(parser)
    add_descent_model_option(parser, DESCENT_MODEL_DEFAULT, DESCENT_MODEL_DEFAULT)
    parser.add_argument(
        '--glide-duration-s',
        type=str,
        default=str(GLIDE_DURATION_SPEC.default),
        metavar='X',
        help=f'simulated time after full opening, s, {GLIDE_DURATION_SPEC.bound_text()}'
        ' (default %(default)s)',
    )
    parser.add_argument('--json', action='store_true', help='print the summary as JSON')
    parser.add_argument(
        '--csv',
        type=Path,
        metavar='FILE',
        help='write the time series (or the table with --conditions) as CSV; must not exist',
    )
    parser.add_argument(
        '--plot',
        type=Path,
        metavar='FILE',
        help='write a PNG figure (with --conditions: one per group, FILE_<group>.png); '
        'must not exist',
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
    args = build_parser().parse_args(argv)
    try:
        glide_s = _glide_duration(args.glide_duration_s)
        rigid = check_descent_model(args.descent_model) == 'rigid_body'
        inputs = OpeningInputs.from_mapping(input_overrides(args))
        if args.conditions is not None:
            if rigid:
                raise UsageError(
                    '--conditions tabulates the opening, the same in both descent models: '
                    '--descent-model rigid_body is for one drop'
                )
            conditions = load_conditions(args.conditions, inputs)
            refuse_existing_outputs([args.csv, *_group_plot_paths(args.plot, conditions)])
            return _run_table(args, conditions, glide_s)
        guided, brakes, position, target = guided_setup(args)
        if args.guided:  # the reference law's commands, flown again open loop below
            brakes = guided_brakes(inputs, guided, position, target, glide_s, args.descent_model)
        refuse_existing_outputs([args.csv, args.plot])
        # one drop: cheaper uncompiled than numba's start-up (the validation drop's guided
        # flight: 55 ms plain, against 0.6 s or more to load the compiled model)
        plain = compiled.plain_python()
        result = simulate_drop(inputs, glide_duration_s=glide_s, engine=plain)
        outputs = solver_outputs(result, glide_duration_s=glide_s)
        body = None
        if rigid:  # the flight loop's plant, a tick on each row of the solver's output
            body = fly_plant(
                inputs, position, guided, brakes, glide_s, _output_step_s(result), 'rigid_body'
            )
            if not isinstance(body.final, RigidBodySample):
                body = None  # landed while opening: the drop is the point mass's alone
        flight = None
        if body is None:
            flight = solve_guided(inputs, guided, brakes, glide_s, engine=plain)
    except (InputError, UsageError, ConfigError) as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    except (SolverError, FloatingPointError) as error:
        print(f'{PROG}: solver failed: {error}', file=sys.stderr)
        return ExitStatus.FAILED
    telemetry = Telemetry(inputs, position, guided)
    # the summary, then every drop output (docs/outputs.md; the shared keys are equal)
    summary = {
        **result.summary.as_dict(),
        **outputs.as_dict(),
        **pflanz_estimate(inputs).as_dict(),
    }
    if body is not None:
        summary.update(_body_finals(body, target))
    else:
        if not _vertical_plane(brakes, guided):
            summary.update(final_figures(flight))
        summary.update(landing_keys(flight, telemetry, target))
        summary.update(FinalMotion.of_point_mass(flight).as_dict())
    if args.json:
        print(json.dumps(jsonable({'inputs': inputs.as_dict(), **summary}), indent=2))
    else:
        print(summary_text(summary))
    if args.csv is not None:
        if body is not None:
            write_csv(args.csv, *_body_rows(body))
        else:
            write_csv(args.csv, *_series_rows(result, flight, telemetry, brakes, guided))
        print(f'CSV written to {args.csv}', file=sys.stderr)
    if args.plot is not None:
        from .plots import plot_drop

        plot_drop(result, args.plot, flight=flight, outputs=outputs, body=body)
        print(f'plot written to {args.plot}', file=sys.stderr)
    return ExitStatus.OK


#: The guided descent's columns of ``--csv``.
GUIDED_COLUMNS = ('heading_deg', 'bank_deg', 'left_brake', 'right_brake')
#: The line force at the load, F_k + T with T the snatch's tension (docs/model.md), N.
LINE_FORCE_COLUMN = 'line_force_n'
#: Every column of ``--csv`` for one drop, in order (the body's: :mod:`.body_flight`).
CSV_COLUMNS = (
    SERIES_COLUMNS + TELEMETRY_COLUMNS + GUIDED_COLUMNS + (LINE_FORCE_COLUMN,) + BODY_COLUMNS
)


def _output_step_s(result) -> float:
    """The solver's output step (the step of ``--csv``'s rows), s."""
    return float(result.time_s[1] - result.time_s[0]) if len(result.time_s) > 1 else 0.005


def _body_finals(body: PlantFlight, target) -> dict[str, Any]:
    """The summary's end-of-drop keys from the rigid body's flight (rigid_body.md).

    The ``final_*`` keys are the centre of mass O's, the heading its yaw; ``landing`` is the
    load's (None for a drop that did not land).
    """
    final = body.final
    landing = None
    if body.landed:
        landing = landing_summary(body.flight.telemetry, final, target).as_dict()
    return {
        'final_time_s': float(final.time_s),
        'final_speed_mps': final.velocity_mps,
        'final_path_angle_deg': math.degrees(final.path_angle_rad),
        'final_altitude_m': final.altitude_m,
        'landed': body.landed,
        'landing': landing,
        'final_heading_deg': math.degrees(final.yaw_rad) % 360.0,
        'final_east_m': final.east_m,
        'final_north_m': final.north_m,
        **FinalMotion.of_body(final).as_dict(),
    }


def _body_rows(body: PlantFlight):
    """Header and rows of ``--csv`` from the flight loop's ticks (the rigid body's drop).

    Every column comes from the one flight: the state (O after full opening), the
    instruments' truth at the load, the body's columns (empty up to full opening).
    """
    snatch = SnatchConstants.from_inputs(body.flight.inputs)
    rows = []
    for step in body.steps:
        s, truth = step.sample, step.truth
        t = float(s.time_s)
        rows.append(
            [t, s.velocity_mps, s.path_angle_rad, s.altitude_m, s.downrange_m,
             s.acceleration_mps2, s.opening_force_n, int(s.stage),
             *(getattr(truth, c) for c in TELEMETRY_COLUMNS), truth.heading_deg,
             truth.bank_deg, truth.left_brake, truth.right_brake,
             s.opening_force_n + snatch_tension_n(t, snatch), *BodyColumns.of(s).values()]
        )  # fmt: skip
    return CSV_COLUMNS, rows


def _state(result, k: int) -> DropSample:
    """Row ``k`` of the solver's series as a stepper-like state."""
    return DropSample(
        float(result.time_s[k]),
        float(result.velocity_mps[k]),
        float(result.path_angle_rad[k]),
        float(result.altitude_m[k]),
        float(result.downrange_m[k]),
        float(result.acceleration_mps2[k]),
        float(result.opening_force_n[k]),
        Stage(int(result.stage[k])),
        False,
    )


def _vertical_plane(brakes, guided) -> bool:
    """True without a brake schedule or a wind profile: the flight of today's solver."""
    return not brakes.time_s and not len(guided.wind_profile)


def _series_rows(result, flight, telemetry, brakes, guided):
    """Header and rows of ``--csv``: the drop's series, its telemetry and the guided columns.

    In the vertical plane (no brake schedule, no wind profile) the series are the solver's,
    as before; otherwise every column comes from the guided flight at the same times (up to
    its end), so speed, angles, force and position belong to one flight.
    """
    vertical_plane = _vertical_plane(brakes, guided)
    times = result.time_s
    if not vertical_plane:  # the guided flight's own window, on the solver's output step
        step = _output_step_s(result)
        times = sorted({*np.arange(0.0, flight.end_s, step).tolist(), flight.end_s})
    header = CSV_COLUMNS
    empty = BodyColumns().values()  # the point mass has no body of its own
    snatch = SnatchConstants.from_inputs(result.inputs)
    rows = []
    for k, t in enumerate(times):
        sample = flight.sample(float(t))
        truth = telemetry.sample(sample if not vertical_plane else _state(result, k))
        if vertical_plane:
            series = [getattr(result, c)[k] for c in SERIES_COLUMNS]
        else:
            series = [t, sample.velocity_mps, sample.path_angle_rad, sample.altitude_m,
                      sample.downrange_m, sample.acceleration_mps2, sample.opening_force_n,
                      int(sample.stage)]  # fmt: skip
        rows.append(
            [*series, *(getattr(truth, c) for c in TELEMETRY_COLUMNS), truth.heading_deg,
             truth.bank_deg, truth.left_brake, truth.right_brake,
             series[6] + snatch_tension_n(float(t), snatch), *empty]
        )  # fmt: skip
    return header, rows


def table_row(result: Any) -> dict[str, Any]:
    """The figures of :data:`TABLE_COLUMNS` for one drop (None where it never got there)."""
    s = result.summary.as_dict()
    end = s['final_time_s']
    row = {name: s.get(name) for name in TABLE_COLUMNS}
    row['landed'] = bool(s['landed'])
    for kink in ('t_f1_s', 't_f2_s'):
        # touched down before this kink: the drop never reached it (a reefed drop landed
        # while reefed has no t_f2 at all)
        if s[kink] is None or s[kink] > end:
            row[kink] = None
    pflanz = pflanz_estimate(result.inputs)
    row['pflanz_peak_force_n'] = pflanz.peak_force_n
    row['pflanz_x1'] = pflanz.x1
    return row


def _group_plot_paths(plot: Optional[Path], conditions: list) -> list:
    if plot is None:
        return []
    from .plots import group_plot_path

    return [group_plot_path(plot, g) for g in dict.fromkeys(c.group for c in conditions)]


def _run_table(args, conditions: list, glide_s: float) -> int:
    results = run_conditions(conditions, glide_duration_s=glide_s)
    varied = sorted({k for c in conditions for k in c.overrides})
    header = ['id', 'group', *varied, *TABLE_COLUMNS]
    rows = []
    for c, r in zip(conditions, results, strict=True):
        figures = table_row(r)
        values = c.inputs.as_dict()
        rows.append([c.condition_id, c.group, *(values[k] for k in varied), *figures.values()])
    if args.json:
        records = [jsonable(dict(zip(header, row, strict=True))) for row in rows]
        print(json.dumps(records, indent=2))
    else:
        print(table_text(header, rows))
    if args.csv is not None:
        write_csv(args.csv, header, rows)
        print(f'CSV written to {args.csv}', file=sys.stderr)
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
    return ExitStatus.OK


def _glide_duration(text: str) -> float:
    return GLIDE_DURATION_SPEC.check(number('glide_duration_s', text))


def _text(value: Any) -> str:
    if value is None:
        return '-'
    return f'{value:.6g}' if isinstance(value, float) else str(value)


def summary_text(summary: dict) -> str:
    """The summary as aligned ``name  value`` lines, Pflanz's estimate beside the peak."""
    width = max(len(k) for k in summary)
    lines = [f'{key:<{width}}  {_text(value)}' for key, value in summary.items()]
    ratio = summary['peak_force_n'] / summary['pflanz_peak_force_n']
    lines.append(
        f'model peak / Pflanz peak = {ratio:.3f} (Pflanz: no gravity, no path angle, '
        'constant density, drag area to (CA)_D,2 over t_f1)'
    )
    return '\n'.join(lines)


def table_text(header, rows) -> str:
    """Rows as a right-aligned plain-text table; None shows as '-'."""
    cells = [[_text(v) for v in r] for r in rows]
    widths = [max(len(str(h)), *(len(r[i]) for r in cells)) for i, h in enumerate(header)]
    lines = ['  '.join(f'{h:>{w}}' for h, w in zip(header, widths, strict=True))]
    lines += ['  '.join(f'{v:>{w}}' for v, w in zip(r, widths, strict=True)) for r in cells]
    return '\n'.join(lines)


if __name__ == '__main__':
    sys.exit(main())
