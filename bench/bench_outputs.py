"""Benchmark of the drop outputs (``make bench``; not a test).

1. The batch on the Sobol study's design (Table 4, N = 4096, 28 672 drops): drops/s of
   ``drop_outputs`` (the peak alone, the three outputs of 2., every output; one pass each)
   beside ``peak_forces``, runs interleaved, median of repeats.
2. ``sobol_study`` at N = 4096 with three outputs against one, the same config (Table 4
   with the altitudes raised to 500-7000 m, so every drop opens in the air), in process,
   runs interleaved, median wall time of the command (design, batch, analyses, files).
3. ``deploy_envelope`` on a 20 x 20 grid (20 to 80 m/s, -10 to 60 deg), the installed
   executable end to end (start-up included), median of repeats.

Targets (issue 21): three outputs cost no more than 1.2 x one; the 20 x 20 envelope under
30 s. The verdicts printed are the measured ones; nothing here is tuned to meet them.
"""

import argparse
import contextlib
import io
import json
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

from interleaved import time_interleaved
import numpy as np

from parafoil_sim.model.batch import drop_outputs, peak_forces
from parafoil_sim.study import sobol_study
from parafoil_sim.study.estimators import METHODS
from parafoil_sim.study.study_config import load_config

REPO = Path(__file__).resolve().parents[1]
TABLE4 = REPO / 'config' / 'sobol.yaml'
THREE = 'peak_force_n,peak_riser_force_n,altitude_loss_opening_m'


def study_design(samples: int) -> tuple:
    config = load_config(TABLE4)
    unit = METHODS['saltelli'].design(samples, len(config.names), 1, False)
    return config, config.to_physical(unit)


def bench_batch(samples: int, repeats: int) -> None:
    config, x = study_design(samples)
    runs = {
        'peak_forces': lambda: peak_forces(x, names=config.names),
        'drop_outputs, peak only': lambda: drop_outputs(
            x, names=config.names, outputs=('peak_force_n',)
        ),
        'drop_outputs, the three': lambda: drop_outputs(
            x, names=config.names, outputs=tuple(THREE.split(','))
        ),
        'drop_outputs, every output': lambda: drop_outputs(x, names=config.names),
    }
    times = time_interleaved(runs, repeats)
    base = statistics.median(times['peak_forces'])
    print(f'batch on the study design ({len(x)} drops, median of {repeats}, interleaved):')
    for name, values in times.items():
        wall = statistics.median(values)
        print(f'  {name:<28} {len(x) / wall:9,.0f} drops/s  ({wall / base:.3f} x peak_forces)')


def bench_study(samples: int, repeats: int) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        raised = Path(tmp) / 'raised.yaml'
        raised.write_text(
            TABLE4.read_text().replace('{uniform: [100.0, 7000.0]}', '{uniform: [500.0, 7000.0]}')
        )
        times = {'one': [], 'three': []}
        model = {'one': [], 'three': []}
        analysis = {'one': [], 'three': []}
        for k in range(repeats + 1):  # the first round loads SALib, numba and matplotlib
            for label, outputs in (('one', 'peak_force_n'), ('three', THREE)):
                out = Path(tmp) / f'{label}{k}'
                start = time.perf_counter()
                argv = ['--config', str(raised), '--samples', str(samples), '--out', str(out)]
                with contextlib.redirect_stdout(io.StringIO()):
                    status = sobol_study.main([*argv, '--output', outputs, '--no-progress'])
                elapsed = time.perf_counter() - start
                assert status == 0
                record = json.loads((out / 'indices.json').read_text())
                records = [record] if 'S1' in record else list(record.values())
                if k:
                    times[label].append(elapsed)
                    model[label].append(records[0]['timings_s']['model'])
                    analysis[label].append(sum(r['timings_s']['analysis'] for r in records))
    one, three = statistics.median(times['one']), statistics.median(times['three'])
    verdict = 'met' if three <= 1.2 * one else 'MISSED'
    print(
        f'sobol_study N = {samples} (median of {repeats}, in process): one output {one:.2f} s, '
        f'three outputs {three:.2f} s; ratio {three / one:.3f} (target <= 1.2: {verdict})'
    )
    print(
        f'  of which the batch run: {statistics.median(model["one"]):.2f} s and '
        f'{statistics.median(model["three"]):.2f} s (ratio '
        f'{statistics.median(model["three"]) / statistics.median(model["one"]):.3f}); '
        f"SALib's analyses: {statistics.median(analysis['one']):.2f} s and "
        f'{statistics.median(analysis["three"]):.2f} s'
    )


def bench_envelope(repeats: int) -> None:
    executable = Path(sys.executable).parent / 'deploy_envelope'
    speeds = ','.join(f'{v:.4g}' for v in np.linspace(20.0, 80.0, 20))
    angles = ','.join(f'{v:.4g}' for v in np.linspace(-10.0, 60.0, 20))
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(repeats):
            start = time.perf_counter()
            done = subprocess.run(
                [str(executable), f'--deploy-speeds-mps={speeds}', f'--deploy-angles-deg={angles}',
                 '--out', os.path.join(tmp, f'e{k}'), '--no-progress'],
                capture_output=True, text=True, check=True,
            )  # fmt: skip
            times.append(time.perf_counter() - start)
    summary = done.stdout.strip().splitlines()[-2]
    wall = statistics.median(times)
    verdict = 'met' if wall < 30.0 else 'MISSED'
    print(
        f'deploy_envelope 20 x 20, installed executable end to end (median of {repeats}): '
        f'{wall:.2f} s (best {min(times):.2f} s; target < 30 s: {verdict}); {summary}'
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--samples', type=int, default=4096)
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    bench_batch(args.samples, args.repeats)
    bench_study(args.samples, args.repeats)
    bench_envelope(args.repeats)


if __name__ == '__main__':
    main()
