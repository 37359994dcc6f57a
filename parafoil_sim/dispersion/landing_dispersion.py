"""``landing_dispersion``: where the loads land, guided and unguided, on the same draws.

A thin shell: it reads the study (``config/landing_dispersion.yaml``, :mod:`.config`), flies
every draw with the controller in the loop and without brakes (:mod:`.flights`), and reports
for each the miss and scatter statistics an airdrop planner signs (:mod:`.statistics`):
CEP50 and CEP90 about the mean point of impact, the median, 90th percentile and largest miss
from the target, the mean point of impact and the share of landings within 25, 50, 100 and
250 m. It writes ``landings.json``, ``landings.csv`` (every draw: its variables, noise seed,
both landing points and misses) and ``landings.png`` (plan view) under ``--out``, and prints
a table. A drop that does not land within ``glide_duration_s`` has no landing point: it is
counted (``not_landed``) and the statistics are those of the others.

Bad input (configuration, options, an output directory that already holds results) gives a
one-line message and exit status 2 before anything is flown or written.
"""

import argparse
from dataclasses import replace
import json
import math
import os
from pathlib import Path
import sys
import time
from typing import Optional, Sequence

import numpy as np

from ..cli import (
    add_out_option,
    ExitStatus,
    int_option,
    OneLineParser,
    progress_bar,
    refuse_results_dir,
    run_tool,
    UsageError,
)
from ..model_options import add_descent_model_option
from ..result_files import write_results_whole
from .config import (
    default_config_path,
    DEFAULT_SAMPLES,
    DEFAULT_SEED,
    descent_model_of,
    DispersionConfig,
    load_config,
    MAX_SAMPLES,
    MAX_SAMPLES_WHY,
)
from .flights import fly_draws, Landings
from .statistics import landing_statistics, LandingStatistics, RADII_M

PROG = 'landing_dispersion'
DEFAULT_OUT_DIR = 'landing_dispersion_results'
RESULT_FILES = ('landings.json', 'landings.csv', 'landings.png')
MODES = ('guided', 'unguided')
#: Most worker processes: four per core (more only queue for the cores).
MAX_JOBS = 4 * (os.cpu_count() or 1)


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``landing_dispersion``."""
    parser = OneLineParser(
        prog=PROG,
        description='Monte Carlo of landings: every draw flown with the guidance controller '
        'and without brakes; CEP, miss percentiles and the share within 25 to 250 m of the '
        'target. Writes landings.json, landings.csv, landings.png to --out, prints the table.',
    )
    parser.add_argument(
        '--config',
        type=Path,
        default=None,
        help='the study (YAML); default: the installed config/landing_dispersion.yaml',
    )
    parser.add_argument(
        '--samples', default=None, help=f'draws N (default: config, else {DEFAULT_SAMPLES})'
    )
    parser.add_argument(
        '--seed', default=None, help=f'sampling seed (default: config, else {DEFAULT_SEED})'
    )
    parser.add_argument(
        '--jobs',
        default='1',
        metavar='N',
        help='worker processes flying the draws (default 1; the landings are the same for any N)',
    )
    add_descent_model_option(parser, None, "the config's descent_model, else point_mass")
    add_out_option(parser, DEFAULT_OUT_DIR)
    parser.add_argument(
        '--json', action='store_true', help='print landings.json instead of the table'
    )
    parser.add_argument('--no-progress', action='store_true', help='no progress bar on stderr')
    return parser


def points(landings: Landings, mode: str) -> tuple[np.ndarray, np.ndarray]:
    """East and north of the target of the drops of ``mode`` that landed, m."""
    east = getattr(landings, f'{mode}_east_m')
    north = getattr(landings, f'{mode}_north_m')
    landed = ~np.isnan(east)
    return east[landed], north[landed]


def statistics_of(landings: Landings) -> dict[str, Optional[LandingStatistics]]:
    """Each mode's statistics over its drops that landed (None if none did)."""
    out = {}
    for mode in MODES:
        east, north = points(landings, mode)
        out[mode] = landing_statistics(east, north) if len(east) else None
    return out


def record(
    config: DispersionConfig,
    landings: Landings,
    statistics: dict[str, Optional[LandingStatistics]],
    seed: int,
    seconds: float,
) -> dict:
    """The contents of ``landings.json``."""
    out: dict = {'samples': landings.samples, 'seed': seed}
    for mode in MODES:
        stats = statistics[mode]
        landed = len(points(landings, mode)[0])
        out[mode] = {
            **(stats.as_dict() if stats is not None else {'samples': 0}),
            'not_landed': landings.samples - landed,
        }
    out['controller'] = config.controller
    out['control_rate_hz'] = config.control_rate_hz
    out['glide_duration_s'] = config.glide_duration_s
    out['sensor_noise'] = config.sensor_noise
    out['descent_model'] = config.descent_model
    out['target'] = {
        'latitude_deg': config.target[0],
        'longitude_deg': config.target[1],
    }
    out['scatter'] = {item.name: item.as_dict() for item in config.scatter}
    out['inputs'] = {item.name: item.as_dict() for item in config.model.inputs}
    varied = set(config.model.names)
    out['held'] = {k: v for k, v in config.model.base.as_dict().items() if k not in varied}
    out['wind_profile_rows'] = len(config.wind_profile)
    out['methods'] = {
        'cep': 'radius about the mean point of impact holding 50 % (90 %) of the landings, '
        'order statistic x_(ceil(p N)) of the radial distances',
        'miss': 'distance from the target; percentiles by the order statistic x_(ceil(p N))',
        'guided': 'parafoil_sim.guidance.flight.fly_guided with the controller, sensor noise '
        'seeded per draw',
        'unguided': 'parafoil_sim.model.guided_solver.solve_guided, brakes zero'
        if config.descent_model == 'point_mass'
        else 'parafoil_sim.flight_loop.Flight, brakes zero',
    }
    out['simulated_guided_flight_s'] = landings.flight_time_s
    out['seconds'] = seconds
    out['config'] = config.source
    return out


def format_table(
    landings: Landings, statistics: dict[str, Optional[LandingStatistics]], seconds: float
) -> str:
    """The statistics of both modes side by side."""
    rows = [
        ('CEP50 about the MPI, m', 'cep50_m'),
        ('CEP90 about the MPI, m', 'cep90_m'),
        ('median miss, m', 'miss_median_m'),
        ('90th percentile miss, m', 'miss_p90_m'),
        ('largest miss, m', 'miss_max_m'),
        ('MPI east of target, m', 'mean_east_m'),
        ('MPI north of target, m', 'mean_north_m'),
    ]
    lines = [f'{"":28}{"guided":>12}{"unguided":>12}']
    for label, key in rows:
        cells = [
            '-' if statistics[m] is None else f'{getattr(statistics[m], key):.1f}' for m in MODES
        ]
        lines.append(f'{label:28}{cells[0]:>12}{cells[1]:>12}')
    for radius in RADII_M:
        cells = [
            '-' if statistics[m] is None else f'{statistics[m].fraction_within_m[radius]:.3f}'
            for m in MODES
        ]
        lines.append(f'{f"share within {radius} m":28}{cells[0]:>12}{cells[1]:>12}')
    landed = [len(points(landings, m)[0]) for m in MODES]
    lines.append(f'{"landed":28}{landed[0]:>12}{landed[1]:>12}')
    rate = landings.flight_time_s / seconds if seconds > 0 else math.inf
    lines.append(
        f'N = {landings.samples}, {seconds:.1f} s ({rate:.0f} s of guided flight per second)'
    )
    return '\n'.join(lines)


def write_results(
    out: Path,
    config: DispersionConfig,
    landings: Landings,
    statistics: dict[str, Optional[LandingStatistics]],
    document: dict,
) -> None:
    """Write landings.json, landings.csv and landings.png into ``out`` (created if needed).

    All three or none: they are written to a hidden folder first (:func:`write_results_whole`).
    """
    write_results_whole(
        out, lambda folder: _write_files(folder, config, landings, statistics, document)
    )


def _write_files(
    out: Path,
    config: DispersionConfig,
    landings: Landings,
    statistics: dict[str, Optional[LandingStatistics]],
    document: dict,
) -> None:
    from .plots import landings_figure

    (out / 'landings.json').write_text(json.dumps(document, indent=2) + '\n', encoding='utf-8')
    header = ['draw', *config.names, 'noise_seed']
    columns = []
    for mode in MODES:
        east = getattr(landings, f'{mode}_east_m')
        north = getattr(landings, f'{mode}_north_m')
        header += [f'{mode}_east_m', f'{mode}_north_m', f'{mode}_miss_m']
        columns += [east, north, np.hypot(east, north)]
    with open(out / 'landings.csv', 'w', encoding='utf-8', newline='') as stream:
        stream.write(','.join(header) + '\n')
        for k in range(landings.samples):
            cells = [str(k), *(f'{v:.9g}' for v in landings.draws[k])]
            cells.append(str(int(landings.noise_seeds[k])))
            cells += ['' if math.isnan(c[k]) else f'{c[k]:.9g}' for c in columns]
            stream.write(','.join(cells) + '\n')
    drawn = {m: points(landings, m) for m in MODES if statistics[m] is not None}
    landings_figure(
        drawn,
        {m: s for m, s in statistics.items() if s is not None},
        out / 'landings.png',
        f'{landings.samples} draws, controller {config.controller.rsplit(":", 1)[-1]}'
        f' at {config.control_rate_hz:g} Hz: {Path(config.source).name}',
    )


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the study; exit status 0 on success, 2 on bad input, 130 interrupted."""
    return run_tool(PROG, _run, build_parser().parse_args(argv))


def _run(args: argparse.Namespace) -> int:
    config = load_config(args.config if args.config is not None else default_config_path())
    if args.descent_model is not None:
        config = replace(config, descent_model=descent_model_of(args.descent_model))
    samples = int_option(
        args.samples,
        '--samples',
        config.samples if config.samples is not None else DEFAULT_SAMPLES,
        1,
        MAX_SAMPLES,
        MAX_SAMPLES_WHY,
    )
    seed = int_option(
        args.seed, '--seed', config.seed if config.seed is not None else DEFAULT_SEED, 0
    )
    jobs = int_option(args.jobs, '--jobs', 1, 1)
    if jobs > MAX_JOBS:
        raise UsageError(f'--jobs {jobs}: at most {MAX_JOBS} (4 per core)')
    refuse_results_dir(args.out, RESULT_FILES)
    bar = progress_bar(samples, PROG, disabled=args.no_progress)
    started = time.perf_counter()
    try:
        landings = fly_draws(config, samples, seed, bar.update if bar is not None else None, jobs)
    finally:
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - started
    statistics = statistics_of(landings)
    document = record(config, landings, statistics, seed, seconds)
    write_results(args.out, config, landings, statistics, document)
    for mode in MODES:
        missing = document[mode]['not_landed']
        if missing:
            print(
                f'{PROG}: {missing} of {samples} {mode} drops did not land within'
                f' glide_duration_s = {config.glide_duration_s:g} s; the statistics are of'
                ' the others (raise glide_duration_s)',
                file=sys.stderr,
            )
    if args.json:
        print(json.dumps(document, indent=2))
    else:
        print(format_table(landings, statistics, seconds))
        print(f'wrote {args.out}/ ({", ".join(RESULT_FILES)})')
    return ExitStatus.OK


if __name__ == '__main__':
    sys.exit(main())
