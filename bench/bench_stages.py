"""Benchmark of the opening's stages (issue 30; not a test): the snatch's and reefing's cost.

1. The batch on the Sobol study's design (Table 4, N = 1024 by default, 7 168 drops):
   drops/s of ``drop_outputs`` asked for the peak alone, and for the peak and the snatch's
   outputs on drops with no snatch (the default inputs) and with one (a 10 kg canopy
   snatched at 8 m/s on 1e6 N/m lines), runs interleaved, median of repeats.
2. ``simulate_opening --json``, the installed executable end to end, without and with a
   snatch (``--parafoil-mass-kg 10 --snatch-speed-mps 8``), interleaved, best and median of
   repeats: resolving the snatch's milliseconds must not cost a second.
3. The batch's peak on the same design without and with a reefed stage (r = 0.1 for 3 s),
   interleaved, best and median of repeats (target: no more than 10 % slower with one).

The verdicts printed are the measured ones; nothing here is tuned to meet them.
"""

import argparse
import os
from pathlib import Path
import statistics
import subprocess
import sys
import time

from interleaved import time_interleaved

from parafoil_sim.model.batch import drop_outputs
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.study.estimators import METHODS
from parafoil_sim.study.study_config import load_config

REPO = Path(__file__).resolve().parents[1]
TABLE4 = REPO / 'config' / 'sobol.yaml'
LINE = ('peak_force_n', 'peak_line_force_n', 'snatch_force_n', 'snatch_duration_s')
SNATCH = {'parafoil_mass_kg': 10.0, 'snatch_speed_mps': 8.0}
REEFED = {'reefing_drag_area_ratio': 0.1, 'reefing_duration_s': 3.0}


def bench_batch(samples: int, repeats: int) -> None:
    config = load_config(TABLE4)
    x = config.to_physical(METHODS['saltelli'].design(samples, len(config.names), 1, False))
    snatch = OpeningInputs(**SNATCH)
    runs = {
        'peak alone': lambda: drop_outputs(x, names=config.names, outputs=('peak_force_n',)),
        'peak + snatch outputs, no snatch': lambda: drop_outputs(
            x, names=config.names, outputs=LINE
        ),
        'peak alone, with a snatch': lambda: drop_outputs(
            x, names=config.names, base=snatch, outputs=('peak_force_n',)
        ),
        'peak + snatch outputs, with a snatch': lambda: drop_outputs(
            x, names=config.names, base=snatch, outputs=LINE
        ),
    }
    times = time_interleaved(runs, repeats)
    base = statistics.median(times['peak alone'])
    print(f'batch on the study design ({len(x)} drops, median of {repeats}, interleaved):')
    for name, values in times.items():
        wall = statistics.median(values)
        print(f'  {name:<38} {len(x) / wall:9,.0f} drops/s  ({base / wall:.3f} x peak alone)')


def bench_json(repeats: int) -> None:
    executable = Path(sys.executable).parent / 'simulate_opening'
    cases = {
        'without a snatch': [],
        'with a snatch': ['--parafoil-mass-kg', '10', '--snatch-speed-mps', '8'],
    }
    times = {name: [] for name in cases}
    for _ in range(repeats):
        for name, extra in cases.items():
            start = time.perf_counter()
            subprocess.run(
                [str(executable), '--json', *extra],
                capture_output=True,
                check=True,
                env={**os.environ, 'PYTHONWARNINGS': 'ignore'},
            )
            times[name].append(time.perf_counter() - start)
    print(f'simulate_opening --json, installed executable end to end ({repeats} runs each):')
    for name, values in times.items():
        print(f'  {name:<18} best {min(values):.3f} s, median {statistics.median(values):.3f} s')
    extra = min(times['with a snatch']) - min(times['without a snatch'])
    verdict = 'met' if extra < 1.0 else 'MISSED'
    print(f'  the snatch costs {extra * 1000:.0f} ms (best against best; target < 1 s: {verdict})')


def bench_reefed(samples: int, repeats: int) -> None:
    config = load_config(TABLE4)
    x = config.to_physical(METHODS['saltelli'].design(samples, len(config.names), 1, False))
    reefed = OpeningInputs(**REEFED)
    runs = {
        'no reefed stage': lambda: drop_outputs(x, names=config.names, outputs=('peak_force_n',)),
        'reefed stage (r 0.1, 3 s)': lambda: drop_outputs(
            x, names=config.names, base=reefed, outputs=('peak_force_n',)
        ),
    }
    times = time_interleaved(runs, repeats)
    print(f'batch peak on the study design ({len(x)} drops, {repeats} runs each, interleaved):')
    for name, values in times.items():
        print(
            f'  {name:<26} best {len(x) / min(values):9,.0f} drops/s,'
            f' median {len(x) / statistics.median(values):9,.0f} drops/s'
        )
    ratio = min(times['reefed stage (r 0.1, 3 s)']) / min(times['no reefed stage'])
    verdict = 'met' if ratio <= 1.10 else 'MISSED'
    print(f'  with a reefed stage {ratio:.3f} x the time (best against best; <= 1.10: {verdict})')


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--samples', type=int, default=1024)
    parser.add_argument('--repeats', type=int, default=5)
    args = parser.parse_args()
    bench_batch(args.samples, args.repeats)
    bench_json(args.repeats)
    bench_reefed(args.samples, args.repeats)


if __name__ == '__main__':
    main()
