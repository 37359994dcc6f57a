"""``design_loads``: the distribution of the maximum opening force when the inputs scatter.

A thin shell: it reads the input distributions (``config/design_loads.yaml``), draws the
samples chunk by chunk from one seeded generator, evaluates every drop through the
vectorised batch (:func:`parafoil_sim.model.batch.peak_forces`) and reports the percentiles
with exact-bootstrap intervals, the one-sided 95/95 tolerance bound by order statistics and,
with a limit load, the probability of exceeding it (Clopper-Pearson), see :mod:`.statistics`.
It writes ``loads.json``, ``loads.csv`` (every sample's inputs and peak) and ``loads.png``
under ``--out`` and prints a table.

Memory: the batch integrates :data:`CHUNK_SIZE` drops at a time (a few MB); what grows with
N is the sample itself, the varied inputs and the peak of every drop (8 bytes each, about
40 MB for a million drops of three inputs), which the percentiles and the CSV need.

Bad input (configuration, options, an output directory that already holds results) gives a
one-line message and exit status 2 before anything is computed or written.
"""

import argparse
from dataclasses import dataclass
import json
from pathlib import Path
import sys
import time
from typing import Callable, Optional, Sequence

import numpy as np

from ..cli import check_fits_in_memory, ExitStatus, OneLineParser, progress_bar, UsageError
from ..model.batch import peak_forces
from ..model.parameters import InputError
from .config import ConfigError, default_config_path, load_config, LoadsConfig
from .statistics import (
    exceedance,
    Interval,
    MIN_TOLERANCE_SAMPLES,
    percentile,
    percentile_fraction,
    PERCENTILES,
    tolerance_rank,
)

PROG = 'design_loads'
DEFAULT_OUT_DIR = 'design_loads_results'
RESULT_FILES = ('loads.json', 'loads.csv', 'loads.png')
DEFAULT_SAMPLES = 100_000
DEFAULT_SEED = 0
#: Drops drawn and evaluated together; the batch integrates them in its own smaller chunks.
CHUNK_SIZE = 65_536


@dataclass(frozen=True)
class DesignLoads:
    """The Monte Carlo sample and its statistics."""

    names: tuple[str, ...]
    inputs: np.ndarray  # (N, D) varied inputs, their units
    peak_force_n: np.ndarray  # (N,)
    peak_time_s: np.ndarray  # (N,)
    seed: int
    percentiles: dict[str, Interval]
    tolerance_rank: int
    tolerance_bound_95_95_n: float
    limit_load_n: Optional[float]
    exceedance_probability: Optional[Interval]
    seconds: float

    @property
    def samples(self) -> int:
        """Number of drops, N."""
        return len(self.peak_force_n)


def run_design_loads(
    config: LoadsConfig,
    samples: int,
    seed: int,
    limit_load_n: Optional[float] = None,
    progress: Optional[Callable[[int], None]] = None,
) -> DesignLoads:
    """Draw ``samples`` drops from ``config`` with ``seed`` and compute the statistics."""
    if samples < MIN_TOLERANCE_SAMPLES:
        raise UsageError(
            f'--samples {samples}: at least {MIN_TOLERANCE_SAMPLES} are needed for the '
            'one-sided 95/95 tolerance bound'
        )
    started = time.perf_counter()
    rng = np.random.default_rng(seed)
    x = np.empty((samples, len(config.names)))
    force = np.empty(samples)
    when = np.empty(samples)
    for start in range(0, samples, CHUNK_SIZE):
        stop = min(start + CHUNK_SIZE, samples)
        x[start:stop] = config.sample(rng, stop - start)
        peaks = peak_forces(
            x[start:stop],
            names=config.names,
            base=config.base,
            glide_duration_s=config.glide_duration_s,
            progress=progress,
        )
        force[start:stop] = peaks.peak_force_n
        when[start:stop] = peaks.peak_time_s
    ordered = np.sort(force)
    rank = tolerance_rank(samples)
    return DesignLoads(
        names=config.names,
        inputs=x,
        peak_force_n=force,
        peak_time_s=when,
        seed=seed,
        percentiles={key: percentile(ordered, percentile_fraction(key)) for key in PERCENTILES},
        tolerance_rank=rank,
        tolerance_bound_95_95_n=float(ordered[rank - 1]),
        limit_load_n=limit_load_n,
        exceedance_probability=(None if limit_load_n is None else exceedance(force, limit_load_n)),
        seconds=time.perf_counter() - started,
    )


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``design_loads``."""
    parser = OneLineParser(
        prog=PROG,
        description='Monte Carlo of the maximum opening force over input distributions: '
        'percentiles, the 95/95 tolerance bound, the probability of exceeding a limit load. '
        'Writes loads.json, loads.csv, loads.png to --out and prints the table.',
    )
    parser.add_argument(
        '--config',
        type=Path,
        default=None,
        help='input distributions (YAML); default: the installed config/design_loads.yaml',
    )
    parser.add_argument(
        '--samples',
        type=str,
        default=None,
        help=f'drops N (default: config, else {DEFAULT_SAMPLES})',
    )
    parser.add_argument(
        '--seed',
        type=str,
        default=None,
        help=f'sampling seed (default: config, else {DEFAULT_SEED})',
    )
    parser.add_argument(
        '--limit-load-n',
        type=str,
        default=None,
        metavar='X',
        help='limit load, N (default: config)',
    )
    parser.add_argument(
        '--out',
        type=Path,
        default=Path(DEFAULT_OUT_DIR),
        help=f'output directory (default: {DEFAULT_OUT_DIR}); refused if it holds results',
    )
    parser.add_argument(
        '--json', action='store_true', help='print loads.json instead of the table'
    )
    parser.add_argument('--no-progress', action='store_true', help='no progress bar on stderr')
    return parser


def check_output_dir(out: Path) -> None:
    """Refuse an output path that is a file, or a directory that already holds results."""
    if out.exists() and not out.is_dir():
        raise UsageError(f'--out {out} exists and is not a directory')
    if not out.exists() and not out.resolve().parent.is_dir():
        raise UsageError(f'--out {out}: the folder {out.resolve().parent} does not exist')
    if out.is_dir():
        present = [name for name in RESULT_FILES if (out / name).exists()]
        if present:
            raise UsageError(
                f'--out {out} already holds results ({", ".join(present)}); '
                'choose a new directory or remove them; nothing was overwritten'
            )


def record(config: LoadsConfig, result: DesignLoads) -> dict:
    """The contents of ``loads.json``."""
    out = {
        'samples': result.samples,
        'seed': result.seed,
        'mean_n': float(np.mean(result.peak_force_n)),
        'std_n': float(np.std(result.peak_force_n, ddof=1)),
        'percentiles': {
            key: {
                'value_n': iv.value,
                'ci95_low_n': iv.ci95_low,
                'ci95_high_n': iv.ci95_high,
            }
            for key, iv in result.percentiles.items()
        },
        'tolerance_bound_95_95_n': result.tolerance_bound_95_95_n,
        'tolerance_bound_order_statistic': result.tolerance_rank,
    }
    if result.limit_load_n is not None:
        p = result.exceedance_probability
        out['limit_load_n'] = result.limit_load_n
        out['exceedance_probability'] = {
            'value': p.value,
            'ci95_low': p.ci95_low,
            'ci95_high': p.ci95_high,
        }
    out['evaluations'] = result.samples
    out['seconds'] = result.seconds
    out['methods'] = {
        'percentile': 'order statistic x_(ceil(p N))',
        'percentile_ci95': 'exact bootstrap (percentile interval, infinitely many resamples)',
        'tolerance_bound_95_95': 'one-sided distribution-free (Wilks), order statistic '
        f'{result.tolerance_rank} of {result.samples}',
        'exceedance_ci95': 'Clopper-Pearson',
    }
    out['output'] = 'peak_force_n'
    out['model'] = 'parafoil_sim.model.batch.peak_forces'
    out['inputs'] = {item.name: item.as_dict() for item in config.inputs}
    out['held'] = {k: v for k, v in config.base.as_dict().items() if k not in config.names}
    out['glide_duration_s'] = config.glide_duration_s
    out['config'] = config.source
    return out


def format_table(result: DesignLoads) -> str:
    """The statistics as a plain-text table."""
    lines = [f'{"percentile":>12}  {"peak force N":>14}  {"95% interval N":>27}']
    for key, iv in result.percentiles.items():
        lines.append(
            f'{key + " %":>12}  {iv.value:14.1f}  [{iv.ci95_low:12.1f}, {iv.ci95_high:12.1f}]'
        )
    n, k = result.samples, result.tolerance_rank
    lines.append(
        f'95/95 upper tolerance bound: {result.tolerance_bound_95_95_n:.1f} N '
        f'(order statistic {k} of {n}, distribution-free)'
    )
    if result.limit_load_n is not None:
        p = result.exceedance_probability
        lines.append(
            f'P(peak > {result.limit_load_n:g} N) = {p.value:.3g}, 95% interval '
            f'[{p.ci95_low:.3g}, {p.ci95_high:.3g}] (Clopper-Pearson)'
        )
    lines.append(
        f'mean {np.mean(result.peak_force_n):.1f} N, std {np.std(result.peak_force_n, ddof=1):.1f}'
        f' N; N = {n}, seed {result.seed}, {result.seconds:.2f} s '
        f'({n / result.seconds:,.0f} drops/s)'
    )
    return '\n'.join(lines)


def write_results(out: Path, config: LoadsConfig, result: DesignLoads) -> None:
    """Write loads.json, loads.csv and loads.png into ``out`` (created if needed)."""
    from .plots import loads_figure

    out.mkdir(parents=True, exist_ok=True)
    (out / 'loads.json').write_text(
        json.dumps(record(config, result), indent=2) + '\n', encoding='utf-8'
    )
    header = ','.join([*result.names, 'peak_force_n', 'peak_time_s'])
    table = np.column_stack([result.inputs, result.peak_force_n, result.peak_time_s])
    with open(out / 'loads.csv', 'w', encoding='utf-8', newline='') as stream:
        stream.write(header + '\n')
        for start in range(0, len(table), CHUNK_SIZE):
            np.savetxt(stream, table[start : start + CHUNK_SIZE], fmt='%.9g', delimiter=',')
    loads_figure(result, out / 'loads.png')


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the study; exit status 0 on success, 2 on bad input."""
    args = build_parser().parse_args(argv)
    try:
        return _run(args)
    except (UsageError, ConfigError, InputError) as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    except KeyboardInterrupt:
        print(f'{PROG}: interrupted; nothing written', file=sys.stderr)
        return ExitStatus.INTERRUPTED


def _int_option(text: Optional[str], option: str, default: int, minimum: int) -> int:
    if text is None:
        return default
    try:
        value = int(text)
    except ValueError:
        raise UsageError(f'{option} {text!r} is not an integer') from None
    if value < minimum:
        raise UsageError(f'{option} {value} must be >= {minimum}')
    return value


def _run(args: argparse.Namespace) -> int:
    config = load_config(args.config if args.config is not None else default_config_path())
    samples = _int_option(
        args.samples,
        '--samples',
        config.samples if config.samples is not None else DEFAULT_SAMPLES,
        MIN_TOLERANCE_SAMPLES,
    )
    # Per drop: its inputs, peak force and time, and the sorted copy of the statistics.
    where = '--samples' if args.samples is not None else f'{config.source}: samples ='
    check_fits_in_memory(where, samples, 8 * (len(config.names) + 3))
    seed = _int_option(
        args.seed, '--seed', config.seed if config.seed is not None else DEFAULT_SEED, 0
    )
    limit = config.limit_load_n
    if args.limit_load_n is not None:
        try:
            limit = float(args.limit_load_n)
        except ValueError:
            raise UsageError(f'--limit-load-n {args.limit_load_n!r} is not a number') from None
        if not (np.isfinite(limit) and limit > 0.0):
            raise UsageError(f'--limit-load-n {limit} must be finite and > 0 N')
    check_output_dir(args.out)
    bar = progress_bar(samples, PROG, disabled=args.no_progress)
    try:
        result = run_design_loads(
            config, samples, seed, limit, progress=bar.update if bar is not None else None
        )
    finally:
        if bar is not None:
            bar.close()
    write_results(args.out, config, result)
    if args.json:
        print(json.dumps(record(config, result), indent=2))
    else:
        print(format_table(result))
        print(f'wrote {args.out}/ ({", ".join(RESULT_FILES)})')
    return ExitStatus.OK


if __name__ == '__main__':
    sys.exit(main())
