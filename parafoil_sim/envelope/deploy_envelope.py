"""``deploy_envelope``: the lowest safe deploy altitude over a grid of deployment conditions.

For a grid of deploy speeds and path angles (and optionally load masses), the lowest deploy
altitude above the ground at which the drop is fully open and within 1 deg of its steady
glide before touchdown (docs/outputs.md), plus ``--margin-m``: the chart a drop zone uses to
set a minimum release altitude. Every other model input is held, given as in
``simulate_opening``. Found on the batch by bracketing and bisection to 0.5 m
(:mod:`.search`). Writes ``envelope.json``, ``envelope.csv`` and ``envelope.png`` (a contour
map) under ``--out`` and prints a table.

Bad input (an option, a grid value out of its input's bounds, a cell whose wing loading is
out of bounds, an output directory that already holds results) gives a one-line message and
exit status 2 before anything is computed or written; an existing output is never
overwritten.
"""

import argparse
import json
import math
from pathlib import Path
import sys
from typing import Optional, Sequence

from ..cli import (
    add_out_option,
    ExitStatus,
    OneLineParser,
    option_name,
    progress_bar,
    refuse_results_dir,
    run_tool,
    UsageError,
)
from ..model.input_specs import check_descent_model, DESCENT_MODEL_DEFAULT
from ..model.outputs import GLIDE_BAND_DEG
from ..model.parameters import (
    DEFAULT_GLIDE_DURATION_S,
    GLIDE_DURATION_SPEC,
    InputSpec,
    OpeningInputs,
    SPECS_BY_NAME,
)
from ..model_options import add_descent_model_option, add_input_options, input_overrides, number
from ..result_files import write_csv, write_results_whole
from .search import altitude_ladder_m, Envelope, find_envelope, TOLERANCE_M

PROG = 'deploy_envelope'
RESULT_FILES = ('envelope.json', 'envelope.csv', 'envelope.png')
DEFAULT_SPEEDS_MPS = (30.0, 40.0, 50.0)
DEFAULT_ANGLES_DEG = (0.0, 15.0, 30.0)
#: The grid's inputs, each set by its list option instead of the single-value one.
GRID_OPTIONS = {
    'deploy_speed_mps': '--deploy-speeds-mps',
    'deploy_angle_deg': '--deploy-angles-deg',
    'load_mass_kg': '--load-masses-kg',
}
#: The margin added to every altitude found: at most the highest deploy altitude of the
#: model (its atmosphere ends there; 1e308 made the contour levels of the figure collapse).
MARGIN_SPEC = InputSpec(
    'margin_m',
    0.0,
    0.0,
    SPECS_BY_NAME['deploy_altitude_m'].upper,
    'm',
    'added to every altitude found',
)
#: The table's corner: what its rows and columns are.
CORNER = 'angle deg | speed m/s'
CSV_COLUMNS = ('load_mass_kg', 'deploy_speed_mps', 'deploy_angle_deg', 'min_altitude_m')


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``deploy_envelope``."""
    parser = OneLineParser(
        prog=PROG,
        description='The lowest deploy altitude at which the drop is fully open and within '
        f'{GLIDE_BAND_DEG:g} deg of its steady glide before touchdown, over a grid of deploy '
        'speeds and path angles (and load masses). Writes envelope.json, envelope.csv and '
        'envelope.png to --out and prints the table; existing outputs are never overwritten.',
    )
    grid = parser.add_argument_group('the grid')
    for name, flag, default in (
        ('deploy_speed_mps', '--deploy-speeds-mps', DEFAULT_SPEEDS_MPS),
        ('deploy_angle_deg', '--deploy-angles-deg', DEFAULT_ANGLES_DEG),
    ):
        spec = SPECS_BY_NAME[name]
        grid.add_argument(
            flag,
            default=','.join(f'{v:g}' for v in default),
            metavar='X,Y,...',
            help=f'{spec.description}, {spec.unit_label}, each in {spec.bound_text()} '
            '(default %(default)s)',
        )
    grid.add_argument(
        '--load-masses-kg',
        default=None,
        metavar='X,Y,...',
        help='load masses, kg (default: the one of --load-mass-kg)',
    )
    parser.add_argument(
        '--margin-m',
        default=f'{MARGIN_SPEC.default:g}',
        metavar='X',
        help=f'{MARGIN_SPEC.description}, m, in {MARGIN_SPEC.bound_text()} (default %(default)s)',
    )
    parser.add_argument(
        '--glide-duration-s',
        default=str(DEFAULT_GLIDE_DURATION_S),
        metavar='X',
        help='simulated time after full opening in which the glide must settle, s, in '
        f'{GLIDE_DURATION_SPEC.bound_text()} (default %(default)s)',
    )
    add_descent_model_option(parser, DESCENT_MODEL_DEFAULT, DESCENT_MODEL_DEFAULT)
    add_input_options(parser, 'model inputs held (defaults: the validation case)')
    add_out_option(parser, None)
    parser.add_argument('--no-progress', action='store_true', help='no progress bar on stderr')
    return parser


def parse_grid(name: str, option: str, text: str) -> tuple[float, ...]:
    """A comma-separated list of values of the model input ``name``, each within its bounds."""
    parts = [part.strip() for part in text.split(',')]
    if not parts or any(not part for part in parts):
        raise UsageError(f'{option} {text!r}: expected numbers separated by commas')
    values = tuple(SPECS_BY_NAME[name].check(number(name, part)) for part in parts)
    if len(set(values)) != len(values):
        raise UsageError(f'{option} {text!r}: a value appears twice')
    return values


def record(envelope: Envelope) -> dict:
    """The contents of ``envelope.json``."""
    grid = set(GRID_OPTIONS) | {'deploy_altitude_m'}
    return {
        'cells': [cell.as_dict() for cell in envelope.cells],
        'deploy_speeds_mps': list(envelope.speeds_mps),
        'deploy_angles_deg': list(envelope.angles_deg),
        'load_masses_kg': list(envelope.masses_kg),
        'held': {k: v for k, v in envelope.base.as_dict().items() if k not in grid},
        'margin_m': envelope.margin_m,
        'glide_duration_s': envelope.glide_duration_s,
        'glide_band_deg': GLIDE_BAND_DEG,
        'tolerance_m': TOLERANCE_M,
        'descent_model': envelope.descent_model,
        'criterion': 'lowest deploy altitude (plus margin_m) at which time_to_glide_s is '
        'defined: fully open and within glide_band_deg of atan((CA)_D,s / (CA)_L,s) from then '
        'to the end of the glide window, above the ground (docs/outputs.md)'
        + (
            '; rigid_body: the path angle of the centre of mass through the air, about the '
            "steady glide angle of the body's trim (docs/envelope.md)"
            if envelope.descent_model == 'rigid_body'
            else ''
        )
        + '; null: no altitude '
        f'up to {altitude_ladder_m(envelope.base.ground_altitude_m)[-1]:g} m does',
        'evaluations': envelope.evaluations,
        'seconds': envelope.seconds,
    }


def format_table(envelope: Envelope) -> str:
    """One block per load mass: path angles down, deploy speeds across, altitudes in m."""
    lines = []
    for mass in envelope.masses_kg:
        grid = envelope.altitude_grid(mass)
        lines.append(
            f'lowest deploy altitude (m), load {mass:g} kg, margin {envelope.margin_m:g} m'
        )
        lines.append(f'{CORNER:>22}' + ''.join(f'{speed:>9g}' for speed in envelope.speeds_mps))
        for i, angle in enumerate(envelope.angles_deg):
            cells = ''.join(f'{"-":>9}' if math.isnan(v) else f'{v:9.1f}' for v in grid[i])
            lines.append(f'{angle:>22g}{cells}')
    missing = sum(cell.min_altitude_m is None for cell in envelope.cells)
    if missing:
        lines.append(
            f'-: {missing} cell(s) reach no steady glide up to '
            f'{altitude_ladder_m(envelope.base.ground_altitude_m)[-1]:g} m above the ground '
            f'within the glide window; raise --glide-duration-s'
        )
    lines.append(
        f'{len(envelope.cells)} cells, {envelope.evaluations} drops, {envelope.seconds:.2f} s; '
        f'bisection to {TOLERANCE_M:g} m'
    )
    return '\n'.join(lines)


def write_results(out: Path, envelope: Envelope) -> None:
    """Write envelope.json, envelope.csv and envelope.png into ``out`` (created if needed).

    All three or none: they are written to a hidden folder first (:func:`write_results_whole`).
    """
    write_results_whole(out, lambda folder: _write_files(folder, envelope))


def _write_files(out: Path, envelope: Envelope) -> None:
    from .plots import envelope_figure

    (out / 'envelope.json').write_text(
        json.dumps(record(envelope), indent=2) + '\n', encoding='utf-8'
    )
    write_csv(
        out / 'envelope.csv',
        CSV_COLUMNS,
        (
            (c.load_mass_kg, c.deploy_speed_mps, c.deploy_angle_deg, c.min_altitude_m)
            for c in envelope.cells
        ),
    )
    envelope_figure(envelope, out / 'envelope.png')


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Console entry point; exit status 0 on success, 2 on bad input."""
    return run_tool(PROG, _run, build_parser().parse_args(argv))


def _run(args: argparse.Namespace) -> int:
    held = input_overrides(args)
    for name in ('deploy_speed_mps', 'deploy_angle_deg', 'deploy_altitude_m'):
        if name in held:
            instead = GRID_OPTIONS.get(name)
            why = f'use {instead}' if instead else 'it is what the envelope finds'
            raise UsageError(f'{option_name(name)} cannot be held here: {why}')
    if 'load_mass_kg' in held and args.load_masses_kg is not None:
        raise UsageError('give --load-mass-kg or --load-masses-kg, not both')
    speeds = parse_grid('deploy_speed_mps', '--deploy-speeds-mps', args.deploy_speeds_mps)
    angles = parse_grid('deploy_angle_deg', '--deploy-angles-deg', args.deploy_angles_deg)
    # the deploy altitude is what the envelope finds: any altitude over the ground stands in
    base = OpeningInputs.from_mapping(
        {'deploy_altitude_m': SPECS_BY_NAME['deploy_altitude_m'].upper, **held}
    )
    masses = (
        (base.load_mass_kg,)
        if args.load_masses_kg is None
        else parse_grid('load_mass_kg', '--load-masses-kg', args.load_masses_kg)
    )
    margin = MARGIN_SPEC.check(number(MARGIN_SPEC.name, args.margin_m))
    glide = GLIDE_DURATION_SPEC.check(number(GLIDE_DURATION_SPEC.name, args.glide_duration_s))
    descent_model = check_descent_model(args.descent_model)
    refuse_results_dir(args.out, RESULT_FILES)
    cells = len(speeds) * len(angles) * len(masses)
    # a bound on the drops: every rung of the ladder, then a bisection of the widest bracket
    rungs = altitude_ladder_m(base.ground_altitude_m)
    widest = max(b - a for a, b in zip((0.0, *rungs), rungs, strict=False))
    bar = progress_bar(
        cells * (len(rungs) + math.ceil(math.log2(widest / TOLERANCE_M))),
        PROG,
        disabled=args.no_progress,
    )
    try:
        envelope = find_envelope(
            speeds,
            angles,
            masses,
            base,
            margin_m=margin,
            glide_duration_s=glide,
            progress=bar.update if bar is not None else None,
            descent_model=descent_model,
        )
    finally:
        if bar is not None:
            bar.close()
    write_results(args.out, envelope)
    print(format_table(envelope))
    print(f'wrote {args.out}/ ({", ".join(RESULT_FILES)})')
    return ExitStatus.OK


if __name__ == '__main__':
    sys.exit(main())
