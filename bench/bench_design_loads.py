"""Benchmark of design_loads (``make bench``; not a test).

The installed ``design_loads`` command at ``--samples`` (default 1 000 000) on the shipped
``config/design_loads.yaml``, in a child process: wall time of the whole command (imports,
sampling, the batch, statistics, writing loads.json / loads.csv / loads.png), the study's own
seconds (sampling, batch and statistics, from loads.json), evaluations per second and the
child's peak memory (max RSS). Median of ``--repeats`` runs for the times; largest RSS.

Targets (issue 10): under 60 s and under 1 GiB at 1 000 000 samples. The verdicts printed are
the measured ones.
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

GIB = 1 << 30


def run_once(samples: int) -> dict:
    """One child run; its wall time, the study's own seconds and its max RSS (bytes)."""
    exe = os.path.join(os.path.dirname(sys.executable), 'design_loads')
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / 'loads'
        code = (
            'import resource, subprocess, sys, json; '
            f'done = subprocess.run([{exe!r}, "--samples", "{samples}", "--out", {str(out)!r}, '
            '"--no-progress"], capture_output=True, text=True); '
            'rss = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss * 1024; '
            'print(json.dumps({"rc": done.returncode, "rss": rss, "err": done.stderr}))'
        )
        t0 = time.perf_counter()
        done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True)
        wall = time.perf_counter() - t0
        child = json.loads(done.stdout.strip().splitlines()[-1])
        if child['rc'] != 0:
            raise SystemExit(f'design_loads failed: {child["err"]}')
        record = json.loads((out / 'loads.json').read_text())
        csv_bytes = (out / 'loads.csv').stat().st_size
    return {
        'wall': wall,
        'study': record['seconds'],
        'rss': child['rss'],
        'evaluations': record['evaluations'],
        'csv_bytes': csv_bytes,
        'p99_9': record['percentiles']['99.9']['value_n'],
        'bound': record['tolerance_bound_95_95_n'],
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--samples', type=int, default=1_000_000)
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    runs = [run_once(args.samples) for _ in range(args.repeats)]
    wall = statistics.median(r['wall'] for r in runs)
    study = statistics.median(r['study'] for r in runs)
    rss = max(r['rss'] for r in runs)
    evaluations = runs[0]['evaluations']
    print(f'design_loads --samples {args.samples}, median of {args.repeats} runs:')
    each = ', '.join(f'{r["wall"]:.1f}' for r in runs)
    print(f'  whole command wall {wall:.1f} s (runs: {each})')
    print(
        f'  study (sampling + batch + statistics) {study:.1f} s: '
        f'{evaluations / study:,.0f} evaluations/s; whole command {evaluations / wall:,.0f}/s'
    )
    print(f'  peak RSS {rss / 2**20:.0f} MiB; loads.csv {runs[0]["csv_bytes"] / 2**20:.0f} MiB')
    print(f'  P99.9 {runs[0]["p99_9"]:.1f} N, 95/95 bound {runs[0]["bound"]:.1f} N')
    print(
        f'verdict: under 60 s: {"yes" if wall < 60 else "NO"}; under 1 GiB: '
        f'{"yes" if rss < GIB else "NO"}'
    )
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
