"""The reference law on issue 19's draws, offline: misses, flights per second, memory.

`python bench/bench_guided_loop.py [--draws 200] [--seed 19]`. Each draw: release 1000 m
above the ground (the validation canopy and load), the target at a random bearing 0 to 1 km
from the release point, a constant wind of 0 to 6 m/s from any direction, sensor noise on
(its seed the draw's). Every draw is flown twice, with the reference controller
(``HomingController``, 10 Hz) and without brakes, by ``guidance.flight.fly_guided``. Printed:
the landing statistics of both (``dispersion.statistics``), guided flights per second of
simulated flight and wall time, and the peak resident memory. Nothing here is tuned to the
issue's expectation (median under 75 m, P90 under 150 m); the verdict printed is the one
measured.
"""

import argparse
import math
import resource
import sys
import time

import numpy as np

from parafoil_sim.dispersion.statistics import landing_statistics
from parafoil_sim.guidance.controller import HomingController
from parafoil_sim.guidance.flight import fly_guided, navigation_settings
from parafoil_sim.guidance.homing import BrakeCommand
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.sensors.settings import TelemetrySettings
from parafoil_sim.sensors.telemetry import Telemetry

INPUTS = OpeningInputs(deploy_altitude_m=1000.0)


class NoBrakes:
    def update(self, readings):
        return BrakeCommand(0.0, 0.0)


def draw_settings(rng: np.random.Generator, index: int) -> TelemetrySettings:
    bearing = rng.uniform(0.0, 2.0 * math.pi)
    distance = rng.uniform(0.0, 1000.0)
    speed = rng.uniform(0.0, 6.0)
    towards = rng.uniform(0.0, 2.0 * math.pi)
    east, north = distance * math.sin(bearing), distance * math.cos(bearing)
    lat, lon = Telemetry(INPUTS, TelemetrySettings()).geodetic_deg(east, north, 0.0)
    return TelemetrySettings(
        sensor_noise=True,
        noise_seed=index,
        wind_east_mps=speed * math.sin(towards),
        wind_north_mps=speed * math.cos(towards),
        target_latitude_deg=lat,
        target_longitude_deg=lon,
    )


def relative_landing(result, settings: TelemetrySettings) -> tuple[float, float]:
    """Landing point east and north of the target, m."""
    miss, bearing = result.landing.miss_m, math.radians(result.landing.miss_bearing_deg)
    return miss * math.sin(bearing), miss * math.cos(bearing)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--draws', type=int, default=200)
    parser.add_argument('--seed', type=int, default=19)
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    guided, unguided = [], []
    flown_s, wall_s = 0.0, 0.0
    for k in range(args.draws):
        settings = draw_settings(rng, k)
        navigation = navigation_settings(settings, INPUTS)
        start = time.perf_counter()
        flight = fly_guided(INPUTS, HomingController(navigation), settings=settings)
        wall_s += time.perf_counter() - start
        flown_s += flight.final.time_s
        guided.append(relative_landing(flight, settings))
        unguided.append(
            relative_landing(fly_guided(INPUTS, NoBrakes(), settings=settings), settings)
        )
        print(f'\r{k + 1}/{args.draws} draws', end='', file=sys.stderr, flush=True)
    print(file=sys.stderr)
    print(f'{args.draws} draws, seed {args.seed}: release 1000 m, target 0 to 1 km away, '
          'wind 0 to 6 m/s from any direction, sensor noise on')  # fmt: skip
    header = ''.join(f'{h:>9}' for h in ('median', 'P90', 'max', 'CEP50', 'CEP90'))
    print(f'{"":<10}{header}  within 25/50/100/250 m')
    for name, points in (('guided', guided), ('unguided', unguided)):
        s = landing_statistics(*np.array(points).T)
        within = '/'.join(f'{s.fraction_within_m[r]:.2f}' for r in (25, 50, 100, 250))
        print(f'{name:<10}{s.miss_median_m:9.1f}{s.miss_p90_m:9.1f}{s.miss_max_m:9.1f}'
              f'{s.cep50_m:9.1f}{s.cep90_m:9.1f}  {within}')  # fmt: skip
        if name == 'guided':
            verdict = s.miss_median_m < 75.0 and s.miss_p90_m < 150.0
            expectation = s
    print(
        f'expected median < 75 m and P90 < 150 m: {"met" if verdict else "NOT met"} '
        f'({expectation.miss_median_m:.1f} m, {expectation.miss_p90_m:.1f} m)'
    )
    print(
        f'guided flights: {args.draws / wall_s:.2f} per second of wall time, mean flight '
        f'{flown_s / args.draws:.0f} s simulated ({flown_s / wall_s:.0f}x real time); '
        f'1000 flights of 150 s would take {1000 * 150.0 * wall_s / flown_s:.0f} s '
        '(target 60 s)'
    )
    print(
        f'peak resident memory {resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:.0f} MB'
    )
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
