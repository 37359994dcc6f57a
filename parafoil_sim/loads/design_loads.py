"""``design_loads``: the distribution of a drop output when the inputs scatter.

A thin shell: it reads the input distributions (``config/design_loads.yaml``), draws the
samples chunk by chunk from one seeded generator, evaluates every drop through the
vectorised batch (:func:`parafoil_sim.model.batch.drop_outputs`, every output in one pass)
and reports, for each output asked (``--output``, default the maximum opening force), the
percentiles with exact-bootstrap intervals, the one-sided 95/95 tolerance bound by order
statistics and, with a limit (``--limit NAME=VALUE``, ``--limit-load-n``), the probability
of exceeding it (Clopper-Pearson), see :mod:`.statistics`. A drop with no value for an output
(it lands before the output is defined) is counted as its own fraction, with its
Clopper-Pearson interval; the percentiles, the bound and the exceedance are those of the
drops that have one. It writes ``loads.json``, ``loads.csv`` (every sample's inputs and
outputs) and ``loads.png`` (one ``loads_<NAME>.png`` per output when there are several)
under ``--out`` and prints a table.

Failures (the configuration's ``failures``, :mod:`.config`): each drop draws each failure
with its probability from its own generator, spawned from the study's seeded one (so the
drops' inputs are those of the same study without failures, and a probability of 0 gives
today's numbers to the bit); a drop that draws one is flown with the failure's inputs.
``loads.json`` records each failure's probability and how many drops flew it, ``loads.csv``
has a column per failure (1 for a drop that flew it).

Memory: the batch integrates :data:`CHUNK_SIZE` drops at a time (a few MB); what grows with
N is the sample itself, the varied inputs and the peak of every drop (8 bytes each, about
40 MB for a million drops of three inputs), which the percentiles and the CSV need.

Where the drops are evaluated: in this process, or on a Dask cluster (``--scheduler``,
``--cluster``, :mod:`parafoil_sim.cli_studies`), the same numbers. Bad input (configuration,
options, an output directory that already holds results, a scheduler that does not answer)
is refused in one line, exit status 2, before anything is computed or written.
"""

import argparse
from dataclasses import dataclass, field
import json
import math
from pathlib import Path
import sys
import time
from typing import Callable, Optional, Sequence

import numpy as np

from ..cli import (
    check_fits_in_memory,
    ExitStatus,
    refuse_results_dir,
    run_tool,
    UsageError,
)
from ..cli_studies import (
    add_run_options,
    run_place,
    RunPlace,
    samples_and_seed,
    study_parser,
    StudyRunner,
)
from ..model.batch import drop_outputs
from ..model.outputs import OUTPUTS_BY_NAME, parse_output_names
from ..model.parameters import OpeningInputs
from ..result_files import write_results_whole
from .config import default_config_path, load_config, LoadsConfig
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
DATA_FILES = ('loads.json', 'loads.csv')
RESULT_FILES = (*DATA_FILES, 'loads.png')
DEFAULT_OUTPUT = 'peak_force_n'
DEFAULT_SAMPLES = 100_000
DEFAULT_SEED = 0
#: Drops drawn and evaluated together; the batch integrates them in its own smaller chunks.
CHUNK_SIZE = 65_536


@dataclass(frozen=True)
class OutputStatistics:
    """The statistics of one output over the drops that have a value of it."""

    name: str
    values: np.ndarray  # (N,), NaN where a drop has none
    percentiles: dict[str, Interval]
    tolerance_rank: Optional[int]  # None: fewer defined drops than the 95/95 bound needs
    tolerance_bound_95_95: Optional[float]
    limit: Optional[float]
    exceedance_probability: Optional[Interval]
    undefined: int
    undefined_fraction: Interval

    @property
    def defined(self) -> np.ndarray:
        """The values of the drops that have one."""
        return self.values[~np.isnan(self.values)]


@dataclass(frozen=True)
class DesignLoads:
    """The Monte Carlo sample and its statistics (the peak force's, and each output's)."""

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
    outputs: dict[str, OutputStatistics] = field(default_factory=dict)
    failure_names: tuple[str, ...] = ()
    #: (N, F) 1.0 where a drop flew the failure of that column, else 0.0
    failed: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))

    def flew(self, failure: str) -> np.ndarray:
        """(N,) True for the drops that flew ``failure``."""
        return self.failed[:, self.failure_names.index(failure)] == 1.0

    @property
    def samples(self) -> int:
        """Number of drops, N."""
        return len(self.peak_force_n)


def run_design_loads(
    config: LoadsConfig,
    samples: int,
    seed: int,
    limit_load_n: Optional[float] = None,
    outputs: Sequence[str] = (DEFAULT_OUTPUT,),
    limits: Optional[dict[str, float]] = None,
    runner: Optional[StudyRunner] = None,
) -> DesignLoads:
    """Draw ``samples`` drops from ``config`` with ``seed`` and compute the statistics.

    ``outputs``: the drop outputs studied; ``limits``: a limit per output (``limit_load_n``
    is the one of ``peak_force_n``). The drops are drawn here, :data:`CHUNK_SIZE` at a time
    from one generator, and evaluated in chunks by ``runner`` (default: here); each drop's
    outputs depend on its row alone, so the results are the same wherever they ran.
    """
    if samples < MIN_TOLERANCE_SAMPLES:
        raise UsageError(
            f'--samples {samples}: at least {MIN_TOLERANCE_SAMPLES} are needed for the '
            'one-sided 95/95 tolerance bound'
        )
    limits = dict(limits or {})
    if limit_load_n is not None:
        limits[DEFAULT_OUTPUT] = limit_load_n
    started = time.perf_counter()
    rng = np.random.default_rng(seed)
    # the failures' own stream: spawning leaves the inputs' stream as it is
    failure_rng = rng.spawn(1)[0]
    x = np.empty((samples, len(config.names)))
    failed = np.zeros((samples, len(config.failures)))
    for start in range(0, samples, CHUNK_SIZE):
        stop = min(start + CHUNK_SIZE, samples)
        x[start:stop] = config.sample(rng, stop - start)
        failed[start:stop] = config.sample_failures(failure_rng, stop - start)
    names, flown = config.flown(x, failed)
    wanted = tuple(dict.fromkeys((*outputs, 'peak_time_s', DEFAULT_OUTPUT)))
    runner = StudyRunner(RunPlace(chunk_size=CHUNK_SIZE)) if runner is None else runner
    settings = (names, config.base, config.glide_duration_s, wanted)
    values = np.concatenate(runner.map(evaluate_chunk, settings, (flown,), samples), axis=1)
    columns = dict(zip(wanted, values, strict=True))
    force = columns[DEFAULT_OUTPUT]
    statistics = {
        name: output_statistics(name, columns[name], limits.get(name)) for name in outputs
    }
    peak = statistics.get(DEFAULT_OUTPUT) or output_statistics(
        DEFAULT_OUTPUT, force, limits.get(DEFAULT_OUTPUT)
    )
    return DesignLoads(
        names=config.names,
        inputs=x,
        peak_force_n=force,
        peak_time_s=columns['peak_time_s'],
        seed=seed,
        percentiles=peak.percentiles,
        tolerance_rank=peak.tolerance_rank,
        tolerance_bound_95_95_n=peak.tolerance_bound_95_95,
        limit_load_n=peak.limit,
        exceedance_probability=peak.exceedance_probability,
        seconds=time.perf_counter() - started,
        outputs=statistics,
        failure_names=config.failure_names,
        failed=failed,
    )


def evaluate_chunk(
    names: Sequence[str],
    base: OpeningInputs,
    glide_duration_s: float,
    outputs: Sequence[str],
    rows: np.ndarray,
    progress: Optional[Callable[[int], None]] = None,
) -> np.ndarray:
    """The ``outputs`` of the drops ``rows`` (columns ``names``), one row each: (O, n).

    One chunk of a study, wherever it runs (:class:`~parafoil_sim.cli_studies.StudyRunner`).
    """
    values = drop_outputs(
        rows,
        names=names,
        base=base,
        glide_duration_s=glide_duration_s,
        progress=progress,
        outputs=tuple(outputs),
    )
    return np.stack([values.column(name) for name in outputs])


def output_statistics(name: str, values: np.ndarray, limit: Optional[float]) -> OutputStatistics:
    """Percentiles, 95/95 bound and exceedance of the defined values; the undefined fraction."""
    undefined = np.isnan(values)
    ordered = np.sort(values[~undefined])
    n = len(ordered)
    rank = tolerance_rank(n) if n >= MIN_TOLERANCE_SAMPLES else None
    return OutputStatistics(
        name=name,
        values=values,
        percentiles=(
            {key: percentile(ordered, percentile_fraction(key)) for key in PERCENTILES}
            if n
            else {}
        ),
        tolerance_rank=rank,
        tolerance_bound_95_95=None if rank is None else float(ordered[rank - 1]),
        limit=limit,
        exceedance_probability=None if limit is None or not n else exceedance(ordered, limit),
        undefined=int(undefined.sum()),
        undefined_fraction=exceedance(undefined.astype(float), 0.5),
    )


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``design_loads``."""
    parser = study_parser(
        PROG,
        'Monte Carlo of the maximum opening force over input distributions: percentiles, the '
        '95/95 tolerance bound, the probability of exceeding a limit load. Writes loads.json, '
        'loads.csv, loads.png to --out and prints the table.',
        'input distributions (YAML); default: the installed config/design_loads.yaml',
        f'drops N (default: config, else {DEFAULT_SAMPLES})',
        f'sampling seed (default: config, else {DEFAULT_SEED})',
    )
    parser.add_argument(
        '--limit-load-n',
        type=str,
        default=None,
        metavar='X',
        help='limit load, N (default: config)',
    )
    parser.add_argument(
        '--output',
        default=DEFAULT_OUTPUT,
        metavar='NAME[,NAME...]',
        help='the drop outputs (docs/outputs.md), all from one batch run; default %(default)s',
    )
    parser.add_argument(
        '--limit',
        action='append',
        default=[],
        metavar='NAME=VALUE',
        help='a limit of an output in its unit, for its exceedance probability (repeatable)',
    )
    add_run_options(
        parser, DEFAULT_OUT_DIR, CHUNK_SIZE, json_help='print loads.json instead of the table'
    )
    return parser


def unit_suffix(output: str) -> str:
    """The suffix of a key in the output's unit: ``_n`` for N, ``_m`` for m, none for 1."""
    unit = OUTPUTS_BY_NAME[output].unit
    return '' if unit == '1' else '_' + unit.lower()


def record(config: LoadsConfig, result: DesignLoads) -> dict:
    """The contents of ``loads.json``: one output's record, or one per output under its name."""
    if len(result.outputs) == 1:
        return output_record(config, result, next(iter(result.outputs)))
    return {name: output_record(config, result, name) for name in result.outputs}


def output_record(config: LoadsConfig, result: DesignLoads, output: str) -> dict:
    """The record of one output; for ``peak_force_n`` the keys of the first loads.json."""
    stats = result.outputs[output]
    u = unit_suffix(output)
    defined = stats.defined
    out = {
        'samples': result.samples,
        'seed': result.seed,
        f'mean{u}': _mean(defined),
        f'std{u}': float(np.std(defined, ddof=1)) if len(defined) > 1 else None,
        'percentiles': {
            key: {
                f'value{u}': iv.value,
                f'ci95_low{u}': iv.ci95_low,
                f'ci95_high{u}': iv.ci95_high,
            }
            for key, iv in stats.percentiles.items()
        },
        f'tolerance_bound_95_95{u}': stats.tolerance_bound_95_95,
        'tolerance_bound_order_statistic': stats.tolerance_rank,
    }
    if OUTPUTS_BY_NAME[output].optional:
        f = stats.undefined_fraction
        out['undefined'] = stats.undefined
        out['undefined_fraction'] = {
            'value': f.value,
            'ci95_low': f.ci95_low,
            'ci95_high': f.ci95_high,
        }
    if stats.limit is not None:
        p = stats.exceedance_probability
        out['limit_load_n' if output == DEFAULT_OUTPUT else f'limit{u}'] = stats.limit
        out['exceedance_probability'] = (
            None
            if p is None
            else {'value': p.value, 'ci95_low': p.ci95_low, 'ci95_high': p.ci95_high}
        )
    out['evaluations'] = result.samples
    out['seconds'] = result.seconds
    out['methods'] = {
        'percentile': 'order statistic x_(ceil(p N))',
        'percentile_ci95': 'exact bootstrap (percentile interval, infinitely many resamples)',
        'tolerance_bound_95_95': 'one-sided distribution-free (Wilks), order statistic '
        f'{stats.tolerance_rank} of {len(defined)}',
        'exceedance_ci95': 'Clopper-Pearson',
    }
    if OUTPUTS_BY_NAME[output].optional:
        out['methods']['undefined'] = (
            'drops that land before the output is defined, a fraction of all with its '
            'Clopper-Pearson interval; every other figure is over the drops that have a value'
        )
    out['output'] = output
    out['model'] = 'parafoil_sim.model.batch.drop_outputs'
    out['inputs'] = {item.name: item.as_dict() for item in config.inputs}
    out['held'] = {k: v for k, v in config.base.as_dict().items() if k not in config.names}
    out['glide_duration_s'] = config.glide_duration_s
    if config.failures:
        out['failures'] = {
            item.name: {**item.as_dict(), 'drops': int(result.flew(item.name).sum())}
            for item in config.failures
        }
    out['config'] = config.source
    return out


def _mean(values: np.ndarray) -> Optional[float]:
    return float(np.mean(values)) if len(values) else None


#: How each unit's values are printed in the table.
_FORMATS = {'N': '.1f', 'm': '.2f', 's': '.3f', 'Pa': '.1f', '1': '.4f'}


def format_table(result: DesignLoads) -> str:
    """The statistics as a plain-text table, one block per output."""
    blocks = []
    for output in result.outputs:
        if len(result.outputs) > 1 or output != DEFAULT_OUTPUT:
            spec = OUTPUTS_BY_NAME[output]
            blocks.append(f'{output} ({spec.unit_label}): {spec.definition}')
        blocks.append(_output_table(result, output))
    for name in result.failure_names:
        flew = int(result.flew(name).sum())
        blocks.append(
            f'{name}: {flew} of {result.samples} drops flew it ({flew / result.samples:.3g});'
            ' the figures above include them'
        )
    return '\n'.join(blocks)


def _output_table(result: DesignLoads, output: str) -> str:
    stats = result.outputs[output]
    unit = OUTPUTS_BY_NAME[output].unit
    shown = '' if unit == '1' else f' {unit}'
    fmt = _FORMATS[unit]
    label = 'peak force N' if output == DEFAULT_OUTPUT else f'value{shown}'
    lines = [f'{"percentile":>12}  {label:>14}  {"95% interval" + shown:>27}']
    for key, iv in stats.percentiles.items():
        lines.append(
            f'{key + " %":>12}  {iv.value:14{fmt}}  '
            f'[{iv.ci95_low:12{fmt}}, {iv.ci95_high:12{fmt}}]'
        )
    n, k, defined = result.samples, stats.tolerance_rank, stats.defined
    if stats.tolerance_bound_95_95 is not None:
        lines.append(
            f'95/95 upper tolerance bound: {stats.tolerance_bound_95_95:{fmt}}{shown} '
            f'(order statistic {k} of {len(defined)}, distribution-free)'
        )
    else:
        lines.append(
            f'95/95 upper tolerance bound: none ({len(defined)} drops have a value, at least '
            f'{MIN_TOLERANCE_SAMPLES} are needed)'
        )
    if stats.limit is not None and stats.exceedance_probability is not None:
        p = stats.exceedance_probability
        what = 'peak' if output == DEFAULT_OUTPUT else output
        lines.append(
            f'P({what} > {stats.limit:g}{shown}) = {p.value:.3g}, 95% interval '
            f'[{p.ci95_low:.3g}, {p.ci95_high:.3g}] (Clopper-Pearson)'
        )
    if OUTPUTS_BY_NAME[output].optional:
        f = stats.undefined_fraction
        lines.append(
            f'no value: {stats.undefined} of {n} drops ({f.value:.3g}, 95% interval '
            f'[{f.ci95_low:.3g}, {f.ci95_high:.3g}]) have none (its definition above says '
            'when); the figures above are of the others'
        )
    moments = 'no drop has a value'
    if len(defined) > 1:
        moments = (
            f'mean {np.mean(defined):{fmt}}{shown}, std {np.std(defined, ddof=1):{fmt}}{shown}'
        )
    lines.append(
        f'{moments}; N = {n}, seed {result.seed}, {result.seconds:.2f} s '
        f'({n / result.seconds:,.0f} drops/s)'
    )
    return '\n'.join(lines)


def write_results(out: Path, config: LoadsConfig, result: DesignLoads) -> None:
    """Write loads.json, loads.csv and the figures into ``out`` (created if needed).

    ``loads.csv``: every drop's varied inputs, its failures (1 for one it flew, else 0), then
    ``peak_force_n, peak_time_s`` (the default output) or the outputs asked, a blank cell
    where a drop has no value. All or
    none: they are written to a hidden folder first (:func:`write_results_whole`).
    """
    write_results_whole(out, lambda folder: _write_files(folder, config, result))


def _write_files(out: Path, config: LoadsConfig, result: DesignLoads) -> None:
    from .plots import loads_figure

    (out / 'loads.json').write_text(
        json.dumps(record(config, result), indent=2) + '\n', encoding='utf-8'
    )
    outputs = list(result.outputs)
    if outputs == [DEFAULT_OUTPUT]:
        columns = {'peak_force_n': result.peak_force_n, 'peak_time_s': result.peak_time_s}
    else:
        columns = {name: result.outputs[name].values for name in outputs}
    header = ','.join([*result.names, *result.failure_names, *columns])
    table = np.column_stack([result.inputs, result.failed, *columns.values()])
    with open(out / 'loads.csv', 'w', encoding='utf-8', newline='') as stream:
        stream.write(header + '\n')
        for start in range(0, len(table), CHUNK_SIZE):
            chunk = table[start : start + CHUNK_SIZE]
            if not np.isnan(chunk).any():
                np.savetxt(stream, chunk, fmt='%.9g', delimiter=',')
                continue
            cells = np.char.mod('%.9g', chunk)
            cells[np.isnan(chunk)] = ''
            stream.writelines(','.join(row) + '\n' for row in cells)
    for output, name in zip(outputs, figure_names(outputs), strict=True):
        loads_figure(result, out / name, output)


def figure_names(outputs: Sequence[str]) -> tuple[str, ...]:
    """The figure of each output: ``loads.png`` for one, ``loads_<output>.png`` for several."""
    if len(outputs) == 1:
        return ('loads.png',)
    return tuple(f'loads_{output}.png' for output in outputs)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the study; exit status 0 on success, 2 on bad input."""
    return run_tool(PROG, _run, build_parser().parse_args(argv))


def parse_limits(texts: Sequence[str], outputs: Sequence[str]) -> dict[str, float]:
    """``--limit NAME=VALUE`` options as ``{name: value}``; each an output studied here."""
    limits = {}
    for text in texts:
        name, sep, value_text = text.partition('=')
        name = name.strip()
        if not sep:
            raise UsageError(f'--limit {text!r}: expected NAME=VALUE')
        if name not in OUTPUTS_BY_NAME:
            raise UsageError(f'--limit {text!r}: unknown output {name!r}')
        if name not in outputs:
            raise UsageError(f'--limit {text!r}: {name} is not among --output {",".join(outputs)}')
        if name in limits:
            raise UsageError(f'--limit {text!r}: {name} has a limit already')
        try:
            value = float(value_text)
        except ValueError:
            raise UsageError(f'--limit {text!r}: {value_text!r} is not a number') from None
        if not math.isfinite(value):
            raise UsageError(f'--limit {text!r}: the limit must be finite')
        limits[name] = value
    return limits


def _run(args: argparse.Namespace) -> int:
    config = load_config(args.config if args.config is not None else default_config_path())
    samples, seed = samples_and_seed(
        args, config, DEFAULT_SAMPLES, DEFAULT_SEED, MIN_TOLERANCE_SAMPLES
    )
    # Per drop: its inputs, peak force and time, and the sorted copy of the statistics.
    where = '--samples' if args.samples is not None else f'{config.source}: samples ='
    check_fits_in_memory(where, samples, 8 * (len(config.names) + len(config.failures) + 3))
    limit = config.limit_load_n
    if args.limit_load_n is not None:
        try:
            limit = float(args.limit_load_n)
        except ValueError:
            raise UsageError(f'--limit-load-n {args.limit_load_n!r} is not a number') from None
        if not (np.isfinite(limit) and limit > 0.0):
            raise UsageError(f'--limit-load-n {limit} must be finite and > 0 N')
    try:
        outputs = parse_output_names(args.output)
    except ValueError as error:
        raise UsageError(f'--output {error}') from None
    limits = parse_limits(args.limit, outputs)
    if args.limit_load_n is not None and DEFAULT_OUTPUT not in outputs:
        raise UsageError(f'--limit-load-n is the limit of {DEFAULT_OUTPUT}, not among --output')
    if limit is not None and DEFAULT_OUTPUT in outputs:
        if DEFAULT_OUTPUT in limits and args.limit_load_n is not None:
            raise UsageError('give the peak force limit once: --limit-load-n or --limit')
        limits.setdefault(DEFAULT_OUTPUT, limit)
    place = run_place(args)
    refuse_results_dir(args.out, RESULT_FILES, ('loads_*.png',))
    with StudyRunner(place, PROG, samples, args.no_progress) as runner:
        result = run_design_loads(
            config, samples, seed, outputs=outputs, limits=limits, runner=runner
        )
    write_results(args.out, config, result)
    if args.json:
        print(json.dumps(record(config, result), indent=2))
    else:
        print(format_table(result))
        written = (*DATA_FILES, *figure_names(list(result.outputs)))
        print(f'wrote {args.out}/ ({", ".join(written)})')
    return ExitStatus.OK


if __name__ == '__main__':
    sys.exit(main())
