"""Benchmark of the study tools on a Dask cluster (``make bench``; not a test; issue 27).

1. ``landing_dispersion`` on the shipped ``config/landing_dispersion.yaml`` (1000 m drops),
   ``--landing-samples`` draws (default 1000) on a 2-worker ``LocalCluster`` (one thread
   each) started here, the tool run as ``--scheduler`` on it: the study's wall time, the
   cluster's start, each worker's peak memory (max RSS, read on the worker), and the cost of
   a chunk: its wall time from the scheduler's task stream (compute time of each task) and
   the workers' CPU time over the chunks. From each, the projected time of 100 000 draws on
   10 and 100 workers: ceil(chunks / workers) chunks one after another on each (the compute
   alone; a planner's cluster is running already, and the start is printed apart).
2. ``design_loads`` on the shipped ``config/design_loads.yaml``, ``--loads-samples`` drops
   (default 1 000 000) in this process against ``--cluster local:2``, the installed command
   in a child process each (wall time of the whole command; the same loads.csv checked).

Run: ``.venv/bin/python -P bench/bench_cluster.py`` (``--landing-samples 200`` for a short
run). The figures are this machine's, with whatever else runs on its two cores.
"""

import argparse
import filecmp
import logging
import math
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

PROJECTED_DRAWS = 100_000
PROJECTED_WORKERS = (10, 100)
MIB = 1 << 20


def peak_rss_and_cpu() -> tuple[int, float]:
    """This process's peak resident memory, bytes, and CPU time, s (run on each worker)."""
    import resource

    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_maxrss * 1024, usage.ru_utime + usage.ru_stime


def landing_on_local_cluster(samples: int, workers: int) -> dict:
    from distributed import Client, get_task_stream, LocalCluster

    from parafoil_sim.dispersion import landing_dispersion

    started = time.perf_counter()
    cluster = LocalCluster(
        n_workers=workers,
        threads_per_worker=1,
        dashboard_address=None,
        silence_logs=logging.ERROR,
    )
    client = Client(cluster)
    client.wait_for_workers(workers)
    start_s = time.perf_counter() - started
    before = {worker: cpu for worker, (_, cpu) in client.run(peak_rss_and_cpu).items()}
    try:
        with tempfile.TemporaryDirectory() as tmp, get_task_stream(client) as stream:
            t0 = time.perf_counter()
            status = landing_dispersion.main(
                ['--samples', str(samples), '--scheduler', cluster.scheduler_address,
                 '--out', str(Path(tmp) / 'out'), '--no-progress']
            )  # fmt: skip
            wall_s = time.perf_counter() - t0
        if status != 0:
            raise SystemExit(f'landing_dispersion exited {status}')
        usage = client.run(peak_rss_and_cpu)
    finally:
        client.close()
        cluster.close()
    chunks = [
        sum(s['stop'] - s['start'] for s in task['startstops'] if s['action'] == 'compute')
        for task in stream.data
    ]
    return {
        'start_s': start_s,
        'wall_s': wall_s,
        'rss': {worker: rss for worker, (rss, _) in usage.items()},
        'cpu_s': {worker: cpu - before[worker] for worker, (_, cpu) in usage.items()},
        'chunks': chunks,
    }


def design_loads_command(samples: int, out: Path, *extra: str) -> float:
    """The installed design_loads writing to ``out``: its wall time, s."""
    exe = os.path.join(os.path.dirname(sys.executable), 'design_loads')
    t0 = time.perf_counter()
    done = subprocess.run(
        [exe, '--samples', str(samples), '--out', str(out), '--no-progress', *extra],
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - t0
    if done.returncode != 0:
        raise SystemExit(f'design_loads failed: {done.stderr}')
    return wall


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--landing-samples', type=int, default=1000)
    parser.add_argument('--loads-samples', type=int, default=1_000_000)
    parser.add_argument('--workers', type=int, default=2)
    args = parser.parse_args()
    from parafoil_sim.dispersion.landing_dispersion import CHUNK_SIZE

    run = landing_on_local_cluster(args.landing_samples, args.workers)
    chunk_s = statistics.mean(run['chunks'])
    print(
        f'landing_dispersion, {args.landing_samples} draws of the shipped study on a '
        f'{args.workers}-worker LocalCluster (chunks of {CHUNK_SIZE} draws):'
    )
    print(f'  cluster start {run["start_s"]:.1f} s; study wall time {run["wall_s"]:.1f} s')
    for worker, rss in sorted(run['rss'].items()):
        print(f'  peak memory of worker {worker}: {rss / MIB:.0f} MiB')
    print(
        f'  {len(run["chunks"])} chunks: {chunk_s:.2f} s each on average (median '
        f'{statistics.median(run["chunks"]):.2f} s, longest {max(run["chunks"]):.2f} s), '
        f'{chunk_s / CHUNK_SIZE:.3f} s a draw'
    )
    cpu_chunk_s = sum(run['cpu_s'].values()) / len(run['chunks'])
    print(
        f'  CPU time of the workers: {cpu_chunk_s:.2f} s a chunk ({cpu_chunk_s / CHUNK_SIZE:.3f}'
        ' s a draw; the wall time above over it: the share of a core each worker had)'
    )
    chunks = math.ceil(PROJECTED_DRAWS / CHUNK_SIZE)
    for workers in PROJECTED_WORKERS:
        rounds = math.ceil(chunks / workers)
        print(
            f'  projected {PROJECTED_DRAWS} draws on {workers} workers: {rounds} chunks each,'
            f' {rounds * chunk_s / 60:.1f} min at the wall time of a chunk here,'
            f' {rounds * cpu_chunk_s / 60:.1f} min on a core of its own'
        )
    if not args.loads_samples:
        return 0  # --loads-samples 0: the landing study alone
    print(f'design_loads, {args.loads_samples} drops of the shipped study:')
    with tempfile.TemporaryDirectory() as tmp:
        alone = design_loads_command(args.loads_samples, Path(tmp) / 'alone')
        local = design_loads_command(
            args.loads_samples, Path(tmp) / 'local', '--cluster', f'local:{args.workers}'
        )
        same = filecmp.cmp(
            Path(tmp) / 'alone' / 'loads.csv', Path(tmp) / 'local' / 'loads.csv', shallow=False
        )
    print(f'  in process {alone:.1f} s; --cluster local:{args.workers} {local:.1f} s')
    print(f'  loads.csv the same bytes: {same}')
    return 0 if same else 1


if __name__ == '__main__':
    sys.exit(main())
