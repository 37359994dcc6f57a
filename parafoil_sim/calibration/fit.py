"""Fit model inputs to a measured opening: bounded, scaled least squares.

Two kinds of measurement:

- **A force trace** (:func:`fit_trace`): minimise ``sum_i (F_model(t_i) - F_i)^2`` over the
  trace's times. The model force at the trace times comes from the accurate single-drop
  solver (:func:`simulate_drop`, ``solve_ivp`` DOP853 at rtol 1e-10) on an output grid of
  :data:`TRACE_OUTPUT_STEP_S`, interpolated linearly to the trace's times (the grid holds
  t_f1 and t_f2, where the force has its kinks). That is one ``solve_ivp`` run per
  evaluation, about 18 ms for a 2 s trace, agreeing with the solver's dense output at the
  trace times to 4e-8 of the peak; the fixed-step :class:`OpeningStepper` is as accurate
  (2e-9) but a Python loop of 1 ms steps, about 5x slower (``bench/bench_calibration.py``
  measures both). Standard errors come from the Jacobian J at the optimum and the residual:
  ``cov = s^2 (J^T J)^-1``, ``s^2 = RSS / (m - p)``, the usual nonlinear least-squares
  (Gauss-Newton) estimate, valid for independent errors of one variance.
- **One measured peak** (:func:`fit_peak`): the model's peak force and peak time match a
  measured pair, relative residuals ``(F / F_m - 1, t / t_m - 1)``. Every evaluation goes
  through the vectorised batch (:func:`parafoil_sim.model.batch.peak_forces`): the point and
  its finite-difference neighbours are one call with the fitted inputs as columns. From the
  batch's optimum the solver takes the last Newton steps (a handful of runs), because the
  batch's fixed grids lose accuracy where the first stage is long or n < 1 (0.6 % in peak
  time at n = 0.6, lambda_1 = 16). Two inputs fitted to two numbers have no residual to
  estimate an error from: no standard errors.

The fitted inputs are kept inside their bounds (:data:`SPECS_BY_NAME`), and scaled by their
starting values so that the optimiser sees numbers of order one.
"""

from dataclasses import dataclass
import math
from typing import Optional, Sequence

import numpy as np
from scipy.optimize import least_squares

from ..cli import UsageError
from ..model.batch import peak_forces
from ..model.parameters import InputError, OpeningInputs, SPECS_BY_NAME
from ..model.solver import simulate_drop
from .trace import Trace

DEFAULT_FIT: tuple[str, ...] = ('inflation_exponent', 'lambda_initial')
#: Output grid of the solver for trace fits, s (the interpolation error is below 1e-7).
TRACE_OUTPUT_STEP_S = 1e-4
#: Relative finite-difference step of the Jacobian (well above the model's noise, ~1e-8).
DIFF_STEP = 1e-5
#: A peak fit reaches its target when both relative residuals are below this.
PEAK_TOLERANCE = 1e-4
DEFAULT_MAX_EVALUATIONS = 200
#: Time the model runs past the last trace sample, s (so the window always holds it).
_WINDOW_MARGIN_S = 0.01


@dataclass(frozen=True)
class FitResult:
    """The outcome of a fit, converged or not (``converged``, ``message``)."""

    names: tuple[str, ...]
    inputs: OpeningInputs  # the fitted model (or the best point of a failed fit)
    start: OpeningInputs  # the uncalibrated model
    standard_errors: Optional[dict[str, float]]
    residual_rms_n: Optional[float]
    peak_force_n: float
    peak_time_s: float
    measured_peak_force_n: float
    measured_peak_time_s: float
    converged: bool
    evaluations: int
    message: str

    @property
    def fitted(self) -> dict[str, float]:
        """The fitted inputs, ``{name: value}``."""
        values = self.inputs.as_dict()
        return {name: values[name] for name in self.names}

    def as_dict(self) -> dict:
        """The ``--json`` record of ``calibrate_opening``."""
        return {
            'fitted': self.fitted,
            'standard_errors': self.standard_errors,
            'residual_rms_n': self.residual_rms_n,
            'peak_force_n': self.peak_force_n,
            'peak_time_s': self.peak_time_s,
            'measured_peak_force_n': self.measured_peak_force_n,
            'measured_peak_time_s': self.measured_peak_time_s,
            'converged': self.converged,
            'evaluations': self.evaluations,
        }


class UnreachableTarget(UsageError):
    """No inputs inside the bounds carry the model to the measured peak."""


def check_fit_names(names: Sequence[str], held: Sequence[str]) -> tuple[str, ...]:
    """The inputs to fit, checked: known, each once, not also held fixed."""
    names = tuple(names)
    if not names:
        raise UsageError('--fit: no input to fit')
    for name in names:
        if name not in SPECS_BY_NAME:
            raise UsageError(
                f'--fit: unknown model input {name!r}; known: {", ".join(SPECS_BY_NAME)}'
            )
        if name in held:
            raise UsageError(f'--fit: {name} is fitted and also given as a fixed option')
    if len(set(names)) != len(names):
        raise UsageError(f'--fit: an input appears twice in {",".join(names)}')
    return names


def trace_forces(inputs: OpeningInputs, time_s: np.ndarray) -> np.ndarray:
    """The model's opening force at ``time_s`` (s, increasing), N: one solver run."""
    glide_s = max(0.0, float(time_s[-1]) - inputs.t_f2_s) + _WINDOW_MARGIN_S
    result = simulate_drop(inputs, glide_duration_s=glide_s, output_step_s=TRACE_OUTPUT_STEP_S)
    return np.interp(time_s, result.time_s, result.opening_force_n)


def not_converged_message(prog: str, message: str, best: dict, evaluations: int) -> str:
    """The one line of a fit that did not converge: why, its best point, nothing written."""
    point = ', '.join(f'{name} = {value:.6g}' for name, value in best.items())
    return (
        f'{prog}: the fit did not converge: {message}; best point {point} '
        f'after {evaluations} evaluations; no file written'
    )


def input_bounds(names: Sequence[str], values: dict) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of the model inputs ``names`` for a fit, as two arrays (lower, upper).

    An open bound is kept by a margin of 1e-9 of the starting value's size (``values``).
    """
    lower, upper = [], []
    for name in names:
        spec = SPECS_BY_NAME[name]
        lo = -np.inf if spec.lower is None else spec.lower
        hi = np.inf if spec.upper is None else spec.upper
        margin = 1e-9 * max(abs(values[name]), 1.0)
        lower.append(lo + margin if spec.lower_open else lo)
        upper.append(hi - margin if spec.upper_open else hi)
    return np.array(lower), np.array(upper)


class _Problem:
    """The fitted inputs as a vector: bounds, scales, and the model at a point."""

    def __init__(self, names: tuple[str, ...], start: OpeningInputs):
        self.names = names
        self.start = start
        values = start.as_dict()
        self.x0 = np.array([values[n] for n in names])
        self.lower, self.upper = input_bounds(names, values)
        self.x0 = np.clip(self.x0, self.lower, self.upper)
        self.scale = np.where(self.x0 != 0.0, np.abs(self.x0), 1.0)
        self.evaluations = 0

    def inputs(self, x: np.ndarray) -> OpeningInputs:
        return self.start.replace(**{n: float(v) for n, v in zip(self.names, x, strict=True)})


def fit_trace(
    trace: Trace,
    names: Sequence[str] = DEFAULT_FIT,
    start: Optional[OpeningInputs] = None,
    max_evaluations: int = DEFAULT_MAX_EVALUATIONS,
) -> FitResult:
    """Least-squares fit of ``names`` to a measured force trace, with standard errors."""
    start = OpeningInputs() if start is None else start
    names = tuple(names)
    if len(trace.time_s) <= len(names):
        raise UsageError(
            f'{trace.source}: {len(trace.time_s)} points for {len(names)} fitted inputs; '
            'a fit with standard errors needs more points than inputs'
        )
    problem = _Problem(names, start)

    def residual(x):
        problem.evaluations += 1
        return trace_forces(problem.inputs(x), trace.time_s) - trace.force_n

    solution = _solve(problem, residual, max_evaluations)
    fitted = problem.inputs(solution.x)
    m, p = len(trace.time_s), len(names)
    rss = float(np.sum(solution.fun**2))
    errors = _standard_errors(solution.jac, rss / (m - p), names)
    summary = simulate_drop(fitted).summary
    peak = trace.peak_index
    return FitResult(
        names=names,
        inputs=fitted,
        start=start,
        standard_errors=errors,
        residual_rms_n=math.sqrt(rss / m),
        peak_force_n=float(summary.peak_force_n),
        peak_time_s=float(summary.peak_time_s),
        measured_peak_force_n=float(trace.force_n[peak]),
        measured_peak_time_s=float(trace.time_s[peak]),
        converged=bool(solution.success),
        evaluations=problem.evaluations,
        message=solution.message,
    )


def fit_peak(
    peak_force_n: float,
    peak_time_s: float,
    names: Sequence[str] = DEFAULT_FIT,
    start: Optional[OpeningInputs] = None,
    max_evaluations: int = DEFAULT_MAX_EVALUATIONS,
) -> FitResult:
    """Fit ``names`` (at most two) so that the model's peak is a measured force and time.

    Raises
    ------
    UnreachableTarget
        When the fit ends away from the target (within the inputs' bounds nothing better
        was found): the message says how close it came.
    """
    for value, option in (
        (peak_force_n, '--target-peak-force-n'),
        (peak_time_s, '--target-peak-time-s'),
    ):
        if not (math.isfinite(value) and value > 0.0):
            raise UsageError(f'{option} {value} must be finite and > 0')
    start = OpeningInputs() if start is None else start
    names = tuple(names)
    if len(names) > 2:
        raise UsageError(
            f'--fit: {len(names)} inputs for 2 measured numbers (peak force and time); '
            'fit at most two'
        )
    problem = _Problem(names, start)
    target = np.array([peak_force_n, peak_time_s])
    cache = {}

    def peaks(rows: np.ndarray) -> np.ndarray:
        problem.evaluations += len(rows)
        result = peak_forces(rows, names=names, base=start)
        return np.column_stack([result.peak_force_n, result.peak_time_s]) / target - 1.0

    def residual(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = peaks(x[None, :])[0]
        return cache[key]

    def jacobian(x):
        # Forward differences, stepping into the box: the point's neighbours in one batch call.
        step = DIFF_STEP * problem.scale
        step = np.where(x + step <= problem.upper, step, -step)
        rows = x[None, :] + np.diag(step)
        r0 = residual(x)
        return ((peaks(rows) - r0) / step[:, None]).T

    solution = _solve(problem, residual, max_evaluations, jac=jacobian)
    if solution.success:
        # The batch's fixed grids are accurate to about 1e-4 on common inputs but less where
        # the first stage is long or n < 1; the solver finishes from the batch's optimum (a
        # few solver runs, a Newton step or two).
        problem.x0 = solution.x

        def solver_residual(x):
            problem.evaluations += 1
            summary = simulate_drop(problem.inputs(x)).summary
            return np.array([summary.peak_force_n, summary.peak_time_s]) / target - 1.0

        solution = _solve(problem, solver_residual, max_evaluations)
    fitted = problem.inputs(solution.x)
    summary = simulate_drop(fitted).summary
    problem.evaluations += 1
    result = FitResult(
        names=names,
        inputs=fitted,
        start=start,
        standard_errors=None,
        residual_rms_n=None,
        peak_force_n=float(summary.peak_force_n),
        peak_time_s=float(summary.peak_time_s),
        measured_peak_force_n=float(peak_force_n),
        measured_peak_time_s=float(peak_time_s),
        converged=bool(solution.success),
        evaluations=problem.evaluations,
        message=solution.message,
    )
    miss = np.max(np.abs(solution.fun))
    if solution.success and miss > PEAK_TOLERANCE:
        values = ', '.join(f'{n} = {v:.6g}' for n, v in result.fitted.items())
        raise UnreachableTarget(
            f'target peak {peak_force_n:g} N at {peak_time_s:g} s: no {", ".join(names)} inside '
            f'their bounds reaches it; closest found {result.peak_force_n:.6g} N at '
            f'{result.peak_time_s:.4g} s ({values})'
        )
    return result


def _solve(problem: _Problem, residual, max_evaluations: int, jac='2-point'):
    try:
        return least_squares(
            residual,
            problem.x0,
            jac=jac,
            bounds=(problem.lower, problem.upper),
            x_scale=problem.scale,
            diff_step=DIFF_STEP,
            method='trf',
            max_nfev=max_evaluations,
        )
    except InputError as error:  # a step left the model's domain
        raise UsageError(f"the fit left the model inputs' domain: {error}") from None


def _standard_errors(jac: np.ndarray, variance: float, names) -> dict[str, Optional[float]]:
    """Square roots of the diagonal of ``variance (J^T J)^-1``; None where not identifiable."""
    jtj = jac.T @ jac
    try:
        cov = variance * np.linalg.inv(jtj)
    except np.linalg.LinAlgError:
        return {name: None for name in names}
    diagonal = np.diag(cov)
    return {
        name: (float(math.sqrt(v)) if math.isfinite(v) and v >= 0.0 else None)
        for name, v in zip(names, diagonal, strict=True)
    }
