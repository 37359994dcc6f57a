"""``sobol_study``: global sensitivity of the maximum opening force, or of any drop output.

The paper's Section 3 studies the peak force; ``--output`` takes any output of
docs/outputs.md. A thin shell: it reads the study's bounds (``config/sobol.yaml``, the
paper's Table 4), evaluates the opening model through its vectorised batch
(:func:`parafoil_sim.model.batch.drop_outputs`, every output in one pass, the same model
module as the node), runs the chosen estimator on each output and writes ``indices.json``,
``indices.csv``, ``indices.png`` and, with ``--convergence``, ``convergence.json`` and
``convergence.png`` under ``--out``. Several outputs share one design and one batch run:
``indices.json`` then holds one record per output under its name, and each output has its
``indices_<NAME>.csv`` and ``indices_<NAME>.png``.

Sobol indices need a value for every drop: when some drops of the design have none (they land
before the output is defined, or their glide does not settle within the window), the study
stops with exit status 2, saying how many and which bound to raise, and writes nothing.

Bad input (configuration, options, an output directory that already holds results) gives a
message and exit status 2 before anything is computed or written.
"""

import argparse
import csv
import json
import math
from pathlib import Path
import sys
import time
from typing import Optional, Sequence

import numpy as np

from ..cli import (
    check_fits_in_memory,
    ExitStatus,
    int_option,
    progress_bar,
    refuse_results_dir,
    run_tool,
    UsageError,
)
from ..cli_studies import add_output_options, study_parser
from ..model.batch import BatchOutputs, drop_outputs, peak_forces
from ..model.outputs import GLIDE_OUTPUTS, OUTPUTS_BY_NAME, parse_output_names
from ..result_files import write_results_whole
from .estimators import (
    convergence,
    METHODS,
    sobol_indices_by_output,
    SobolIndices,
    study_method,
)
from .study_config import default_config_path, load_config, StudyConfig

PROG = 'sobol_study'
DEFAULT_OUT_DIR = 'sobol_results'
RESULT_FILES = ('indices.json', 'indices.csv', 'indices.png')
CONVERGENCE_FILES = ('convergence.json', 'convergence.png')
#: The files of a study of several outputs, one CSV and PNG per output.
RESULT_PATTERNS = ('indices_*.*',)
DEFAULT_OUTPUT = 'peak_force_n'


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``sobol_study``."""
    parser = study_parser(
        PROG,
        'Sobol global sensitivity study of the maximum opening force (paper Section 3). '
        'Writes indices.json, indices.csv, indices.png (and convergence.json, '
        'convergence.png) to --out and prints the table.',
        'study bounds (YAML); default: the installed config/sobol.yaml (Table 4)',
        'base samples N (a power of two for saltelli); default from the config',
        'sampling seed (default: config)',
    )
    parser.add_argument(
        '--second-order', action='store_true', help='also estimate S2 (saltelli only)'
    )
    parser.add_argument(
        '--method',
        choices=list(METHODS),
        default='saltelli',
        help='saltelli: SALib Sobol sampling and analysis; paper: Eqs. 18-21 on two Latin '
        'hypercubes',
    )
    parser.add_argument(
        '--output',
        default=DEFAULT_OUTPUT,
        metavar='NAME[,NAME...]',
        help='the drop outputs to study (docs/outputs.md), one design and one batch run for '
        'all; default %(default)s',
    )
    parser.add_argument(
        '--convergence',
        default=None,
        metavar='N1,N2,...',
        help='also run the study at each N and write convergence.json/.png (Fig. 10)',
    )
    add_output_options(parser, DEFAULT_OUT_DIR)
    return parser


def parse_sizes(text: str, method) -> list:
    """Parse ``N1,N2,...`` into sorted unique sample sizes valid for ``method``."""
    try:
        sizes = sorted({int(part) for part in text.split(',') if part.strip()})
    except ValueError:
        raise UsageError(
            f'--convergence {text!r}: expected integers separated by commas'
        ) from None
    if not sizes:
        raise UsageError('--convergence: no sample size given')
    for n in sizes:
        try:
            study_method(method).check_samples(n)
        except ValueError as error:
            raise UsageError(f'--convergence: {error}') from None
    return sizes


def make_model(config: StudyConfig, progress=None, evaluate=peak_forces):
    """The opening model in SALib's contract: X (M, D) in the inputs' units -> peak force, N.

    ``evaluate`` is :func:`~parafoil_sim.model.batch.peak_forces` or a function with its
    signature.
    """

    def model(x: np.ndarray) -> np.ndarray:
        return evaluate(
            x,
            names=config.names,
            base=config.base,
            glide_duration_s=config.glide_duration_s,
            progress=progress,
        ).peak_force_n

    return model


def make_outputs_model(config: StudyConfig, outputs: Sequence[str], progress=None):
    """The opening model in SALib's contract for several outputs: X (M, D) -> Y (M, K).

    One batch run gives every output (:func:`~parafoil_sim.model.batch.drop_outputs`);
    column k is ``outputs[k]``. A drop with no value for an output raises
    :class:`~parafoil_sim.cli.UsageError` saying how many and which bound to raise.
    """

    def model(x: np.ndarray) -> np.ndarray:
        values = drop_outputs(
            x,
            names=config.names,
            base=config.base,
            glide_duration_s=config.glide_duration_s,
            progress=progress,
            outputs=outputs,
        )
        for name in outputs:
            check_defined(config, x, values, name)
        return np.column_stack([values.column(name) for name in outputs])

    return model


def check_defined(config: StudyConfig, x: np.ndarray, values: BatchOutputs, name: str) -> None:
    """Raise :class:`UsageError` if some drops have no value of ``name``: how many and why."""
    undefined = values.undefined(name)
    count = int(undefined.sum())
    if count == 0:
        return
    if name in GLIDE_OUTPUTS:
        unsettled = undefined & ~values.settled_in_window
        landed = undefined & values.settled_in_window
    else:
        unsettled = np.zeros_like(undefined)
        landed = undefined
    reasons = []
    if landed.any():
        if 'deploy_altitude_m' in config.names:
            lowest = x[landed, config.names.index('deploy_altitude_m')].min()
            where = f'the lowest drawn {lowest:.1f} m'
        else:
            where = f'held at {config.base.deploy_altitude_m:g} m'
        reasons.append(
            f'{int(landed.sum())} land before it is defined (raise deploy_altitude_m, {where})'
        )
    if unsettled.any():
        reasons.append(
            f'{int(unsettled.sum())} have not settled within 1 deg of the glide angle by the end '
            f'of the window (raise glide_duration_s, now {config.glide_duration_s:g} s)'
        )
    raise UsageError(
        f'--output {name}: no value for {count} of {len(undefined)} drops: '
        f'{"; ".join(reasons)}; Sobol indices need every drop; nothing written'
    )


def format_table(result: SobolIndices, output: str = DEFAULT_OUTPUT) -> str:
    """The indices as a plain-text table, one row per input."""
    width = max(len('input'), *(len(name) for name in result.names))
    level = f'{100 * result.conf_level:g}%'
    lines = [
        f'{"input":<{width}}  {"S1":>8}  {"±" + level:>8}  {"ST":>8}  {"±" + level:>8}',
    ]
    for j, name in enumerate(result.names):
        lines.append(
            f'{name:<{width}}  {result.S1[j]:8.4f}  {result.S1_conf[j]:8.4f}  '
            f'{result.ST[j]:8.4f}  {result.ST_conf[j]:8.4f}'
        )
    lines.append(
        f'sum S1 = {np.sum(result.S1):.4f}, sum ST = {np.sum(result.ST):.4f}; '
        f'{result.method}, N = {result.samples}, {result.evaluations} evaluations, '
        f'{result.seconds:.2f} s, seed {result.seed}; {_output_moments(result, output)}'
    )
    return '\n'.join(lines)


def _output_moments(result: SobolIndices, output: str) -> str:
    if output == DEFAULT_OUTPUT:
        return f'peak force mean {result.output_mean:.1f} N, std {result.output_std:.1f} N'
    unit = OUTPUTS_BY_NAME[output].unit
    unit = '' if unit == '1' else f' {unit}'
    return f'{output} mean {result.output_mean:.6g}{unit}, std {result.output_std:.6g}{unit}'


def output_title(output: str) -> str:
    """``name (unit): definition``, the heading of one output's results."""
    spec = OUTPUTS_BY_NAME[output]
    return f'{output} ({spec.unit_label}): {spec.definition}'


def _study_record(config: StudyConfig, result: SobolIndices, output: str) -> dict:
    record = result.as_dict()
    record['output'] = output
    record['model'] = 'parafoil_sim.model.batch.drop_outputs'
    record['inputs'] = {item.name: item.as_dict() for item in config.inputs}
    record['held'] = {
        name: value for name, value in config.base.as_dict().items() if name not in config.names
    }
    record['glide_duration_s'] = config.glide_duration_s
    record['config'] = config.source
    return record


def write_results(out: Path, config: StudyConfig, results: dict[str, SobolIndices]) -> None:
    """Write indices.json and, per output, its CSV and PNG.

    One output: ``indices.json`` (its record), ``indices.csv``, ``indices.png``. Several:
    ``indices.json`` holds one record per output under its name, and each output has
    ``indices_<NAME>.csv`` and ``indices_<NAME>.png``.
    """
    from .plots import indices_bar_chart

    if len(results) == 1:
        ((output, result),) = results.items()
        record = _study_record(config, result, output)
        suffixes = {output: ''}
    else:
        record = {name: _study_record(config, r, name) for name, r in results.items()}
        suffixes = {name: f'_{name}' for name in results}
    (out / 'indices.json').write_text(json.dumps(record, indent=2) + '\n', encoding='utf-8')
    for output, result in results.items():
        suffix = suffixes[output]
        _write_indices_csv(out / f'indices{suffix}.csv', result)
        title = None
        if output != DEFAULT_OUTPUT or suffix:
            title = (
                f'{output}: {result.method}, N = {result.samples}, '
                f'{result.evaluations} evaluations, {100 * result.conf_level:g} % intervals'
            )
        indices_bar_chart(result, out / f'indices{suffix}.png', title=title)


def _write_indices_csv(path: Path, result: SobolIndices) -> None:
    with open(path, 'w', newline='', encoding='utf-8') as stream:
        writer = csv.writer(stream)
        writer.writerow(['name', 'S1', 'S1_conf', 'ST', 'ST_conf'])
        for j, name in enumerate(result.names):
            writer.writerow(
                [name]
                + [
                    repr(float(v[j]))
                    for v in (result.S1, result.S1_conf, result.ST, result.ST_conf)
                ]
            )


def write_convergence(
    out: Path, config: StudyConfig, results: Sequence[SobolIndices], output: str
) -> None:
    """Write convergence.json and convergence.png (of one output)."""
    from .plots import convergence_chart

    record = {
        'method': results[0].method,
        'names': list(results[0].names),
        'samples': [r.samples for r in results],
        'evaluations': [r.evaluations for r in results],
        'seconds': [r.seconds for r in results],
        'seed': results[0].seed,
        'conf_level': results[0].conf_level,
        'output': output,
        'config': config.source,
    }
    for key in ('S1', 'S1_conf', 'ST', 'ST_conf'):
        record[key] = [[float(v) for v in getattr(r, key)] for r in results]
    (out / 'convergence.json').write_text(json.dumps(record, indent=2) + '\n', encoding='utf-8')
    convergence_chart(results, out / 'convergence.png')


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the study; exit status 0 on success, 2 on bad input (see :class:`.ExitStatus`)."""
    return run_tool(PROG, _run, build_parser().parse_args(argv))


def _run(args: argparse.Namespace) -> int:
    config = load_config(args.config if args.config is not None else default_config_path())
    samples = int_option(args.samples, '--samples', config.samples, 1)
    seed = int_option(args.seed, '--seed', config.seed, 0)
    method = METHODS[args.method]
    try:
        method.check_samples(samples)
    except ValueError as error:
        raise UsageError(f'--samples: {error}') from None
    if args.second_order and not method.second_order:
        raise UsageError('--second-order needs --method saltelli (SALib)')
    sizes = parse_sizes(args.convergence, method) if args.convergence else []
    try:
        outputs = parse_output_names(args.output)
    except ValueError as error:
        raise UsageError(f'--output {error}') from None
    if sizes and len(outputs) > 1:
        raise UsageError('--convergence takes one --output; run it once per output')
    refuse_results_dir(args.out, RESULT_FILES + CONVERGENCE_FILES, RESULT_PATTERNS)

    dims = len(config.names)
    # Per base sample: the design's rows (D inputs and the output each), before SALib runs.
    where = '--samples' if args.samples is not None else f'{config.source}: samples ='
    row_bytes = 8 * (dims + 1)
    check_fits_in_memory(
        where, samples, row_bytes * method.evaluations(1, dims, args.second_order)
    )
    for n in sizes:
        check_fits_in_memory('--convergence', n, row_bytes * method.evaluations(1, dims))
    total = method.evaluations(samples, dims, args.second_order) + sum(
        method.evaluations(n, dims) for n in sizes
    )
    common = {
        'num_resamples': config.num_resamples,
        'conf_level': config.conf_level,
        'method': method,
    }
    bar = progress_bar(total, PROG, disabled=args.no_progress)
    model = make_outputs_model(config, outputs, progress=bar.update if bar is not None else None)
    started = time.perf_counter()
    try:
        results = sobol_indices_by_output(
            model,
            outputs,
            config.names,
            config.to_physical,
            samples=samples,
            seed=seed,
            second_order=args.second_order,
            **common,
        )
        series = (
            convergence(
                lambda x: model(x)[:, 0],
                config.names,
                config.to_physical,
                sizes,
                seed=seed,
                **common,
            )
            if sizes
            else []
        )
    finally:
        if bar is not None:
            bar.close()
    elapsed = time.perf_counter() - started

    def write(folder: Path) -> None:
        write_results(folder, config, results)
        if series:
            write_convergence(folder, config, series, outputs[0])

    write_results_whole(args.out, write)
    for output, result in results.items():
        if len(results) > 1 or output != DEFAULT_OUTPUT:
            print(output_title(output))
        print(format_table(result, output))
        if result.S2 is not None:
            print('second order S2 (row i, column j > i):')
            for i, name in enumerate(result.names):
                cells = [
                    f'{result.S2[i, j]:8.4f}'
                    if j > i and math.isfinite(result.S2[i, j])
                    else ' ' * 8
                    for j in range(dims)
                ]
                print(f'  {name:<20}' + '  '.join(cells))
    if series:
        print(
            f'convergence: N = {", ".join(str(r.samples) for r in series)} '
            f'({sum(r.evaluations for r in series)} evaluations)'
        )
    print(f'wrote {args.out}/ in {elapsed:.2f} s')
    return ExitStatus.OK


if __name__ == '__main__':
    sys.exit(main())
