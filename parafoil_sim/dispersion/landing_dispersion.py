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

The draws are flown in this process or on a Dask cluster (``--scheduler``, ``--cluster``,
``--jobs``: :mod:`parafoil_sim.cli_studies`), to the same files. Bad input (configuration,
options, an output directory that already holds results) gives a one-line message and exit
status 2 before anything is flown or written.
"""

import argparse
from dataclasses import replace
import json
import math
from pathlib import Path
import sys
import time
from typing import Optional, Sequence

import numpy as np

from ..cli import ExitStatus, refuse_results_dir, run_tool
from ..cli_studies import add_run_options, run_place, samples_and_seed, study_parser, StudyRunner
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

#: The two flights of every draw, in the columns of landings.csv and the keys of landings.json.
MODES = ('guided', 'unguided')
PROG = 'landing_dispersion'
DEFAULT_OUT_DIR = 'landing_dispersion_results'
RESULT_FILES = ('landings.json', 'landings.csv', 'landings.png')
#: Draws per chunk (a task on a cluster; in process, one lockstep batch when the controller
#: offers ``batch``): the lockstep loop's cost of a tick is shared by the chunk's flights
#: (docs/dispersion.md, "The fast path": 8 draws cost well over twice 64 a flight-tick), and
#: 64 draws are some seconds of computing, a few tasks per worker for a thousand draws.
CHUNK_SIZE = 64


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``landing_dispersion``."""
    parser = study_parser(
        PROG,
        'Monte Carlo of landings: every draw flown with the guidance controller and without '
        'brakes; CEP, miss percentiles and the share within 25 to 250 m of the target. Writes '
        'landings.json, landings.csv, landings.png to --out, prints the table.',
        'the study (YAML); default: the installed config/landing_dispersion.yaml',
        f'draws N (default: config, else {DEFAULT_SAMPLES})',
        f'sampling seed (default: config, else {DEFAULT_SEED})',
    )
    add_run_options(
        parser,
        DEFAULT_OUT_DIR,
        CHUNK_SIZE,
        json_help='print landings.json instead of the table',
        jobs_alias=True,
    )
    add_descent_model_option(parser, None, "the config's descent_model, else point_mass")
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
    from .plots import landings_figure

    def write(folder: Path) -> None:
        (folder / 'landings.json').write_text(
            json.dumps(document, indent=2) + '\n', encoding='utf-8'
        )
        header = ['draw', *config.names, 'noise_seed']
        columns = []
        for mode in MODES:
            east = getattr(landings, f'{mode}_east_m')
            north = getattr(landings, f'{mode}_north_m')
            header += [f'{mode}_east_m', f'{mode}_north_m', f'{mode}_miss_m']
            columns += [east, north, np.hypot(east, north)]
        with open(folder / 'landings.csv', 'w', encoding='utf-8', newline='') as stream:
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
            folder / 'landings.png',
            f'{landings.samples} draws, controller {config.controller.rsplit(":", 1)[-1]}'
            f' at {config.control_rate_hz:g} Hz: {Path(config.source).name}',
        )

    write_results_whole(out, write)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the study; exit status 0 on success, 2 on bad input, 130 interrupted."""
    return run_tool(PROG, _run, build_parser().parse_args(argv))


def _run(args: argparse.Namespace) -> int:
    config = load_config(args.config if args.config is not None else default_config_path())
    if args.descent_model is not None:
        config = replace(config, descent_model=descent_model_of(args.descent_model))
    samples, seed = samples_and_seed(
        args, config, DEFAULT_SAMPLES, DEFAULT_SEED, 1, MAX_SAMPLES, MAX_SAMPLES_WHY
    )
    place = run_place(args)
    refuse_results_dir(args.out, RESULT_FILES)
    started = time.perf_counter()
    with StudyRunner(place, PROG, samples, args.no_progress) as runner:
        landings = fly_draws(config, samples, seed, runner)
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
