"""Guided flights per second: the lockstep loop against the one-flight loop and b466207.

`python bench/bench_closed_loop.py [--draws 64] [--slow-draws 8] [--rounds 3]
[--study-samples 1000]` (`make bench` runs it with the defaults). On the first draws of the
default ``config/landing_dispersion.yaml`` (noise on, seed 0), in this process:

- the lockstep loop (``guidance.lockstep.fly_lockstep``, the fast path of
  ``landing_dispersion``) with the reference law's one-flight controllers in it
  (``OneAtATime``), with ``HomingController.batch`` when the class offers it, and with a
  controller that costs nothing (constant brakes: the loop's own cost per flight-tick);
- the one-flight loop of this build (``dispersion.flights.fly_with_controller``, i.e.
  ``fly_guided``) on ``--slow-draws`` of the same draws;
- the unguided twins of the same draws (the guided solver, another part of the study);

and, in a child of b466207's own venv (exported once under ``~/.cache/parafoil_sim/bench``
by bench_startup's mechanism), that build's one-flight loop on the same draws, with the
largest landing difference from the lockstep loop's. Rounds alternate the runs and medians
are quoted (the machine is shared). Then ``landing_dispersion --samples N`` whole, the
installed executable, in process and with ``--cluster local:2``, for the configured
controller and for one offering ``batch`` (the reference law in lockstep). Nothing is tuned
to the targets (10x b466207's flights per second; 1000 draws in 10 s); the figures printed
are the measured ones.
"""

import argparse
import json
from pathlib import Path
import statistics
import subprocess
import sys
import tempfile
import time

from bench_startup import environment, exported_build
from interleaved import time_interleaved
import numpy as np

from parafoil_sim.dispersion.config import default_config_path, load_config
from parafoil_sim.dispersion.flights import (
    drop_of,
    fly_unguided,
    fly_with_controller,
    NOISE_SEED_END,
)
from parafoil_sim.flight_loop import Flight
from parafoil_sim.guidance.batch import OneAtATime
from parafoil_sim.guidance.controller import HomingController
from parafoil_sim.guidance.flight import navigation_settings
from parafoil_sim.guidance.lockstep import fly_lockstep

BASELINE_COMMIT = 'b466207'

# Runs in a child of a build's venv: that build's one-flight loop on the first N draws of
# its default study; prints one JSON line (flights per second, the landings).
ONE_FLIGHT_CHILD = r"""
import json, sys, time
import numpy as np
from parafoil_sim.dispersion.config import default_config_path, load_config
from parafoil_sim.dispersion import flights as F
n, rounds = int(sys.argv[1]), int(sys.argv[2])
config = load_config(default_config_path())
rng = np.random.default_rng(0)
draws = config.sample(rng, n)
seeds = rng.integers(0, F.NOISE_SEED_END, size=n)
drops = [F.drop_of(config, row, int(seed)) for row, seed in zip(draws, seeds)]
F.fly_with_controller(config, drops[0])  # load the compiled code
times = []
for _ in range(rounds):
    start = time.perf_counter()
    results = [F.fly_with_controller(config, d) for d in drops]
    times.append(time.perf_counter() - start)
print(json.dumps({
    'seconds': times,
    'east': [r.landing.east_m for r in results],
    'north': [r.landing.north_m for r in results],
}))
"""

# A user's module offering ``batch`` for the whole-command runs: the reference law in lockstep.
BATCHED_MODULE = """
from parafoil_sim.guidance.batch import OneAtATime
from parafoil_sim.guidance.controller import HomingController


class BatchedHoming(HomingController):
    @classmethod
    def batch(cls, settings):
        make = getattr(HomingController, 'batch', None)
        if make is not None:
            return make(settings)
        return OneAtATime([HomingController(s) for s in settings])
"""


class HeldBrakes:
    """A batch controller that costs nothing: 0.2 left, 0.3 right for every flight."""

    def update_batch(self, readings):
        return np.full(len(readings), 0.2), np.full(len(readings), 0.3)


def drops_of(config, count: int) -> list:
    rng = np.random.default_rng(0)
    draws = config.sample(rng, count)
    seeds = rng.integers(0, NOISE_SEED_END, size=count)
    return [drop_of(config, row, int(seed)) for row, seed in zip(draws, seeds, strict=True)]


def lockstep_run(config, drops, make_controller):
    def run():
        flights = [Flight(d.inputs, d.settings, d.where, descent_model=config.descent_model)
                   for d in drops]  # fmt: skip
        navigation = [navigation_settings(d.settings, d.inputs, config.descent_model)
                      for d in drops]  # fmt: skip
        return fly_lockstep(flights, make_controller(navigation), config.control_rate_hz,
                            config.glide_duration_s)  # fmt: skip

    return run


def baseline_one_flight(build: Path, count: int, rounds: int) -> dict:
    with tempfile.TemporaryDirectory() as here:
        done = subprocess.run(
            [str(build / '.venv' / 'bin' / 'python'), '-c', ONE_FLIGHT_CHILD, str(count),
             str(rounds)],
            env=environment(build), check=True, capture_output=True, text=True, cwd=here,
        )  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1])


def study_commands(samples: int) -> dict:
    """Wall seconds of landing_dispersion --samples N, whole, per controller and place."""
    repo = Path(__file__).resolve().parents[1]
    figures = {}
    with tempfile.TemporaryDirectory() as here:
        (Path(here) / 'bench_batched.py').write_text(BATCHED_MODULE, encoding='utf-8')
        env = dict(environment(repo), PYTHONPATH=here)  # the module, here and on the workers
        text = default_config_path().read_text(encoding='utf-8')
        for name, controller in (
            ('configured controller', None),
            ('a class with batch', 'bench_batched:BatchedHoming'),
        ):
            config = Path(here) / f'{name.replace(" ", "_")}.yaml'
            lines = [
                f'controller: {controller}' if controller and line.startswith('controller:')
                else line
                for line in text.splitlines()
            ]  # fmt: skip
            config.write_text('\n'.join(lines) + '\n', encoding='utf-8')
            for k, place in enumerate(((), ('--cluster', 'local:2'))):
                out = Path(here) / f'{config.stem}-{k}'
                argv = ['--config', str(config), '--samples', str(samples), '--out', str(out),
                        '--no-progress', *place]  # fmt: skip
                start = time.perf_counter()
                subprocess.run([str(repo / '.venv' / 'bin' / 'landing_dispersion'), *argv],
                               env=env, check=True, capture_output=True, cwd=here)  # fmt: skip
                figures[f'{name}, {" ".join(place) or "in process"}'] = time.perf_counter() - start
    return figures


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--draws', type=int, default=64)
    parser.add_argument('--slow-draws', type=int, default=8)
    parser.add_argument('--rounds', type=int, default=3)
    parser.add_argument('--study-samples', type=int, default=1000, help='0: no whole command')
    parser.add_argument('--baseline-commit', default=BASELINE_COMMIT)
    parser.add_argument('--descent-model', default='point_mass')
    args = parser.parse_args()
    config = load_config(default_config_path())
    if args.descent_model != config.descent_model:
        from dataclasses import replace

        config = replace(config, descent_model=args.descent_model)
    drops = drops_of(config, args.draws)
    slow = drops[: args.slow_draws]
    runs = {
        'lockstep, OneAtATime(HomingController)': lockstep_run(
            config, drops, lambda s: OneAtATime([HomingController(x) for x in s])
        ),
        'lockstep, held brakes (the loop alone)': lockstep_run(
            config, drops, lambda s: HeldBrakes()
        ),
        'one-flight loop (fly_guided)': lambda: [fly_with_controller(config, d) for d in slow],
        'unguided twins': lambda: [fly_unguided(config, d) for d in slow],
    }
    if getattr(HomingController, 'batch', None) is not None:
        runs['lockstep, HomingController.batch'] = lockstep_run(
            config, drops, HomingController.batch
        )
    baseline_s: list = []  # b466207's one-flight loop, a child round between ours
    compare = config.descent_model == 'point_mass' and bool(args.baseline_commit)
    if compare:
        build = exported_build(args.baseline_commit)
        child: dict = {}

        def baseline_round():
            child.update(baseline_one_flight(build, len(slow), 1))
            baseline_s.extend(child['seconds'])

        runs[f'{args.baseline_commit} one-flight loop (its venv)'] = baseline_round
    counts = {name: (len(drops) if name.startswith('lockstep') else len(slow))
              for name in runs}  # fmt: skip
    results = runs['lockstep, OneAtATime(HomingController)']()
    ticks = sum(r.control_ticks for r in results)
    singles = runs['one-flight loop (fly_guided)']()
    east = np.array([r.landing.east_m for r in results[: len(slow)]])
    north = np.array([r.landing.north_m for r in results[: len(slow)]])
    moved = np.hypot(east - [r.landing.east_m for r in singles],
                     north - [r.landing.north_m for r in singles]).max()  # fmt: skip
    times = time_interleaved(runs, args.rounds)
    if compare:  # the child's own timing of its flights, not its start (the first: a warm-up)
        times[f'{args.baseline_commit} one-flight loop (its venv)'] = baseline_s[1:]
    rate = {name: counts[name] / statistics.median(t) for name, t in times.items()}
    print(f'{config.descent_model}: {len(drops)} draws ({ticks} flight-ticks) in lockstep,'
          f' {len(slow)} one at a time; medians of {args.rounds} rounds; the lockstep'
          f" landings within {moved:.3g} m of the one-flight loop's")  # fmt: skip
    for name, t in times.items():
        per_tick = statistics.median(t) / (ticks * counts[name] / len(drops)) * 1e6
        print(f'  {name:42} {rate[name]:8.1f} flights/s  ({per_tick:6.1f} us per flight-tick)')
    base = rate['one-flight loop (fly_guided)']
    for name in runs:
        if name.startswith('lockstep'):
            print(f'  {name:42} {rate[name] / base:6.1f}x the one-flight loop of this build')
    if compare:
        rate_b = rate[f'{args.baseline_commit} one-flight loop (its venv)']
        moved = np.hypot(east - child['east'], north - child['north'])
        print(f'  lockstep landings {np.median(moved):.3g} m (median) from those of'
              f' {args.baseline_commit}, at most {moved.max():.3g} m (its law and sensors changed'
              ' since)')  # fmt: skip
        for name in runs:
            if name.startswith('lockstep'):
                print(f'  {name:42} {rate[name] / rate_b:6.1f}x {args.baseline_commit}')
    if args.study_samples:
        for name, wall in study_commands(args.study_samples).items():
            print(f'  landing_dispersion --samples {args.study_samples}, {name}: {wall:.1f} s')
    return 0


if __name__ == '__main__':
    sys.exit(main())
