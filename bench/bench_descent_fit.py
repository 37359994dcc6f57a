"""Benchmark of calibrate_descent's fit (not a test): ``--model point_mass|rigid_body``.

A 300 s noisy glide (the point mass with max_bank_deg 28, bank_time_constant_s 0.7,
brake_drag_gain 1.6; the rigid body with Cnda 0.02, CL0 0.28; wind 2.5 m/s east and
-1 m/s north, GNSS at 5 Hz with the node's default noise) under straight legs, turns both
ways and symmetric brake, flown by the one flight loop and handed to the fit as a
:class:`~parafoil_sim.calibration.flight_log.FlightLog` (no file: the fit alone is timed;
the attitude and body rates as the IMU reads them, each command acting from the tick that
shows it). For each of ``--seeds`` noise seeds: the fit's wall time; over the seeds, each
estimate's scatter (sample standard deviation) against the median reported standard error.

Targets (issue 29): a 300 s fit under 30 s (point mass), 2 minutes (rigid body); scatter
and standard errors within a factor 1.5 of each other. The verdict printed is the measured one.
"""

import argparse
import statistics
import time

import numpy as np

from parafoil_sim.calibration.descent_fit import (
    DEFAULT_FIT,
    fit_descent,
    FLIGHT_PLAN,
    POINT_MASS,
    RIGID_BODY,
)
from parafoil_sim.calibration.flight_log import flight_log, window_of
from parafoil_sim.calibration.log_readers import attitude_of_flu_in_enu
from parafoil_sim.flight_loop import Flight
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.stepper import opening_step_s
from parafoil_sim.sensors.settings import TelemetrySettings

FLOWN = {
    POINT_MASS: dict(max_bank_deg=28.0, bank_time_constant_s=0.7, brake_drag_gain=1.6),
    RIGID_BODY: dict(Cnda=0.02, CL0=0.28),
}
HELD = dict(deploy_altitude_m=2500.0)
LEG = list(FLIGHT_PLAN)
SCHEDULE = LEG + [(t + 150.0, left, right) for t, left, right in LEG]
GLIDE_S, RATE_HZ = 300.0, 5.0
TARGET_S = {POINT_MASS: 30.0, RIGID_BODY: 120.0}


def flown_log(seed: int, model: str = POINT_MASS):
    """The glide of one noise seed as the fit reads it."""
    inputs = OpeningInputs(**HELD, **FLOWN[model])
    settings = TelemetrySettings(
        wind_east_mps=2.5, wind_north_mps=-1.0, sensor_noise=True, noise_seed=seed
    )
    flight = Flight(inputs, settings, opening_step_s=opening_step_s(inputs), descent_model=model)
    rows, fixes, brakes, glide = list(SCHEDULE), [], [], None
    end = flight.t_f2_s + GLIDE_S
    k = 0
    while True:
        t = min(k / RATE_HZ, end)
        if rows and rows[0][0] <= t:
            flight.plant.advance_to(t)
        while rows and rows[0][0] <= t:
            flight.plant.set_command(rows[0][1], rows[0][2])
            rows.pop(0)
        step = flight.step(t, k)
        r = step.readings
        x, y, z, w = step.truth.orientation_xyzw
        gx, gy, gz = r.gyro_radps  # FLU, as the imu
        fixes.append(
            (
                t,
                r.latitude_deg,
                r.longitude_deg,
                r.altitude_m,
                *r.velocity_enu_mps,
                *attitude_of_flu_in_enu(w, x, y, z),
                gx,
                -gy,
                -gz,
            )
        )
        brakes.append((t, step.sample.left_brake, step.sample.right_brake))
        if glide is None and str(step.phase) == 'gliding':
            glide = t
        k += 1
        if step.sample.landed or t >= end:
            break
    f, b = np.array(fixes), np.array(brakes)
    return flight_log(
        'bench',
        f[:, 0],
        f[:, 1],
        f[:, 2],
        f[:, 3],
        f[:, 0],
        f[:, 4:7],
        b[:, 0],
        b[:, 1:],
        f[:, 0],
        f[:, 7:10],
        f[:, 10:13],
        glide,
        None,
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--seeds', type=int, default=20)
    parser.add_argument('--model', choices=(POINT_MASS, RIGID_BODY), default=POINT_MASS)
    args = parser.parse_args()
    values, errors, seconds = {}, {}, []
    start = OpeningInputs(**HELD)
    for seed in range(args.seeds):
        log = flown_log(seed, args.model)
        window = window_of(log, None, None)
        began = time.perf_counter()
        result = fit_descent(log, window, DEFAULT_FIT[args.model], start, model=args.model)
        seconds.append(time.perf_counter() - began)
        for name, e in result.estimates.items():
            values.setdefault(name, []).append(e.value)
            errors.setdefault(name, []).append(e.std_error)
        for key, band in (('wind_east_mps', 'east'), ('wind_north_mps', 'north')):
            e = getattr(result.wind[0], band)
            values.setdefault(key, []).append(e.value)
            errors.setdefault(key, []).append(e.std_error)
        print(f'seed {seed}: {seconds[-1]:.1f} s, {result.evaluations} evaluations', flush=True)
    print(
        f'fit time of a {GLIDE_S:.0f} s glide: median {statistics.median(seconds):.1f} s, '
        f'largest {max(seconds):.1f} s (target {TARGET_S[args.model]:.0f} s)'
    )
    if len(seconds) < 2:
        return  # a scatter needs two seeds
    print('input: mean, scatter (std over seeds), median standard error, ratio')
    for name in values:
        scatter = statistics.stdev(values[name])
        error = statistics.median(errors[name])
        print(
            f'{name}: {statistics.mean(values[name]):.6g}, {scatter:.3g}, {error:.3g}, '
            f'{scatter / error:.2f}'
        )


if __name__ == '__main__':
    main()
