"""Benchmark of calibrate_opening (``make bench``; not a test).

1. The model of a trace fit, side by side in one run: the solver on a 0.1 ms output grid
   interpolated to the trace times (what :func:`parafoil_sim.calibration.fit.trace_forces`
   does) against the fixed-step stepper (1 ms RK4 steps, ``advance_to`` each trace time),
   on a 1 kHz trace of 2 s; both against the solver's dense output at the trace times.
   Best of ``--repeats`` per evaluation, and the largest force error over the trace.
2. The trace calibration itself: two inputs (inflation_exponent, lambda_initial) fitted to
   that trace made by the model (n = 2, lambda_1 = 4) with 2 % noise, from the defaults:
   wall time, median of ``--repeats`` whole fits, model evaluations.
3. The peak fit (two inputs to the paper's flight-test peak, batch then solver): wall time.

Target (issue 10): the trace calibration under 10 s. The verdict printed is the measured one.
"""

import argparse
import statistics
import time

import numpy as np

from parafoil_sim.calibration.fit import fit_peak, fit_trace, trace_forces
from parafoil_sim.calibration.trace import Trace
from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.stepper import OpeningStepper

TRUTH = OpeningInputs(inflation_exponent=2.0, lambda_initial=4.0)


def stepper_forces(inputs: OpeningInputs, time_s: np.ndarray) -> np.ndarray:
    stepper = OpeningStepper(inputs, step_s=1e-3)
    return np.array([stepper.advance_to(float(t)).opening_force_n for t in time_s])


def best_of(fn, repeats):
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--repeats', type=int, default=3)
    args = parser.parse_args()
    t = np.arange(2001) * 1e-3
    drop = simulate_drop(TRUTH, glide_duration_s=1.0)
    reference = np.array([drop.force_at(float(ti)) for ti in t])
    peak = float(np.max(reference))

    print(f'1. model of a trace fit: {len(t)} points (1 kHz, 2 s), best of {args.repeats}')
    rows = []
    for name, fn in (
        ('solver, 0.1 ms grid, interpolated', lambda: trace_forces(TRUTH, t)),
        ('stepper, 1 ms RK4, advance_to', lambda: stepper_forces(TRUTH, t)),
    ):
        best, _, values = best_of(fn, args.repeats)
        error = float(np.max(np.abs(values - reference)) / peak)
        rows.append((name, best, error))
        print(f'  {name:36s} {best * 1e3:7.1f} ms/evaluation, max error {error:.1e} of peak')
    print(f'  stepper / solver time: {rows[1][1] / rows[0][1]:.1f} x')
    # Trace times off the solver's 0.1 ms grid: the interpolation error shows.
    off = np.sort(np.random.default_rng(2).uniform(0.0, 2.0, len(t)))
    off_reference = np.array([drop.force_at(float(ti)) for ti in off])
    for name, fn in (
        ('solver (times off the grid)', lambda: trace_forces(TRUTH, off)),
        ('stepper (times off the grid)', lambda: stepper_forces(TRUTH, off)),
    ):
        best, _, values = best_of(fn, args.repeats)
        error = float(np.max(np.abs(values - off_reference)) / peak)
        print(f'  {name:36s} {best * 1e3:7.1f} ms/evaluation, max error {error:.1e} of peak')

    noisy = reference + 0.02 * peak * np.random.default_rng(1).standard_normal(len(t))
    trace = Trace(t, noisy, 'bench')
    _, wall, result = best_of(lambda: fit_trace(trace), args.repeats)
    fitted = ', '.join(
        f'{k} = {v:.4f} +- {result.standard_errors[k]:.4f}' for k, v in result.fitted.items()
    )
    print(
        f'2. trace calibration, 2 inputs, 2 % noise: median wall {wall:.2f} s of '
        f'{args.repeats}, {result.evaluations} model evaluations, converged {result.converged}'
    )
    print(f'  {fitted} (truth 2, 4)')
    _, peak_wall, peak_result = best_of(lambda: fit_peak(11061.26, 0.74), args.repeats)
    print(
        f'3. peak fit to 11 061.26 N at 0.74 s: median wall {peak_wall:.2f} s, '
        f'{peak_result.evaluations} drops (batch rows and solver runs)'
    )
    ok = wall < 10.0
    print(f'verdict: trace calibration under 10 s: {"yes" if ok else "NO"}')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
