"""Benchmark of the Sobol study (``make bench``; not a test).

1. The full study at N = 4096 (SALib sampling, 28 672 model evaluations without second order,
   SALib analysis with 100 bootstrap resamples) on the paper's Table 4 box: wall and CPU time,
   median of repeats, and evaluations per second.
2. The obvious alternative, side by side in the same run: a Python loop of ``solve_ivp`` per
   sample, stage by stage with the peak located on the dense output. Its tolerance is the
   loosest of a fixed ladder whose peak forces match the accurate solver as closely as the
   batch does on the same samples (so both are timed at the same peak accuracy). Timed on a
   few hundred samples and scaled to the study's evaluation count.
3. Peak memory (max RSS of a child process) of the full study at N = 65 536.

Targets (issue 5): the study under 2 s, at least 100 x the loop's rate, under 1 GiB at
N = 65 536. The verdicts printed are the measured ones; nothing here is tuned to meet them.
"""

import argparse
import json
import math
import os
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

import bench_model
import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import minimize_scalar

from parafoil_sim.model.batch import peak_forces
from parafoil_sim.model.dynamics import DropConstants, slopes, Stage, state_force_n
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.study.estimators import sobol_indices
from parafoil_sim.study.sobol_study import make_model
from parafoil_sim.study.study_config import load_config

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / 'config' / 'sobol.yaml'
#: Tolerances tried for the loop, loosest first.
LOOP_RTOLS = (1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9)
GIB = 1 << 30


def timed(fn, repeats):
    """Median wall and CPU seconds of ``repeats`` calls, and the last result."""
    walls, cpus = [], []
    result = None
    for _ in range(repeats):
        w0, c0 = time.perf_counter(), time.process_time()
        result = fn()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus), result


def study(config, samples, seed=1):
    return sobol_indices(
        make_model(config),
        config.names,
        config.to_physical,
        samples=samples,
        seed=seed,
        num_resamples=config.num_resamples,
        conf_level=config.conf_level,
    )


def loop_peak(inputs: OpeningInputs, rtol: float, glide_duration_s: float = 10.0) -> float:
    """Peak force of one drop by solve_ivp (RK45) stage by stage, peak on the dense output.

    The right-hand side and the force are the model's one definition, run as plain Python.
    """
    c = DropConstants.from_inputs(inputs)
    theta, speed = inputs.deploy_angle_rad, inputs.deploy_speed_mps
    y = np.array([speed * math.cos(theta), speed * math.sin(theta), inputs.deploy_altitude_m, 0.0])
    atol = rtol * np.array([1.0, 1.0, 10.0, 10.0])
    t, best = 0.0, -math.inf

    def touchdown(t_s, state):
        return state[2]

    touchdown.terminal, touchdown.direction = True, -1
    for stage, t_end in zip(Stage, (c.t_f1_s, c.t_f2_s, c.t_f2_s + glide_duration_s), strict=True):

        def rhs(t_s, s, stage=stage):
            return slopes(int(stage), t_s, s[0], s[1], s[2], c)

        sol = solve_ivp(
            rhs, (t, t_end), y, rtol=rtol, atol=atol, dense_output=True, events=touchdown
        )

        def force(t_s, sol=sol, stage=stage):
            s = sol.sol(t_s)
            return state_force_n(int(stage), t_s, s[0], s[1], s[2], c)[1]

        grid = np.linspace(t, sol.t[-1], 200)
        values = np.array([force(g) for g in grid])
        i = int(np.argmax(values))
        lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
        refined = minimize_scalar(lambda s: -float(force(s)), bounds=(lo, hi), method='bounded')
        best = max(best, float(values[i]), -float(refined.fun))
        t, y = float(sol.t[-1]), sol.y[:, -1]
        if sol.status == 1:
            break
    return best


def whole_command_side_by_side(baseline: Path, samples: int, repeats: int) -> dict:
    """Wall seconds of the whole ``sobol_study`` command, this tree and the baseline, A B A B.

    Each tree's bytecode is compiled first (as an install does; with PYTHONDONTWRITEBYTECODE
    a tree on PYTHONPATH would compile its sources at every run) and each runs once untimed
    (numba's cache of this tree).
    """
    walls = {'new': [], 'old': []}
    trees = {'new': REPO, 'old': baseline}
    for tree in trees.values():
        bench_model.compile_bytecode(tree)
    for rep in range(repeats + 1):
        for name, tree in trees.items():
            with tempfile.TemporaryDirectory() as out:
                env = dict(os.environ, PYTHONPATH=str(tree))
                config = str(tree / 'config' / 'sobol.yaml')  # each tree's own
                argv = [
                    '--config',
                    config,
                    '--samples',
                    str(samples),
                    '--out',
                    str(Path(out) / 'r'),
                ]
                start = time.perf_counter()
                subprocess.run(
                    [sys.executable, '-m', 'parafoil_sim.study.sobol_study', *argv],
                    env=env,
                    check=True,
                    capture_output=True,
                    cwd=out,  # not the repository: '-m' puts the working dir first on the path
                )
                if rep:  # the first round warms the caches
                    walls[name].append(time.perf_counter() - start)
    return {name: statistics.median(values) for name, values in walls.items()}


def child_peak_rss(samples: int) -> dict:
    """Run the study in a fresh interpreter and report its max RSS (bytes) and time."""
    code = f"""
import json, resource, sys, time
sys.path.insert(0, {str(REPO / 'bench')!r})
import bench_sobol as b
config = b.load_config(b.CONFIG)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
t0 = time.perf_counter()
r = b.study(config, {samples})
seconds = time.perf_counter() - t0
after = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024
print(json.dumps({{'rss_after_imports': before, 'peak_rss': after, 'seconds': seconds,
                  'evaluations': r.evaluations}}))
"""
    done = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--samples', type=int, default=4096)
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--loop-samples', type=int, default=200)
    parser.add_argument('--loop-repeats', type=int, default=3)
    parser.add_argument('--memory-samples', type=int, default=65536)
    parser.add_argument('--json', type=Path, default=None, help='also write the figures here')
    parser.add_argument('--command-repeats', type=int, default=7)
    parser.add_argument(
        '--baseline', type=Path, default=None, help='baseline tree (default: 9619247 exported)'
    )
    args = parser.parse_args()
    config = load_config(CONFIG)

    # 0. The whole command against the baseline commit, side by side.
    baseline = bench_model.baseline_tree(
        argparse.Namespace(baseline=args.baseline, baseline_commit=bench_model.BASELINE_COMMIT)
    )
    command = whole_command_side_by_side(baseline, args.samples, args.command_repeats)
    print(
        f'sobol_study --samples {args.samples}, whole command, median of '
        f'{args.command_repeats}, alternating: old ({bench_model.BASELINE_COMMIT}) '
        f'{command["old"]:.2f} s, new {command["new"]:.2f} s, new/old '
        f'{command["new"] / command["old"]:.2f}'
    )

    # 1. The full study.
    study(config, 64)  # warm up imports and caches
    wall, cpu, result = timed(lambda: study(config, args.samples), args.repeats)
    evals = result.evaluations
    model_s = result.timings_s['model']
    print(f'full study, N = {args.samples}: {evals} evaluations, median of {args.repeats}:')
    print(
        f'  wall {wall:.3f} s, CPU {cpu:.3f} s; last run: sampling '
        f'{result.timings_s["sampling"]:.3f} s, model {model_s:.3f} s, '
        f'analysis {result.timings_s["analysis"]:.3f} s'
    )
    print(
        f'  {evals / wall:,.0f} evaluations/s (whole study, wall), '
        f'{evals / model_s:,.0f} evaluations/s (model only, last run)'
    )

    # 2. The loop, at the batch's peak accuracy on the same samples.
    rng = np.random.default_rng(2026)
    unit = rng.random((args.loop_samples, len(config.names)))
    x = config.to_physical(unit)
    rows = [config.base.replace(**dict(zip(config.names, map(float, r), strict=True))) for r in x]
    reference = np.array([simulate_drop(inputs).summary.peak_force_n for inputs in rows])
    batch_error = float(
        np.max(np.abs(peak_forces(x, config.names).peak_force_n / reference - 1.0))
    )
    chosen = None
    for rtol in LOOP_RTOLS:
        probe = np.array([loop_peak(inputs, rtol) for inputs in rows[:50]])
        error = float(np.max(np.abs(probe / reference[:50] - 1.0)))
        if error <= batch_error:
            chosen = rtol
            break
    chosen = LOOP_RTOLS[-1] if chosen is None else chosen
    loop_wall, loop_cpu, loop_values = timed(
        lambda: np.array([loop_peak(inputs, chosen) for inputs in rows]), args.loop_repeats
    )
    loop_error = float(np.max(np.abs(loop_values / reference - 1.0)))
    loop_rate = len(rows) / loop_wall
    loop_study_s = evals / loop_rate
    print(
        f'loop of solve_ivp (RK45, rtol {chosen:g}), {len(rows)} samples, median of '
        f'{args.loop_repeats}: wall {loop_wall:.3f} s, CPU {loop_cpu:.3f} s'
    )
    print(
        f'  max peak error vs the accurate solver: loop {loop_error:.1e}, batch {batch_error:.1e}'
    )
    print(f'  {loop_rate:,.0f} evaluations/s -> {loop_study_s:.1f} s for {evals} evaluations')
    speedup_model = (evals / model_s) / loop_rate
    speedup_study = (evals / wall) / loop_rate
    print(
        f'  batch / loop rate: {speedup_model:.0f} x (model only), '
        f'{speedup_study:.0f} x (whole study incl. sampling and analysis)'
    )

    # 3. Peak memory at N = 65 536, in a child process.
    memory = child_peak_rss(args.memory_samples)
    print(
        f'full study, N = {args.memory_samples} ({memory["evaluations"]} evaluations) in a '
        f'child: peak RSS {memory["peak_rss"] / 2**20:.0f} MiB (after imports '
        f'{memory["rss_after_imports"] / 2**20:.0f} MiB), {memory["seconds"]:.1f} s'
    )

    verdicts = {
        'study under 2 s (wall, median)': wall < 2.0,
        'whole command under 2 s (wall, median)': command['new'] < 2.0,
        'at least 100 x the loop (whole study)': speedup_study >= 100.0,
        f'peak RSS under 1 GiB at N = {args.memory_samples}': memory['peak_rss'] < GIB,
    }
    for name, ok in verdicts.items():
        print(f'  target {name}: {"met" if ok else "NOT met"}')
    if args.json is not None:
        args.json.write_text(
            json.dumps(
                {
                    'samples': args.samples,
                    'command_wall_s': command,
                    'evaluations': evals,
                    'study_wall_s': wall,
                    'study_cpu_s': cpu,
                    'timings_s_last': result.timings_s,
                    'loop_rtol': chosen,
                    'loop_samples': len(rows),
                    'loop_wall_s': loop_wall,
                    'loop_rate_per_s': loop_rate,
                    'loop_error': loop_error,
                    'batch_error': batch_error,
                    'speedup_model': speedup_model,
                    'speedup_study': speedup_study,
                    'memory': memory,
                    'targets_met': verdicts,
                },
                indent=2,
            )
            + '\n'
        )
    return 0


if __name__ == '__main__':
    sys.exit(main())
