"""Model timings, this tree against a baseline commit, side by side in one run (`make bench`).

Figures: one drop by the solver (in process, ms), one stepper step (us), the 28 672 drops of a
Table 4 study by the batch (drops/s), the first batch call of a fresh process (the import and,
for the compiled model, numba's start-up and its cache load), and the whole
``simulate_opening --json`` command. Each figure is measured in fresh child processes that
alternate between the two trees (A B A B ...), and the median of the repeats is quoted, so a
machine whose load drifts moves both alike.

The baseline is the commit before the one definition (``--baseline-commit``, default
9619247), exported with ``git archive`` into a temporary directory; ``--baseline DIR`` uses a
tree that is already there.
"""

import argparse
import json
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

REPO = Path(__file__).resolve().parents[1]
BASELINE_COMMIT = '9619247'

# Runs inside a child, with PYTHONPATH at one tree; prints one JSON line.
CHILD = r"""
import json, statistics, sys, time
t0 = time.perf_counter()
import numpy as np
from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.batch import peak_forces
from parafoil_sim.model.stepper import OpeningStepper
imported = time.perf_counter() - t0
LOW = np.array([1000.0, 100.0, 50.0, 100.0, 30.0])
HIGH = np.array([4000.0, 400.0, 80.0, 7000.0, 90.0])
x = LOW + (HIGH - LOW) * np.random.default_rng(0).random((28672, 5))
t0 = time.perf_counter()
peak_forces(x[:64])
first_batch = time.perf_counter() - t0
def median_s(fn, repeats):
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)
inputs = OpeningInputs()
simulate_drop(inputs)
solver = median_s(lambda: simulate_drop(inputs), 21)
batch = median_s(lambda: peak_forces(x), 3)
steps = []
for _ in range(5):
    stepper = OpeningStepper(inputs)
    t = time.perf_counter()
    stepper.advance_to(inputs.t_f2_s + 10.0)
    steps.append((time.perf_counter() - t) / stepper.steps_taken)
ticks = []
for _ in range(5):
    stepper = OpeningStepper(inputs)
    t = time.perf_counter()
    for k in range(1, 576):  # the node's 50 Hz ticks over the drop, each a call and a sample
        stepper.advance_to(0.02 * k)
    ticks.append((time.perf_counter() - t) / 575)
print(json.dumps({'import_s': imported, 'first_batch_s': first_batch, 'solver_s': solver,
                  'batch_s': batch, 'step_s': statistics.median(steps),
                  'tick_s': statistics.median(ticks)}))
"""


def baseline_tree(args) -> Path:
    """The baseline sources: ``--baseline`` or the commit exported into a temporary dir."""
    if args.baseline is not None:
        return args.baseline
    target = Path(tempfile.mkdtemp(prefix='parafoil-baseline-'))
    archive = subprocess.run(
        ['git', '-C', str(REPO), 'archive', args.baseline_commit, 'parafoil_sim', 'config'],
        check=True,
        capture_output=True,
    ).stdout
    subprocess.run(['tar', '-x', '-C', str(target)], input=archive, check=True)
    return target


def compile_bytecode(tree: Path) -> None:
    """Compile a tree's bytecode, as an install does.

    PYTHONDONTWRITEBYTECODE is set on these machines, so a tree on PYTHONPATH would compile
    its sources again in every timed child.
    """
    subprocess.run(
        [sys.executable, '-m', 'compileall', '-q', str(tree / 'parafoil_sim')],
        check=True,
        capture_output=True,
    )


def child_env(tree: Path) -> dict:
    env = dict(os.environ)
    env['PYTHONPATH'] = str(tree)
    return env


def in_process(tree: Path) -> dict:
    done = subprocess.run(
        [sys.executable, '-c', CHILD],
        env=child_env(tree),
        check=True,
        capture_output=True,
        text=True,
        cwd=tempfile.gettempdir(),  # not the repository: '-c' puts the working dir first
    )
    return json.loads(done.stdout.strip().splitlines()[-1])


def command_s(tree: Path, module: str, *argv: str) -> float:
    start = time.perf_counter()
    subprocess.run(
        [sys.executable, '-m', module, *argv],
        env=child_env(tree),
        check=True,
        capture_output=True,
        cwd=tempfile.gettempdir(),
    )
    return time.perf_counter() - start


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--baseline', type=Path, default=None, help='baseline source tree')
    parser.add_argument('--baseline-commit', default=BASELINE_COMMIT)
    parser.add_argument('--repeats', type=int, default=3, help='child processes per tree')
    parser.add_argument('--command-repeats', type=int, default=7)
    args = parser.parse_args()
    trees = {'new': REPO, 'old': baseline_tree(args)}
    for tree in trees.values():
        compile_bytecode(tree)
    in_process(REPO)  # compiles the new tree's model once if its cache is cold
    runs = {name: [] for name in trees}
    for _ in range(args.repeats):
        for name, tree in trees.items():
            runs[name].append(in_process(tree))
    commands = {name: [] for name in trees}
    for _ in range(args.command_repeats):
        for name, tree in trees.items():
            commands[name].append(
                command_s(tree, 'parafoil_sim.offline.simulate_opening', '--json')
            )

    def med(name, key):
        return statistics.median(r[key] for r in runs[name])

    rows = [
        ('solver, one validation drop, in process', 'ms', lambda n: med(n, 'solver_s') * 1e3),
        ('stepper, one 1 ms RK4 step', 'us', lambda n: med(n, 'step_s') * 1e6),
        ('stepper, one 20 ms tick (advance_to + sample)', 'us', lambda n: med(n, 'tick_s') * 1e6),
        ('batch, 28 672 Table 4 drops', 'drops/s', lambda n: 28672 / med(n, 'batch_s')),
        ('import of the model', 's', lambda n: med(n, 'import_s')),
        ('first batch call (64 drops) in a fresh process', 's', lambda n: med(n, 'first_batch_s')),
        ('simulate_opening --json, whole command', 's', lambda n: statistics.median(commands[n])),
    ]
    print(
        f'old = {args.baseline_commit} ({trees["old"]}), new = this tree; medians of '
        f'{args.repeats} child processes each (commands: {args.command_repeats}), alternating'
    )
    print(f'{"figure":<50} {"unit":>8} {"old":>10} {"new":>10} {"new/old":>8}')
    for label, unit, value in rows:
        old, new = value('old'), value('new')
        print(f'{label:<50} {unit:>8} {old:>10.4g} {new:>10.4g} {new / old:>8.2f}')
    print(f'cpu count {os.cpu_count()}, load average {os.getloadavg()[0]:.1f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
