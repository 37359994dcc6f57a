"""``sobol_study``: global sensitivity of the maximum opening force (the paper's Section 3).

A thin shell: it reads the study's bounds (``config/sobol.yaml``, the paper's Table 4),
evaluates the opening model through its vectorised batch
(:func:`parafoil_sim.model.batch.peak_forces`, the same model module as the node), runs the
chosen estimator and writes ``indices.json``, ``indices.csv``, ``indices.png`` and, with
``--convergence``, ``convergence.json`` and ``convergence.png`` under ``--out``.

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

from ..cli import ExitStatus, progress_bar, UsageError
from ..model.batch import peak_forces
from ..model.parameters import InputError
from .estimators import convergence, METHODS, sobol_indices, SobolIndices, study_method
from .study_config import ConfigError, default_config_path, load_config, StudyConfig

PROG = 'sobol_study'
DEFAULT_OUT_DIR = 'sobol_results'
RESULT_FILES = ('indices.json', 'indices.csv', 'indices.png')
CONVERGENCE_FILES = ('convergence.json', 'convergence.png')


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``sobol_study``."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description=(
            'Sobol global sensitivity study of the maximum opening force (paper Section 3). '
            'Writes indices.json, indices.csv, indices.png (and convergence.json, '
            'convergence.png) to --out and prints the table.'
        ),
    )
    parser.add_argument(
        '--config',
        type=Path,
        default=None,
        help='study bounds (YAML); default: the installed config/sobol.yaml (Table 4)',
    )
    parser.add_argument(
        '--samples',
        type=int,
        default=None,
        help='base samples N (a power of two for saltelli); default from the config',
    )
    parser.add_argument('--seed', type=int, default=None, help='sampling seed (default: config)')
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
        '--convergence',
        default=None,
        metavar='N1,N2,...',
        help='also run the study at each N and write convergence.json/.png (Fig. 10)',
    )
    parser.add_argument(
        '--out',
        type=Path,
        default=Path(DEFAULT_OUT_DIR),
        help=f'output directory (default: {DEFAULT_OUT_DIR}); refused if it holds results',
    )
    parser.add_argument(
        '--no-progress', action='store_true', help='no progress bar on stderr for long runs'
    )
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


def check_output_dir(out: Path) -> None:
    """Refuse an output path that is a file or a directory that already holds results."""
    if out.exists() and not out.is_dir():
        raise UsageError(f'--out {out} exists and is not a directory')
    if out.is_dir():
        names = RESULT_FILES + CONVERGENCE_FILES
        present = [name for name in names if (out / name).exists()]
        if present:
            raise UsageError(
                f'--out {out} already holds results ({", ".join(present)}); '
                'choose a new directory or remove them; nothing was overwritten'
            )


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


def format_table(result: SobolIndices) -> str:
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
        f'{result.seconds:.2f} s, seed {result.seed}; '
        f'peak force mean {result.output_mean:.1f} N, std {result.output_std:.1f} N'
    )
    return '\n'.join(lines)


def _study_record(config: StudyConfig, result: SobolIndices) -> dict:
    record = result.as_dict()
    record['output'] = 'peak_force_n'
    record['model'] = 'parafoil_sim.model.batch.peak_forces'
    record['inputs'] = {item.name: item.as_dict() for item in config.inputs}
    record['held'] = {
        name: value for name, value in config.base.as_dict().items() if name not in config.names
    }
    record['glide_duration_s'] = config.glide_duration_s
    record['config'] = config.source
    return record


def write_results(out: Path, config: StudyConfig, result: SobolIndices) -> None:
    """Write indices.json, indices.csv and indices.png."""
    from .plots import indices_bar_chart

    (out / 'indices.json').write_text(
        json.dumps(_study_record(config, result), indent=2) + '\n', encoding='utf-8'
    )
    with open(out / 'indices.csv', 'w', newline='', encoding='utf-8') as stream:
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
    indices_bar_chart(result, out / 'indices.png')


def write_convergence(out: Path, config: StudyConfig, results: Sequence[SobolIndices]) -> None:
    """Write convergence.json and convergence.png."""
    from .plots import convergence_chart

    record = {
        'method': results[0].method,
        'names': list(results[0].names),
        'samples': [r.samples for r in results],
        'evaluations': [r.evaluations for r in results],
        'seconds': [r.seconds for r in results],
        'seed': results[0].seed,
        'conf_level': results[0].conf_level,
        'output': 'peak_force_n',
        'config': config.source,
    }
    for key in ('S1', 'S1_conf', 'ST', 'ST_conf'):
        record[key] = [[float(v) for v in getattr(r, key)] for r in results]
    (out / 'convergence.json').write_text(json.dumps(record, indent=2) + '\n', encoding='utf-8')
    convergence_chart(results, out / 'convergence.png')


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Run the study; exit status 0 on success, 2 on bad input (see :class:`.ExitStatus`)."""
    args = build_parser().parse_args(argv)
    try:
        return _run(args)
    except (UsageError, ConfigError, InputError) as error:
        print(f'{PROG}: error: {error}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    except KeyboardInterrupt:
        print(f'{PROG}: interrupted; nothing written', file=sys.stderr)
        return ExitStatus.INTERRUPTED


def _run(args: argparse.Namespace) -> int:
    config = load_config(args.config if args.config is not None else default_config_path())
    samples = config.samples if args.samples is None else args.samples
    seed = config.seed if args.seed is None else args.seed
    if seed < 0:
        raise UsageError(f'--seed {seed}: the seed must be >= 0')
    method = METHODS[args.method]
    try:
        method.check_samples(samples)
    except ValueError as error:
        raise UsageError(f'--samples: {error}') from None
    if args.second_order and not method.second_order:
        raise UsageError('--second-order needs --method saltelli (SALib)')
    sizes = parse_sizes(args.convergence, method) if args.convergence else []
    check_output_dir(args.out)

    dims = len(config.names)
    total = method.evaluations(samples, dims, args.second_order) + sum(
        method.evaluations(n, dims) for n in sizes
    )
    common = {
        'num_resamples': config.num_resamples,
        'conf_level': config.conf_level,
        'method': method,
    }
    bar = progress_bar(total, PROG, disabled=args.no_progress)
    model = make_model(config, progress=bar.update if bar is not None else None)
    started = time.perf_counter()
    try:
        result = sobol_indices(
            model,
            config.names,
            config.to_physical,
            samples=samples,
            seed=seed,
            second_order=args.second_order,
            **common,
        )
        series = (
            convergence(model, config.names, config.to_physical, sizes, seed=seed, **common)
            if sizes
            else []
        )
    finally:
        if bar is not None:
            bar.close()
    elapsed = time.perf_counter() - started

    args.out.mkdir(parents=True, exist_ok=True)
    write_results(args.out, config, result)
    if series:
        write_convergence(args.out, config, series)
    print(format_table(result))
    if result.S2 is not None:
        print('second order S2 (row i, column j > i):')
        for i, name in enumerate(result.names):
            cells = [
                f'{result.S2[i, j]:8.4f}' if j > i and math.isfinite(result.S2[i, j]) else ' ' * 8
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
