"""``calibrate_descent``: fit the descent model and the wind to a recorded flight.

A thin shell: the readers are :mod:`.log_readers`, the fit :mod:`.descent_fit`, the figure
:mod:`.descent_plots`. ``--recording FILE|DIR`` (an MCAP file or a rosbag2 folder) or
``--ulog FILE.ulg``; ``--fit`` names the inputs to estimate; every other model input is an
option, held fixed (the canopy's mass and area must be the flight's). Bad input is one line
on stderr and exit status 2 with no file written; a fit that does not converge is exit
status 1 with its best point.
"""

import argparse
import json
from pathlib import Path
import sys
from typing import Optional, Sequence

from ..cli import (
    ExitStatus,
    int_option,
    OneLineParser,
    refuse_existing_outputs,
    run_tool,
    UsageError,
)
from ..model.parameters import OpeningInputs, SPECS_BY_NAME
from ..model_options import add_input_options, input_overrides, number
from .descent_fit import (
    DEFAULT_BIN_S,
    DEFAULT_FIT,
    DEFAULT_MAX_EVALUATIONS,
    DescentFit,
    fit_descent,
    POINT_MASS,
    RIGID_BODY,
)
from .fit import check_fit_names, not_converged_message
from .flight_log import window_of
from .log_readers import (
    DEFAULT_JOINTS,
    DEFAULT_TOPICS,
    read_mcap,
    read_ulog,
    TopicNames,
    ULOG_BRAKE_DEFAULTS,
    UlogBrakes,
)

PROG = 'calibrate_descent'
#: Most altitude bands of the wind (each adds two unknowns).
MAX_WIND_BANDS = 20


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``calibrate_descent``."""
    parser = OneLineParser(
        prog=PROG,
        description='Fit the descent model (point mass or rigid body) and the wind to a '
        'recorded flight: least squares of the model flown with the recorded brakes against '
        'the recorded track and ground velocities, with standard errors.',
    )
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument(
        '--recording', type=Path, metavar='FILE|DIR', help='an MCAP file or a rosbag2 folder'
    )
    source.add_argument('--ulog', type=Path, metavar='FILE.ulg', help='a PX4 ULog')
    parser.add_argument(
        '--model',
        choices=(POINT_MASS, RIGID_BODY),
        default=POINT_MASS,
        help='descent model to fit (default %(default)s)',
    )
    parser.add_argument(
        '--fit',
        metavar='NAME,NAME,...',
        help='model inputs to estimate (default: '
        f'{",".join(DEFAULT_FIT[POINT_MASS])} for the point mass, '
        f'{",".join(DEFAULT_FIT[RIGID_BODY])} for the rigid body)',
    )
    parser.add_argument(
        '--wind-bands',
        metavar='N',
        help='fit the wind in N altitude bands (rows of the wind profile); default 1, a '
        'constant wind',
    )
    parser.add_argument(
        '--from-s',
        metavar='S',
        help='window start, s since the first fix (default: full opening, or the first fix)',
    )
    parser.add_argument(
        '--to-s',
        metavar='S',
        help='window end, s since the first fix (default: touchdown, or the last fix)',
    )
    parser.add_argument(
        '--bin-s',
        metavar='S',
        help=f'average the measurements over bins of S seconds (default {DEFAULT_BIN_S:g})',
    )
    parser.add_argument(
        '--max-evaluations',
        metavar='N',
        help=f'most model evaluations (default {DEFAULT_MAX_EVALUATIONS})',
    )
    parser.add_argument('--json', action='store_true', help='print the result as one JSON object')
    parser.add_argument(
        '--params-out',
        type=Path,
        metavar='FILE.yaml',
        help='write a ROS 2 parameters file of the fitted canopy and wind for opening_node',
    )
    parser.add_argument(
        '--plot',
        type=Path,
        metavar='FILE.png',
        help='write a PNG: recorded and fitted track (plan view, altitude) and the residuals',
    )
    topics = parser.add_argument_group('topics of an MCAP or rosbag2 recording')
    for key, label in (
        ('fix', 'NavSatFix'),
        ('velocity', 'TwistWithCovarianceStamped or TwistStamped, ENU'),
        ('imu', 'Imu'),
        ('brakes', 'JointState or Float64MultiArray [left, right]'),
        ('phase', 'String'),
    ):
        topics.add_argument(
            f'--{key}-topic',
            default=DEFAULT_TOPICS[key],
            metavar='TOPIC',
            help=f'{label} (default %(default)s, also matched as the last segment)',
        )
    topics.add_argument(
        '--brake-joints',
        default=','.join(DEFAULT_JOINTS),
        metavar='LEFT,RIGHT',
        help='joint names of the brakes in a JointState (default %(default)s)',
    )
    ulog = parser.add_argument_group('brakes of a PX4 ULog')
    ulog.add_argument(
        '--ulog-left',
        default=ULOG_BRAKE_DEFAULTS[0],
        metavar='TOPIC.FIELD',
        help='left brake field (default %(default)s)',
    )
    ulog.add_argument(
        '--ulog-right',
        default=ULOG_BRAKE_DEFAULTS[1],
        metavar='TOPIC.FIELD',
        help='right brake field (default %(default)s)',
    )
    ulog.add_argument(
        '--ulog-brake-range',
        metavar='OFF,FULL',
        help='field values of brake off and fully pulled (default -1,1 for actuator_servos, '
        '1000,2000 for actuator_outputs)',
    )
    add_input_options(
        parser, 'model inputs held fixed (defaults: the validation case)', '; not with --fit'
    )
    return parser


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Console entry point; returns the exit status."""
    args = build_parser().parse_args(argv)
    return run_tool(PROG, _run, args)


def _run(args: argparse.Namespace) -> int:
    held = input_overrides(args)
    start = OpeningInputs.from_mapping(held)
    text = args.fit if args.fit is not None else ','.join(DEFAULT_FIT[args.model])
    names = check_fit_names([part.strip() for part in text.split(',') if part.strip()], held)
    wind_bands = int_option(args.wind_bands, '--wind-bands', 1, 1, MAX_WIND_BANDS)
    max_evaluations = int_option(
        args.max_evaluations, '--max-evaluations', DEFAULT_MAX_EVALUATIONS, 1
    )
    bin_s = DEFAULT_BIN_S if args.bin_s is None else number('--bin-s', args.bin_s)
    if not bin_s > 0.0:
        raise UsageError(f'--bin-s {args.bin_s} must be > 0')
    from_s = None if args.from_s is None else number('--from-s', args.from_s)
    to_s = None if args.to_s is None else number('--to-s', args.to_s)
    refuse_existing_outputs([args.params_out, args.plot])
    if args.recording is not None:
        joints = tuple(part.strip() for part in args.brake_joints.split(','))
        if len(joints) != 2 or not all(joints):
            raise UsageError(f'--brake-joints {args.brake_joints!r}: give LEFT,RIGHT')
        log = read_mcap(
            args.recording,
            TopicNames(
                args.fix_topic,
                args.velocity_topic,
                args.imu_topic,
                args.brakes_topic,
                args.phase_topic,
                joints,
            ),
        )
    else:
        log = read_ulog(
            args.ulog,
            UlogBrakes(args.ulog_left, args.ulog_right, _brake_range(args.ulog_brake_range)),
        )
    window = window_of(log, from_s, to_s)
    result = fit_descent(
        log, window, names, start, args.model, wind_bands, bin_s, max_evaluations, held
    )
    if args.json:
        print(json.dumps(result.as_dict(), indent=2))
    else:
        print(format_result(result))
    for warning in result.warnings:
        print(f'{PROG}: warning: {warning}', file=sys.stderr)
    if not result.converged:
        best = {k: e.value for k, e in result.estimates.items()}
        print(
            not_converged_message(PROG, result.message, best, result.evaluations), file=sys.stderr
        )
        return ExitStatus.FAILED
    if args.plot is not None:
        from .descent_plots import plot_descent_fit

        plot_descent_fit(result, args.plot)
        print(f'plot written to {args.plot}', file=sys.stderr)
    if args.params_out is not None:
        write_params_file(result, args.params_out)
        print(f'parameters written to {args.params_out}', file=sys.stderr)
    return ExitStatus.OK


def _brake_range(text: Optional[str]) -> Optional[tuple[float, float]]:
    if text is None:
        return None
    parts = text.split(',')
    if len(parts) != 2:
        raise UsageError(f'--ulog-brake-range {text!r}: give OFF,FULL')
    low, high = (number('--ulog-brake-range', p) for p in parts)
    if low == high:
        raise UsageError(f'--ulog-brake-range {text!r}: OFF and FULL must differ')
    return low, high


def format_result(result: DescentFit) -> str:
    """The fit as text: each estimate with its standard error, the wind, the residuals."""
    lines = []
    start = result.start.as_dict()
    for name, e in result.estimates.items():
        spread = f' +- {e.std_error:.3g}' if e.std_error is not None else ''
        lines.append(f'{name} = {e.value:.6g}{spread} (started at {start[name]:g})')
    for name, why in result.not_estimable.items():
        lines.append(f'{name}: not estimable ({why}); held at {start[name]:g}')
    for band in result.wind:
        spread = ''
        if band.east.std_error is not None and band.north.std_error is not None:
            spread = f' (+- {band.east.std_error:.2g}, {band.north.std_error:.2g})'
        lines.append(
            f'wind at {band.altitude_m:.0f} m: east {band.east.value:.3f} m/s, north '
            f'{band.north.value:.3f} m/s{spread}'
        )
    r = result.residual_rms
    lines.append(
        f'residual rms: position {r["position_rms_m"]:.3g} m, velocity '
        f'{r["velocity_rms_mps"]:.3g} m/s over {result.window.from_s:.2f} to '
        f'{result.window.to_s:.2f} s ({result.points} measurements, {result.unknowns} unknowns)'
    )
    state = 'converged' if result.converged else 'NOT converged'
    lines.append(
        f'{state} after {result.evaluations} model evaluations in {result.seconds:.1f} s: '
        f'{result.message}'
    )
    return '\n'.join(lines)


def params_document(result: DescentFit) -> dict:
    """The ROS 2 parameters of the fitted canopy and wind, ``{node: {ros__parameters: ...}}``.

    The held inputs given on the command line, the fitted ones and the wind (a profile with
    wind bands), under ``/**/parafoil_opening`` (the node in any namespace).
    """
    values = result.inputs.as_dict()
    parameters = {name: float(values[name]) for name in result.held if name in SPECS_BY_NAME}
    parameters.update({name: float(e.value) for name, e in result.estimates.items()})
    profile = result.wind_profile
    if profile is None:
        parameters['wind_east_mps'] = result.wind[0].east.value
        parameters['wind_north_mps'] = result.wind[0].north.value
    else:
        parameters['wind_profile_altitudes_m'] = list(profile.altitudes_m)
        parameters['wind_profile_east_mps'] = list(profile.east_mps)
        parameters['wind_profile_north_mps'] = list(profile.north_mps)
    if result.model != POINT_MASS:
        parameters['descent_model'] = result.model
    return {'/**/parafoil_opening': {'ros__parameters': parameters}}


def write_params_file(result: DescentFit, path: Path) -> None:
    """Write :func:`params_document` as YAML, with a header saying where it comes from."""
    import yaml

    head = (
        f'# calibrate_descent: {result.model} fitted to {result.source}, window '
        f'{result.window.from_s:.3f} to {result.window.to_s:.3f} s\n'
        '#   opening_node --ros-args --params-file THIS_FILE\n'
    )
    body = yaml.safe_dump(params_document(result), sort_keys=False, default_flow_style=None)
    path = Path(path)
    tmp = path.with_name(path.name + '.tmp')
    try:
        tmp.write_text(head + body, encoding='utf-8')
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


if __name__ == '__main__':
    sys.exit(main())
