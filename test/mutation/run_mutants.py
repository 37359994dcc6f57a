"""`make mutate`: every mutant of mutants.py applied to a copy of parafoil_sim, model tests run.

For each row of :data:`mutants.MUTANTS` the package is copied to a temporary directory, the
one snippet is replaced, and the model tests run with that copy first on the path
(``python -P``, ``PYTHONPATH``: neither the work tree nor the installed package can shadow
it). The compiled engines are built from the very functions mutated, so each copy compiles
afresh: the copy carries no ``__pycache__``, ``NUMBA_CACHE_DIR`` points into its own temporary
directory, and the runner checks that the copy's numba cache folder
(``compiled.cache_dir()``, named by a hash of the model sources) lies there before it runs the
tests; no mutant can run machine code compiled from the unmutated sources. A mutant is
killed when a test fails (``-x``: the first failure ends the run), survives otherwise. An
unmutated copy runs first as the control: it must pass.

Usage: run_mutants.py [--list] [--claims] [--tests FILE ...] [NAME ...]

`--claims` runs the rows of :data:`claim_mutants.CLAIM_MUTANTS` instead, each against the
tests that back its accuracy claim (docs/testing.md, "Tolerances that match the claims").

Exit status: 0 if every mutant is killed or is a listed equivalent, 1 if one survives that is
not listed, 2 if a snippet is not found exactly once (the code moved: retarget the row) or
the control fails.
"""

import argparse
import os
from pathlib import Path
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, str(Path(__file__).resolve().parent))
from claim_mutants import CLAIM_MUTANTS, CLAIM_TESTS  # noqa: E402
from mutants import Mutant, MUTANTS  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
PACKAGE = REPO / 'parafoil_sim'
#: The model tests, fastest and most discriminating first (the run stops at a failure).
MODEL_TESTS = (
    'test/model/test_identities.py',
    'test/model/test_model_checks.py',
    'test/model/test_model_inputs.py',
    'test/model/test_model_agreement.py',
    'test/model/test_oracle.py',
    'test/model/test_batch_accuracy.py',
    'test/model/test_batch_contract.py',
    'test/model/test_batch_glide_peak.py',
    'test/model/test_system_mass.py',
    'test/model/test_ground_start.py',
)
TIMEOUT_S = 900
#: Prints where the package is imported from and where its compiled model would be cached.
_WHERE = (
    'import parafoil_sim; from parafoil_sim.model import compiled; '
    'print(parafoil_sim.__file__); print(compiled.cache_dir())'
)


def check_snippets(mutants) -> list[str]:
    """One line per row whose snippet is not in its file exactly once."""
    problems = []
    for m in mutants:
        path = PACKAGE / m.file
        if not path.is_file():
            problems.append(f'{m.name}: file parafoil_sim/{m.file} not found')
            continue
        count = path.read_text().count(m.snippet)
        if count != 1:
            what = 'snippet not found' if count == 0 else f'snippet found {count} times'
            problems.append(f'{m.name}: {what} in parafoil_sim/{m.file}: {m.snippet!r}')
    return problems


def run_tests(mutant: Mutant | None, tests=MODEL_TESTS) -> tuple[str, str, float]:
    """(outcome, first failing test or '', seconds) of the model tests on a mutated copy."""
    with tempfile.TemporaryDirectory(prefix='parafoil_mutant_') as tmp:
        copy = Path(tmp) / 'parafoil_sim'
        shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns('__pycache__'))
        if mutant is not None:
            path = copy / mutant.file
            path.write_text(path.read_text().replace(mutant.snippet, mutant.replacement))
        env = {
            **os.environ,
            'PYTHONPATH': tmp,
            'PYTHONDONTWRITEBYTECODE': '1',
            'NUMBA_CACHE_DIR': str(Path(tmp) / 'numba_cache'),
        }
        where = subprocess.run(
            [sys.executable, '-P', '-c', _WHERE],
            env=env,
            capture_output=True,
            text=True,
            cwd=REPO,
        )
        lines = where.stdout.splitlines()
        if len(lines) != 2 or not all(line.startswith(tmp) for line in lines):
            raise SystemExit(
                f'the copy and its numba cache are not the ones used: {where.stdout}{where.stderr}'
            )
        start = time.monotonic()
        try:
            done = subprocess.run(
                [sys.executable, '-P', '-m', 'pytest', '-x', '-q', '-p', 'no:cacheprovider']
                + list(tests),
                env=env,
                capture_output=True,
                text=True,
                cwd=REPO,
                timeout=TIMEOUT_S,
            )
        except subprocess.TimeoutExpired:
            return 'killed', f'timeout after {TIMEOUT_S} s', time.monotonic() - start
        seconds = time.monotonic() - start
    failed = [
        line.split(' ')[1] for line in done.stdout.splitlines() if line.startswith('FAILED ')
    ]
    errors = [line.split(' ')[1] for line in done.stdout.splitlines() if line.startswith('ERROR ')]
    if done.returncode == 0:
        return 'survived', '', seconds
    return 'killed', (failed + errors + [f'pytest exit {done.returncode}'])[0], seconds


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('names', nargs='*', help='run only these mutants')
    parser.add_argument('--list', action='store_true', help='list the mutants and exit')
    parser.add_argument(
        '--tests', nargs='+', default=MODEL_TESTS, metavar='FILE', help='test files to run'
    )
    parser.add_argument(
        '--claims',
        action='store_true',
        help='the mutants of the accuracy claims (claim_mutants.py), each against its tests',
    )
    args = parser.parse_args(argv)
    catalogue = CLAIM_MUTANTS if args.claims else MUTANTS
    mutants = [m for m in catalogue if not args.names or m.name in args.names]
    unknown = set(args.names) - {m.name for m in catalogue}

    def tests_of(m: Mutant):
        return CLAIM_TESTS[m.name] if args.claims else args.tests

    if unknown:
        print(f'unknown mutant {sorted(unknown)[0]!r}', file=sys.stderr)
        return 2
    if args.list:
        for m in mutants:
            print(f'{m.name:42s} {m.file:22s} {m.breaks}')
        return 0
    problems = check_snippets(mutants)
    if problems:
        print('\n'.join(problems), file=sys.stderr)
        return 2
    started = time.monotonic()
    control = sorted({t for m in mutants for t in tests_of(m)}) if args.claims else args.tests
    outcome, first, seconds = run_tests(None, control)
    print(f'control (no mutation): {outcome}, {seconds:.0f} s', flush=True)
    if outcome != 'survived':
        print(f'the unmutated copy fails its tests ({first}): fix that first', file=sys.stderr)
        return 2
    rows, unexplained = [], []
    for k, m in enumerate(mutants, 1):
        outcome, first, seconds = run_tests(m, tests_of(m))
        if outcome == 'survived':
            outcome = 'equivalent' if m.equivalent else 'SURVIVED'
            if not m.equivalent:
                unexplained.append(m.name)
        elif m.equivalent:
            outcome = 'killed (listed as equivalent: re-check the row)'
        rows.append((m, outcome, first))
        print(
            f'[{k:2d}/{len(mutants)}] {m.name:42s} {outcome:10s} {seconds:5.0f} s  {first}',
            flush=True,
        )
    killed = sum(1 for _, o, _ in rows if o.startswith('killed'))
    equivalent = sum(1 for _, o, _ in rows if o == 'equivalent')
    total_s = time.monotonic() - started
    print(
        f'\nkilled {killed} of {len(rows)}; {equivalent} equivalent (listed); '
        f'{len(unexplained)} survived unexplained; {total_s / 60:.1f} min'
    )
    for m, outcome, _ in rows:
        if outcome in ('equivalent', 'SURVIVED'):
            print(
                f'  {outcome}: {m.name}: {m.breaks}'
                + (f' -- {m.equivalent}' if m.equivalent else '')
            )
    return 1 if unexplained else 0


if __name__ == '__main__':
    sys.exit(main())
