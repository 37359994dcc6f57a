"""One rigid-body flight of 120 s after full open: time per flight, and per tick of the loop.

`python bench/bench_rigid_body.py [--repeats N]` (also run by `make bench`). The flight: the
validation drop deployed from 2000 m (so it does not land), a brake schedule that turns right,
pulls both, turns left and releases, 120 s after full open, in still air and through a wind
profile. The stepper runs as the node runs it (opening steps of `opening_step_s`, the body's
RK4 steps of 20 ms, the command changed at the schedule's times), compiled (the first flight,
which loads or compiles the engine, is not timed). The best of the repeats is quoted (the
machine is shared); the issue's target is 50 ms per flight. The point mass's same flight is
printed beside it, and the cost of one tick of the flight loop (`Flight.step`: the state, its
truth and the sensors) at 100 Hz for both plants.
"""

import argparse
import time

from parafoil_sim.flight_loop import Flight
from parafoil_sim.model.guided import GuidedInputs, WindProfile
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.plant import make_plant
from parafoil_sim.model.stepper import opening_step_s

TARGET_MS = 50.0
GLIDE_S = 120.0
SCHEDULE = ((0.0, 0.0, 0.6), (30.0, 0.5, 0.5), (50.0, 0.9, 0.1), (80.0, 0.0, 0.0))
PROFILE = WindProfile((0.0, 800.0, 1600.0, 2400.0), (2.0, 5.0, 9.0, 9.0), (0.0, -2.0, -5.0, -3.0))
MODELS = ('rigid_body', 'point_mass')


def fly(inputs, guided, descent_model):
    plant = make_plant(inputs, guided, opening_step_s(inputs), descent_model)
    t2 = inputs.t_f2_s
    for t, left, right in SCHEDULE:
        plant.advance_to(t2 + t)
        plant.set_command(left, right)
    return plant.advance_to(t2 + GLIDE_S)


def ticks(inputs, descent_model, rate_hz=100.0, duration_s=30.0):
    flight = Flight(inputs, opening_step_s=opening_step_s(inputs), descent_model=descent_model)
    flight.plant.set_command(0.2, 0.7)
    n = int(duration_s * rate_hz)
    start = time.perf_counter()
    for tick in range(1, n + 1):
        flight.step(tick / rate_hz, tick)
    return 1e6 * (time.perf_counter() - start) / n


def best_ms(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * min(times)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=7)
    args = parser.parse_args()
    inputs = OpeningInputs(deploy_altitude_m=2000.0)
    for model in MODELS:
        fly(inputs, GuidedInputs(), model)  # load or compile the engine
    print(f'one flight of {GLIDE_S:.0f} s after full open, best of {args.repeats}')
    print(f'{"plant":<12} {"wind":<10} {"ms/flight":>10} {"target":>8}')
    winds = (('still air', GuidedInputs()), ('profile', GuidedInputs(wind_profile=PROFILE)))
    for wind_name, guided in winds:
        for model in MODELS:
            ms = best_ms(lambda m=model, g=guided: fly(inputs, g, m), args.repeats)
            verdict = ('met' if ms < TARGET_MS else 'missed') if model == 'rigid_body' else ''
            print(f'{model:<12} {wind_name:<10} {ms:>10.1f} {verdict:>8}')
    print('one tick of the flight loop at 100 Hz (30 s of flight), us/tick')
    costs = {model: ticks(inputs, model) for model in MODELS}
    for model, us in costs.items():
        print(f'{model:<12} {us:>10.1f}')
    print(f'rigid body / point mass: {costs["rigid_body"] / costs["point_mass"]:.2f}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
