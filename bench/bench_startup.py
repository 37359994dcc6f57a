"""Whole commands and the batch, installed builds side by side in one run (`make bench`).

Figures, per build: the whole ``simulate_opening --json`` command, the whole
``sobol_study --samples 4096 --out <tmp>`` command (each the installed executable of the
build's own venv, started from a temporary directory; wall seconds, and the CPU seconds of
its process tree, which a busy machine disturbs less), and the batch's drops/s on the 28 672
drops of a Table 4 study (in a fresh child of the build's venv, after one warm-up call).
Rounds alternate between the builds (A B C, then B C A, ...), the first round is not timed
(it fills each build's caches), and the median of the rounds is quoted, so a machine whose
load drifts moves every build alike. Nothing here is tuned to a target; the verdict printed is
the measured one.

A build is a checkout with its own venv made by its own Makefile (``make venv``): its pins,
its install, its compiled model. ``--build NAME=DIR`` adds one (repeatable); this tree is
always ``this``. Without ``--build``, the first wave's build (``--baseline-commit``, default
4ad8a09) is exported with ``git archive`` into ``~/.cache/parafoil_sim/bench/<commit>`` and
its venv made there (minutes, once).
"""

import argparse
import json
import os
from pathlib import Path
import resource
import statistics
import subprocess
import sys
import tempfile
import time

REPO = Path(__file__).resolve().parents[1]
BASELINE_COMMIT = '4ad8a09'
SAMPLES = 4096

# Runs in a child of one build's venv; prints one JSON line: the batch's drops per second.
BATCH_CHILD = r"""
import json, statistics, time
import numpy as np
from parafoil_sim.model.batch import peak_forces
LOW = np.array([1000.0, 100.0, 50.0, 100.0, 30.0])
HIGH = np.array([4000.0, 400.0, 80.0, 7000.0, 90.0])
x = LOW + (HIGH - LOW) * np.random.default_rng(0).random((28672, 5))
peak_forces(x[:64])  # numba's start-up and the cache load, not timed
times = []
for _ in range(3):
    t = time.perf_counter()
    peak_forces(x)
    times.append(time.perf_counter() - t)
print(json.dumps({'drops_per_s': len(x) / statistics.median(times)}))
"""


def exported_build(commit: str) -> Path:
    """The build of ``commit``: exported once into the user's cache, its venv made there."""
    target = Path.home() / '.cache' / 'parafoil_sim' / 'bench' / commit
    if not (target / 'Makefile').exists():
        target.mkdir(parents=True, exist_ok=True)
        archive = subprocess.run(
            ['git', '-C', str(REPO), 'archive', commit], check=True, capture_output=True
        ).stdout
        subprocess.run(['tar', '-x', '-C', str(target)], input=archive, check=True)
    subprocess.run(['make', '-C', str(target), 'venv'], check=True, capture_output=True)
    return target


def environment(build: Path) -> dict:
    env = {
        key: value
        for key, value in os.environ.items()
        if key not in ('PYTHONPATH', 'VIRTUAL_ENV', 'AMENT_PREFIX_PATH')
    }
    venv = build / '.venv'
    env['PATH'] = f'{venv / "bin"}:{env.get("PATH", "")}'
    env['AMENT_PREFIX_PATH'] = str(venv)
    env['MPLBACKEND'] = 'Agg'
    return env


def whole_command(build: Path, executable: str, *argv: str) -> tuple[float, float]:
    """Wall and CPU (user + system, its whole tree) seconds of one installed executable."""
    with tempfile.TemporaryDirectory() as here:
        argv = [a.replace('{tmp}', here) for a in argv]
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.perf_counter()
        subprocess.run(
            [str(build / '.venv' / 'bin' / executable), *argv],
            env=environment(build),
            check=True,
            capture_output=True,
            cwd=here,
        )
        wall = time.perf_counter() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def batch_drops_per_s(build: Path) -> float:
    with tempfile.TemporaryDirectory() as here:
        done = subprocess.run(
            [str(build / '.venv' / 'bin' / 'python'), '-c', BATCH_CHILD],
            env=environment(build),
            check=True,
            capture_output=True,
            text=True,
            cwd=here,  # not a source tree: the installed package is imported
        )
    return json.loads(done.stdout.strip().splitlines()[-1])['drops_per_s']


COMMANDS = {
    'simulate_opening --json': ('simulate_opening', '--json'),
    f'sobol_study --samples {SAMPLES}': (
        'sobol_study',
        '--samples',
        str(SAMPLES),
        '--out',
        '{tmp}/r',
    ),
}
BATCH = 'batch, 28 672 Table 4 drops (drops/s)'
STUDY_WALL = f'sobol_study --samples {SAMPLES}, wall (s)'


def measure_round(build: Path) -> dict:
    """One measurement of every figure of ``build``."""
    figures = {}
    for label, command in COMMANDS.items():
        wall, cpu = whole_command(build, *command)
        figures[f'{label}, wall (s)'] = wall
        figures[f'{label}, CPU (s)'] = cpu
    figures[BATCH] = batch_drops_per_s(build)
    return figures


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        '--build',
        action='append',
        default=[],
        metavar='NAME=DIR',
        help='a checkout with its own .venv (make venv); repeatable',
    )
    parser.add_argument('--baseline-commit', default=BASELINE_COMMIT)
    parser.add_argument('--rounds', type=int, default=9, help='timed rounds (after one untimed)')
    parser.add_argument('--json', type=Path, default=None, help='also write the figures here')
    args = parser.parse_args()
    builds = {}
    for item in args.build:
        name, _, directory = item.partition('=')
        builds[name] = Path(directory).resolve()
    if not builds:
        builds[args.baseline_commit] = exported_build(args.baseline_commit)
    builds['this'] = REPO
    for name, build in builds.items():
        if not (build / '.venv' / 'bin' / 'sobol_study').exists():
            parser.error(f'{name}: {build} has no installed build; run make venv there')

    names = list(builds)
    values = {name: {} for name in names}
    for round_ in range(args.rounds + 1):
        order = names[round_ % len(names) :] + names[: round_ % len(names)]
        for name in order:
            figures = measure_round(builds[name])
            if round_:  # the first round fills the caches
                for figure, value in figures.items():
                    values[name].setdefault(figure, []).append(value)
        print(f'round {round_} of {args.rounds} done', file=sys.stderr)

    medians = {
        name: {figure: statistics.median(v) for figure, v in figures.items()}
        for name, figures in values.items()
    }
    base = names[0]
    print(
        f'medians of {args.rounds} rounds, builds alternating; cpu count {os.cpu_count()}, '
        f'load average {os.getloadavg()[0]:.1f} at the end'
    )
    header = f'{"figure":<44}' + ''.join(f'{name:>12}' for name in names)
    print(header + ''.join(f'{name + "/" + base:>16}' for name in names[1:]))
    for figure in medians[base]:
        row = f'{figure:<44}' + ''.join(f'{medians[n][figure]:>12.4g}' for n in names)
        ratios = ''.join(f'{medians[n][figure] / medians[base][figure]:>16.2f}' for n in names[1:])
        print(row + ratios)
    met = medians['this'][STUDY_WALL] <= medians[base][STUDY_WALL]
    verdict = 'met' if met else 'NOT met'
    print(f'target sobol_study --samples {SAMPLES} no slower than {base}: {verdict}')
    if args.json is not None:
        record = {'builds': {n: str(b) for n, b in builds.items()}, 'rounds': args.rounds}
        record.update(medians=medians, values=values, load_average=os.getloadavg()[0])
        args.json.write_text(json.dumps(record, indent=2) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
