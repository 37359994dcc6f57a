"""Model timings: one drop (in process and as the simulate_opening command) and a batch.

Run with `make bench`. Medians of repeats; the ratio of one batch drop to one solver drop is
measured in the same run.
"""

import os
import statistics
import subprocess
import sys
import time

import numpy as np

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.batch import peak_forces
from parafoil_sim.model.stepper import OpeningStepper

LOW = np.array([1000.0, 100.0, 50.0, 100.0, 30.0])
HIGH = np.array([4000.0, 400.0, 80.0, 7000.0, 90.0])


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main():
    inputs = OpeningInputs()
    solver_s = median_time(lambda: simulate_drop(inputs), 21)
    exe = os.path.join(os.path.dirname(sys.executable), 'simulate_opening')
    cli_s = median_time(
        lambda: subprocess.run([exe, '--json'], check=True, capture_output=True), 5
    )
    x = LOW + (HIGH - LOW) * np.random.default_rng(0).random((28672, 5))
    batch_s = median_time(lambda: peak_forces(x), 5)
    stepper = OpeningStepper(inputs)
    start = time.perf_counter()
    stepper.advance_to(inputs.t_f2_s + 10.0)
    step_us = (time.perf_counter() - start) / stepper.steps_taken * 1e6
    print(f'simulate_drop, validation case (in process): {solver_s * 1e3:.1f} ms (median of 21)')
    print(f'simulate_opening --json (whole command):      {cli_s:.2f} s (median of 5)')
    print(
        f'peak_forces, 28 672 Table 4 drops:            {batch_s:.2f} s (median of 5), '
        f'{28672 / batch_s:,.0f} drops/s'
    )
    print(f'batch vs solver per drop (same run):          {solver_s / (batch_s / 28672):.0f}x')
    print(f'stepper: {step_us:.1f} us per 1 ms internal step ({stepper.steps_taken} steps)')


if __name__ == '__main__':
    main()
