"""``calibrate_opening``: fit model inputs to a measured opening force trace or peak.

A thin shell over :mod:`.fit`: ``--trace FILE.csv`` fits the force over the trace's times,
``--target-peak-force-n F --target-peak-time-s T`` fits the model's peak to one measured
peak. ``--fit`` names the inputs to fit (default ``inflation_exponent,lambda_initial``);
every other model input is an option, held fixed. Bad input (a missing column, times that
do not increase, NaN, fewer points than fitted inputs, an unknown or fixed-and-fitted input,
a target no inputs inside the bounds reach) is one line on stderr and exit status 2 with no
file written; a fit that does not converge is exit status 1 with its best point and why.
"""

import argparse
import json
from pathlib import Path
import sys
from typing import Optional, Sequence

from ..cli import ExitStatus, OneLineParser, refuse_existing_outputs, UsageError
from ..model.parameters import InputError, OpeningInputs
from ..model.solver import SolverError
from ..model_options import add_input_options, input_overrides, number
from .fit import (
    DEFAULT_FIT,
    DEFAULT_MAX_EVALUATIONS,
    fit_peak,
    fit_trace,
    FitResult,
    not_converged_message,
)
from .trace import DEFAULT_FORCE_COLUMN, DEFAULT_TIME_COLUMN, read_trace, Trace

PROG = 'calibrate_opening'


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``calibrate_opening``."""
    parser = OneLineParser(
        prog=PROG,
        description='Fit model inputs to a measured opening: a force trace (least squares '
        'over its times, with standard errors) or one measured peak force and time.',
    )
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument(
        '--trace', type=Path, metavar='FILE.csv', help='measured trace: CSV with a header'
    )
    source.add_argument(
        '--target-peak-force-n', type=str, metavar='F', help='measured peak force, N'
    )
    parser.add_argument(
        '--target-peak-time-s', type=str, metavar='T', help='time of the measured peak, s'
    )
    parser.add_argument(
        '--time-column',
        default=DEFAULT_TIME_COLUMN,
        help='trace column of the time since line stretch, s (default %(default)s)',
    )
    parser.add_argument(
        '--force-column',
        default=DEFAULT_FORCE_COLUMN,
        help='trace column of the measured force, N (default %(default)s)',
    )
    parser.add_argument(
        '--fit',
        default=','.join(DEFAULT_FIT),
        metavar='NAME,NAME,...',
        help='model inputs to fit, each kept inside its bounds (default %(default)s)',
    )
    parser.add_argument(
        '--max-evaluations',
        type=int,
        default=DEFAULT_MAX_EVALUATIONS,
        metavar='N',
        help='largest number of least-squares function evaluations (default %(default)s)',
    )
    parser.add_argument('--json', action='store_true', help='print the result as one JSON object')
    parser.add_argument(
        '--plot',
        type=Path,
        metavar='FILE',
        help='write a PNG: the measurement, the fitted and the uncalibrated model',
    )
    add_input_options(
        parser, 'model inputs held fixed (defaults: the validation case)', '; not with --fit'
    )
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Console entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    try:
        result = _fit(args)
    except (UsageError, InputError) as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    except SolverError as error:
        print(f'{PROG}: the model failed: {error}', file=sys.stderr)
        return ExitStatus.FAILED
    if args.json:
        print(json.dumps(result.as_dict(), indent=2))
    else:
        print(format_result(result))
    if not result.converged:
        best = result.fitted
        print(
            not_converged_message(PROG, result.message, best, result.evaluations), file=sys.stderr
        )
        return ExitStatus.FAILED
    if args.plot is not None:
        from .plots import plot_fit

        plot_fit(result, args.plot, trace=getattr(args, 'trace_data', None))
        print(f'plot written to {args.plot}', file=sys.stderr)
    return ExitStatus.OK


def _fit(args: argparse.Namespace) -> FitResult:
    held = input_overrides(args)
    start = OpeningInputs.from_mapping(held)
    names = _fit_names(args.fit, held)
    if args.max_evaluations < 1:
        raise UsageError(f'--max-evaluations {args.max_evaluations} must be >= 1')
    refuse_existing_outputs([args.plot])
    if args.trace is not None:
        if args.target_peak_time_s is not None:
            raise UsageError('--target-peak-time-s goes with --target-peak-force-n, not --trace')
        trace: Trace = read_trace(args.trace, args.time_column, args.force_column)
        args.trace_data = trace
        return fit_trace(trace, names, start, args.max_evaluations)
    if args.target_peak_time_s is None:
        raise UsageError('--target-peak-force-n needs --target-peak-time-s')
    force = number('--target-peak-force-n', args.target_peak_force_n)
    when = number('--target-peak-time-s', args.target_peak_time_s)
    return fit_peak(force, when, names, start, args.max_evaluations)


def _fit_names(text: str, held: dict) -> tuple[str, ...]:
    from .fit import check_fit_names

    return check_fit_names([part.strip() for part in text.split(',') if part.strip()], held)


def format_result(result: FitResult) -> str:
    """The fit as text: each input with its standard error, the peaks, the evaluations."""
    lines = []
    start = result.start.as_dict()
    errors = result.standard_errors or {}
    for name, value in result.fitted.items():
        error = errors.get(name)
        spread = f' +- {error:.3g}' if error is not None else ''
        lines.append(f'{name} = {value:.6g}{spread} (uncalibrated {start[name]:g})')
    if result.residual_rms_n is not None:
        lines.append(f'residual rms {result.residual_rms_n:.4g} N')
    lines.append(
        f'model peak {result.peak_force_n:.1f} N at {result.peak_time_s:.4f} s; measured '
        f'{result.measured_peak_force_n:.1f} N at {result.measured_peak_time_s:.4f} s'
    )
    state = 'converged' if result.converged else 'NOT converged'
    lines.append(f'{state} after {result.evaluations} model evaluations: {result.message}')
    if result.standard_errors is None:
        lines.append(
            f'{len(result.names)} inputs fitted to 2 numbers: no residual, no standard errors; '
            'a demonstration that the model can carry the peak, not a validation'
        )
    return '\n'.join(lines)


if __name__ == '__main__':
    sys.exit(main())
