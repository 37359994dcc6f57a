"""One closed guided flight of 120 s: time per flight in the stepper and in the solver.

`python bench/bench_guided.py [--repeats N] [--draws N]` (also run by `make bench`). The
flight: the validation drop deployed from 2000 m (so it does not land), a brake schedule that
turns right, pulls both, turns left and releases, 120 s after full open; once in still air
and once through a wind profile (the shear term and the profile's rows as step ends). The
stepper runs as the node runs it (opening steps of `opening_step_s`, glide steps of 20 ms,
the command changes at the schedule's times); the solver is `solve_guided` (compiled
Dormand-Prince 5(4), rtol 1e-10). Then the unguided twin of a landing-dispersion draw
(`dispersion.flights.fly_unguided`: `solve_guided` with no brakes to touchdown, and its
landing point) on the first `--draws` draws of the shipped `landing_dispersion.yaml`
(seed 27). The median of the repeats is quoted; the issue's target is 20 ms per flight
for a compiled engine.
"""

import argparse
import statistics
import time

import numpy as np

from parafoil_sim.dispersion.config import default_config_path, load_config
from parafoil_sim.dispersion.flights import drop_of, fly_unguided, NOISE_SEED_END
from parafoil_sim.model.guided import BrakeSchedule, GuidedInputs, WindProfile
from parafoil_sim.model.guided_solver import solve_guided
from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.stepper import GLIDE_STEP_S, opening_step_s

TARGET_MS = 20.0
GLIDE_S = 120.0
SCHEDULE = BrakeSchedule((0.0, 30.0, 50.0, 80.0), (0.0, 0.5, 0.9, 0.0), (0.6, 0.5, 0.1, 0.0))
PROFILE = WindProfile((0.0, 800.0, 1600.0, 2400.0), (2.0, 5.0, 9.0, 9.0), (0.0, -2.0, -5.0, -3.0))


def fly_stepper(inputs, guided):
    step_s = opening_step_s(inputs)
    stepper = GuidedStepper(inputs, guided, step_s=step_s, glide_step_s=GLIDE_STEP_S)
    rows = list(zip(SCHEDULE.time_s, SCHEDULE.left, SCHEDULE.right, strict=True))
    for t, left, right in rows:
        stepper.advance_to(t)
        stepper.set_command(left, right)
    stepper.advance_to(inputs.t_f2_s)
    return stepper.advance_to(inputs.t_f2_s + GLIDE_S)


def fly_solver(inputs, guided):
    return solve_guided(inputs, guided, SCHEDULE, GLIDE_S)


def median_ms(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=5)
    parser.add_argument('--draws', type=int, default=20)
    args = parser.parse_args()
    inputs = OpeningInputs(deploy_altitude_m=2000.0)
    print(f'one closed flight of {GLIDE_S:.0f} s after full open, median of {args.repeats}')
    print(f'{"engine":<10} {"wind":<14} {"ms/flight":>10} {"target":>8}')
    for wind_name, guided in (
        ('still air', GuidedInputs()),
        ('profile', GuidedInputs(wind_profile=PROFILE)),
    ):
        for name, fly in (('stepper', fly_stepper), ('solver', fly_solver)):
            ms = median_ms(lambda fly=fly, guided=guided: fly(inputs, guided), args.repeats)
            verdict = 'met' if ms < TARGET_MS else 'missed'
            print(f'{name:<10} {wind_name:<14} {ms:>10.1f} {verdict:>8}')
    config = load_config(default_config_path())
    rng = np.random.default_rng(27)
    rows = config.sample(rng, args.draws)
    seeds = rng.integers(0, NOISE_SEED_END, size=args.draws)
    drops = [drop_of(config, row, int(seed)) for row, seed in zip(rows, seeds, strict=True)]

    def unguided():
        for drop in drops:
            fly_unguided(config, drop)

    fly_unguided(config, drops[0])  # load the compiled code
    ms = median_ms(unguided, args.repeats) / args.draws
    print(f'unguided twin (fly_unguided), {args.draws} draws of landing_dispersion.yaml:'
          f' {ms:.1f} ms per draw')  # fmt: skip
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
