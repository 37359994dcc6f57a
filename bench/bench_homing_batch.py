"""The reference law for many flights at once: ``HomingController.batch``'s cost per flight-tick.

`python bench/bench_homing_batch.py [--flights 1000] [--draws 8] [--repeats 3]`. The readings
are real: ``--draws`` draws of the shipped landing-dispersion study flown by ``fly_guided``
with the one-flight ``HomingController`` (sensor noise on), recorded tick by tick; the batch
flies ``--flights`` flights in lockstep, flight k replaying draw k mod ``--draws`` (each with
its own controller state), and each drops out when its recording ends, as a landed flight
does. Only ``update_batch`` is timed (the readings of each tick are built beforehand, outside
the clock). Printed: microseconds per flight-tick of the batch (best of ``--repeats``, and the
first, which loads the compiled code from its cache), and of one-flight
``HomingController.update`` on the same readings; the commands of both must be equal.
"""

import argparse
import time

import numpy as np

from parafoil_sim.dispersion.config import default_config_path, load_config
from parafoil_sim.dispersion.flights import drop_of, NOISE_SEED_END
from parafoil_sim.guidance.batch import NavigationBatch
from parafoil_sim.guidance.controller import HomingController
from parafoil_sim.guidance.flight import fly_guided, navigation_settings

COLUMNS = (
    'latitude_deg', 'longitude_deg', 'altitude_m', 'velocity_east_mps', 'velocity_north_mps',
    'velocity_up_mps', 'static_pressure_pa',
)  # fmt: skip


class Recording:
    def __init__(self, controller):
        self.controller, self.readings = controller, []

    def update(self, readings):
        self.readings.append(readings)
        return self.controller.update(readings)


def recorded_draws(draws: int) -> list:
    """(navigation settings, readings) of the first ``draws`` draws of the shipped study."""
    config = load_config(default_config_path())
    rng = np.random.default_rng(config.seed)
    rows = config.sample(rng, draws)
    seeds = rng.integers(0, NOISE_SEED_END, size=draws)
    out = []
    for row, seed in zip(rows, seeds, strict=True):
        drop = drop_of(config, row, int(seed))
        navigation = navigation_settings(drop.settings, drop.inputs, config.descent_model)
        recording = Recording(HomingController(navigation))
        fly_guided(drop.inputs, recording, drop.where, drop.settings, config.control_rate_hz,
                   config.glide_duration_s, config.descent_model)  # fmt: skip
        out.append((navigation, recording.readings))
    return out


def ticks(recorded: list, flights: int) -> list:
    """The NavigationBatch of every tick: flight k replays draw k mod len(recorded)."""
    source = np.arange(flights) % len(recorded)
    lengths = np.array([len(readings) for _, readings in recorded])[source]
    batches = []
    for tick in range(int(lengths.max())):
        flying = np.flatnonzero(lengths > tick)
        rows = [recorded[s][1][tick] for s in source[flying]]
        batches.append(
            NavigationBatch(
                rows[0].time_s,
                flying,
                *(np.array([getattr(r, c) for r in rows]) for c in COLUMNS[:6]),
                np.array([r.magnetic_field_t for r in rows]),
                np.array([r.static_pressure_pa for r in rows]),
                np.array([r.phase for r in rows]),
            )
        )
    return batches


def time_batch(settings: list, batches: list) -> tuple[float, list]:
    """Seconds in update_batch over all ticks, and the commands."""
    batch = HomingController.batch(settings)
    spent, commands = 0.0, []
    for readings in batches:
        start = time.perf_counter()
        left, right = batch.update_batch(readings)
        spent += time.perf_counter() - start
        commands.append((left, right))
    return spent, commands


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--flights', type=int, default=1000, help='flights in the batch')
    parser.add_argument('--draws', type=int, default=8, help='recorded draws they replay')
    parser.add_argument('--repeats', type=int, default=3, help='runs of the batch timed')
    args = parser.parse_args()
    recorded = recorded_draws(args.draws)
    batches = ticks(recorded, args.flights)
    settings = [recorded[k % len(recorded)][0] for k in range(args.flights)]
    flight_ticks = sum(len(b) for b in batches)
    runs = [time_batch(settings, batches) for _ in range(args.repeats)]
    first, best = runs[0][0], min(spent for spent, _ in runs)
    # the one-flight path on the draws themselves (each draw once)
    start = time.perf_counter()
    one = []
    for navigation, readings in recorded:
        controller = HomingController(navigation)
        one.append([controller.update(r) for r in readings])
    single_us = (time.perf_counter() - start) / sum(len(r) for _, r in recorded) * 1e6
    equal = all(
        left[row] == one[flight % len(recorded)][tick].left
        and right[row] == one[flight % len(recorded)][tick].right
        for tick, (readings, (left, right)) in enumerate(zip(batches, runs[0][1], strict=True))
        for row, flight in enumerate(readings.flights)
        if flight < len(recorded)
    )
    print(
        f'HomingController.batch, {args.flights} flights, {len(batches)} ticks '
        f'({flight_ticks} flight-ticks): {best / flight_ticks * 1e6:.3f} us per flight-tick '
        f'(best of {args.repeats}; the first, loading the compiled code: '
        f'{first / flight_ticks * 1e6:.3f} us)'
    )
    print(f'HomingController.update, one flight at a time: {single_us:.1f} us per tick')
    print(f'commands of the batch equal to the one-flight path: {equal}')


if __name__ == '__main__':
    main()
