"""Sobol indices of a vectorised model, by SALib or by the paper's own estimators.

Both paths take a model in SALib's contract, ``model(X) -> Y`` with ``X`` an ``(N, D)``
array in the inputs' units and ``Y`` of length N, and a map from the unit hypercube to those
units, so that the opening model and a test function with known indices (Ishigami) run
through the very same code.

- ``saltelli``: SALib's Sobol' sampling (scrambled, seeded, N a power of two) and SALib's
  analysis (Saltelli 2010 / Jansen estimators, bootstrap confidence intervals, second order
  on request). N (D + 2) evaluations, N (2 D + 2) with second order.
- ``paper``: the paper's Eqs. 18 to 21 over two Latin hypercube matrices A and B::

      f0   = mean f(A)                           (18)
      D    = mean f(A)^2 - f0^2                  (19)
      D_i  = mean f(A) f(B_A^(i)) - f0^2         (20)  B with column i taken from A
      D_-i = mean f(A) f(A_B^(i)) - f0^2         (21)  A with column i taken from B

  S1_i = D_i / D and ST_i = 1 - D_-i / D (Eqs. 16 and 17). N (2 D + 1) evaluations.
  Confidence intervals by bootstrap over the N rows, as SALib does.
"""

from dataclasses import dataclass, field
import time
from typing import Callable, Optional, Sequence, Union

import numpy as np

Model = Callable[[np.ndarray], np.ndarray]
UnitMap = Callable[[np.ndarray], np.ndarray]
#: Smallest N of the paper's estimator (a bootstrap needs a few rows).
MIN_PAPER_SAMPLES = 4


@dataclass(frozen=True)
class Estimates:
    """What a method's analysis returns: indices, half-widths and the outputs of A."""

    S1: np.ndarray
    S1_conf: np.ndarray
    ST: np.ndarray
    ST_conf: np.ndarray
    base_outputs: np.ndarray
    S2: Optional[np.ndarray] = None
    S2_conf: Optional[np.ndarray] = None


class StudyMethod:
    """A way to estimate Sobol indices: its design, its analysis and the N it accepts.

    The libraries a method needs are imported when it runs, so a command pays only for the
    method it uses.
    """

    name: str = ''
    second_order: bool = False  # whether it can estimate S2

    def check_samples(self, samples: int) -> None:
        """Raise ``ValueError`` if ``samples`` does not suit this method."""
        if samples < 2:
            raise ValueError(f'N = {samples} is too small; a study needs N >= 2 base samples')

    def evaluations(self, samples: int, dims: int, second_order: bool = False) -> int:
        """Number of model evaluations of one study."""
        raise NotImplementedError

    def design(self, samples: int, dims: int, seed: int, second_order: bool) -> np.ndarray:
        """The unit-hypercube samples to evaluate, ``(evaluations, dims)``."""
        raise NotImplementedError

    def analyse(self, y, samples, dims, second_order, num_resamples, conf_level, seed):
        """:class:`Estimates` from the outputs ``y`` of :meth:`design`."""
        raise NotImplementedError


class SaltelliMethod(StudyMethod):
    """SALib's Sobol' sampling (scrambled, seeded, N a power of two) and its analysis."""

    name = 'saltelli'
    second_order = True

    def check_samples(self, samples: int) -> None:
        """See :meth:`StudyMethod.check_samples`."""
        super().check_samples(samples)
        if not is_power_of_two(samples):
            below = 1 << max(samples.bit_length() - 1, 0)
            raise ValueError(
                f"N = {samples} is not a power of two; SALib's Sobol' sequence keeps its "
                f'balance only at N = 2^k (nearest: {below} or {2 * below})'
            )

    def evaluations(self, samples: int, dims: int, second_order: bool = False) -> int:
        """See :meth:`StudyMethod.evaluations`."""
        return samples * ((2 * dims + 2) if second_order else (dims + 2))

    @staticmethod
    def _problem(dims: int) -> dict:
        names = [f'x{i}' for i in range(dims)]
        return {'num_vars': dims, 'names': names, 'bounds': [[0.0, 1.0]] * dims}

    def design(self, samples, dims, seed, second_order):
        """See :meth:`StudyMethod.design`."""
        from SALib.sample import sobol as salib_sample

        problem = self._problem(dims)
        return salib_sample.sample(problem, samples, calc_second_order=second_order, seed=seed)

    def analyse(self, y, samples, dims, second_order, num_resamples, conf_level, seed):
        """See :meth:`StudyMethod.analyse`."""
        from SALib.analyze import sobol as salib_analyze

        # SALib seeds its bootstrap only for a truthy seed; seed + 1 is never 0.
        result = salib_analyze.analyze(
            self._problem(dims),
            y,
            calc_second_order=second_order,
            num_resamples=num_resamples,
            conf_level=conf_level,
            seed=seed + 1,
        )
        s1, s1c, st, stc = (np.asarray(result[k]) for k in ('S1', 'S1_conf', 'ST', 'ST_conf'))
        return Estimates(
            S1=s1,
            S1_conf=s1c,
            ST=st,
            ST_conf=stc,
            base_outputs=y.reshape(samples, -1)[:, 0],  # rows of A
            S2=np.asarray(result['S2']) if second_order else None,
            S2_conf=np.asarray(result['S2_conf']) if second_order else None,
        )


class PaperMethod(StudyMethod):
    """The paper's Eqs. 18 to 21 on two Latin hypercubes (see :func:`paper_design`)."""

    name = 'paper'

    def check_samples(self, samples: int) -> None:
        """See :meth:`StudyMethod.check_samples`."""
        super().check_samples(samples)
        if samples < MIN_PAPER_SAMPLES:
            raise ValueError(f'N = {samples} is too small; the paper method needs N >= 4')

    def evaluations(self, samples: int, dims: int, second_order: bool = False) -> int:
        """See :meth:`StudyMethod.evaluations`."""
        return samples * (2 * dims + 1)

    def design(self, samples, dims, seed, second_order):
        """See :meth:`StudyMethod.design`."""
        return paper_design(samples, dims, seed)

    def analyse(self, y, samples, dims, second_order, num_resamples, conf_level, seed):
        """See :meth:`StudyMethod.analyse`."""
        s1, s1c, st, stc = paper_estimates(y, samples, dims, num_resamples, conf_level, seed + 1)
        return Estimates(S1=s1, S1_conf=s1c, ST=st, ST_conf=stc, base_outputs=y[:samples])


#: The study methods by name, in the order of the ``--method`` choices.
METHODS: dict[str, StudyMethod] = {m.name: m for m in (SaltelliMethod(), PaperMethod())}


def study_method(method: Union[str, StudyMethod]) -> StudyMethod:
    """The method of that name (a :class:`StudyMethod` is returned as it is)."""
    if isinstance(method, StudyMethod):
        return method
    try:
        return METHODS[method]
    except KeyError:
        raise ValueError(f'unknown method {method!r}; known: {", ".join(METHODS)}') from None


@dataclass
class SobolIndices:
    """First-order and total indices with their confidence half-widths, one per input."""

    method: str
    names: list
    S1: np.ndarray
    S1_conf: np.ndarray
    ST: np.ndarray
    ST_conf: np.ndarray
    samples: int
    evaluations: int
    seconds: float
    seed: int
    conf_level: float
    num_resamples: int
    output_mean: float
    output_std: float
    S2: Optional[np.ndarray] = None
    S2_conf: Optional[np.ndarray] = None
    timings_s: dict = field(default_factory=dict)

    def as_dict(self) -> dict:
        """JSON-ready mapping (lists, floats; NaN kept out of second-order blanks)."""
        out = {
            'method': self.method,
            'names': list(self.names),
            'S1': _floats(self.S1),
            'S1_conf': _floats(self.S1_conf),
            'ST': _floats(self.ST),
            'ST_conf': _floats(self.ST_conf),
            'samples': int(self.samples),
            'evaluations': int(self.evaluations),
            'seconds': float(self.seconds),
            'seed': int(self.seed),
            'conf_level': float(self.conf_level),
            'num_resamples': int(self.num_resamples),
            'output_mean': float(self.output_mean),
            'output_std': float(self.output_std),
            'timings_s': {k: float(v) for k, v in self.timings_s.items()},
        }
        if self.S2 is not None:
            out['S2'] = [[_json_float(v) for v in row] for row in self.S2]
            out['S2_conf'] = [[_json_float(v) for v in row] for row in self.S2_conf]
        return out


def _floats(values) -> list:
    return [float(v) for v in np.asarray(values, dtype=float)]


def _json_float(value) -> Optional[float]:
    value = float(value)
    return value if np.isfinite(value) else None


def is_power_of_two(n: int) -> bool:
    """True for 1, 2, 4, 8, ..."""
    return n > 0 and (n & (n - 1)) == 0


def sobol_indices(
    model: Model,
    names: Sequence[str],
    to_physical: UnitMap,
    samples: int,
    seed: int,
    method: Union[str, StudyMethod] = 'saltelli',
    second_order: bool = False,
    num_resamples: int = 100,
    conf_level: float = 0.95,
) -> SobolIndices:
    """Estimate Sobol indices of ``model`` over the inputs ``names``.

    Parameters
    ----------
    model
        ``model(X) -> Y``: ``X`` of shape ``(M, D)`` in the inputs' units, ``Y`` of length M.
    names
        The D inputs, in column order.
    to_physical
        Maps an ``(M, D)`` array of unit-hypercube samples to the inputs' units.
    samples
        N, the number of base samples (a power of two for ``saltelli``).
    seed
        Seed of the sampling; the bootstrap of the confidence intervals uses ``seed + 1``.
    method
        ``saltelli`` (SALib) or ``paper`` (Eqs. 18 to 21 on Latin hypercubes).
    second_order
        Also estimate S2 (``saltelli`` only).
    num_resamples, conf_level
        Bootstrap resamples and level of the confidence intervals.
    """

    def one_column(x: np.ndarray) -> np.ndarray:
        return np.asarray(model(x), dtype=float).reshape(-1, 1)

    return sobol_indices_by_output(
        one_column,
        ('output',),
        names,
        to_physical,
        samples,
        seed,
        method=method,
        second_order=second_order,
        num_resamples=num_resamples,
        conf_level=conf_level,
    )['output']


def sobol_indices_by_output(
    model: Model,
    outputs: Sequence[str],
    names: Sequence[str],
    to_physical: UnitMap,
    samples: int,
    seed: int,
    method: Union[str, StudyMethod] = 'saltelli',
    second_order: bool = False,
    num_resamples: int = 100,
    conf_level: float = 0.95,
) -> dict[str, SobolIndices]:
    """Sobol indices of several outputs of one model on one design, one run of the model.

    ``model(X)`` returns an ``(M, K)`` array, column k the output ``outputs[k]``; the other
    arguments as :func:`sobol_indices`. Each output is analysed on its own with the same
    seeds, so each one's indices are those a study of that output alone gives, to the bit.
    """
    method = study_method(method)
    method.check_samples(samples)
    if second_order and not method.second_order:
        raise ValueError('second-order indices are available with --method saltelli only')
    dims = len(names)
    start = time.perf_counter()
    unit = method.design(samples, dims, seed, second_order)
    sampled = time.perf_counter()
    values = np.asarray(model(to_physical(unit)), dtype=float)
    if values.shape != (unit.shape[0], len(outputs)):
        raise ValueError(
            f'model returned shape {values.shape} for {unit.shape[0]} samples and '
            f'{len(outputs)} outputs'
        )
    if not np.all(np.isfinite(values)):
        raise ValueError('model returned NaN or infinite values')
    evaluated = time.perf_counter()
    results = {}
    for k, output in enumerate(outputs):
        analysis_start = time.perf_counter()
        y = np.ascontiguousarray(values[:, k])
        est = method.analyse(y, samples, dims, second_order, num_resamples, conf_level, seed)
        base_y = est.base_outputs
        done = time.perf_counter()
        results[output] = SobolIndices(
            method=method.name,
            names=list(names),
            S1=est.S1,
            S1_conf=est.S1_conf,
            ST=est.ST,
            ST_conf=est.ST_conf,
            S2=est.S2,
            S2_conf=est.S2_conf,
            samples=samples,
            evaluations=int(y.shape[0]),
            seconds=(evaluated - start) + (done - analysis_start),
            seed=seed,
            conf_level=conf_level,
            num_resamples=num_resamples,
            output_mean=float(np.mean(base_y)),
            output_std=float(np.std(base_y, ddof=1)) if samples > 1 else 0.0,
            timings_s={
                'sampling': sampled - start,
                'model': evaluated - sampled,
                'analysis': done - analysis_start,
            },
        )
    return results


def paper_design(samples: int, dims: int, seed: int) -> np.ndarray:
    """The paper's design in the unit hypercube: ``[A; B_A^(1..D); A_B^(1..D)]``.

    A and B are two independent Latin hypercubes of N rows. ``B_A^(i)`` is B with column i
    from A, ``A_B^(i)`` is A with column i from B. Shape ``(N (2 D + 1), D)``.
    """
    from scipy.stats import qmc

    rng = np.random.default_rng(seed)
    a = qmc.LatinHypercube(d=dims, seed=rng).random(samples)
    b = qmc.LatinHypercube(d=dims, seed=rng).random(samples)
    blocks = [a]
    for i in range(dims):
        ba = b.copy()
        ba[:, i] = a[:, i]
        blocks.append(ba)
    for i in range(dims):
        ab = a.copy()
        ab[:, i] = b[:, i]
        blocks.append(ab)
    return np.concatenate(blocks)


def paper_indices(f_a: np.ndarray, f_ba: np.ndarray, f_ab: np.ndarray) -> tuple:
    """S1 and ST of one input by Eqs. 18 to 21; the arrays' last axis runs over the N rows.

    ``f_a``, ``f_ba`` (B with this input's column from A) and ``f_ab`` (A with this input's
    column from B) share one shape, ``(N,)`` or ``(R, N)`` for R bootstrap resamples.
    """
    f0 = np.mean(f_a, axis=-1)
    variance = np.mean(f_a * f_a, axis=-1) - f0 * f0
    d_i = np.mean(f_a * f_ba, axis=-1) - f0 * f0
    d_not_i = np.mean(f_a * f_ab, axis=-1) - f0 * f0
    return d_i / variance, 1.0 - d_not_i / variance


def paper_estimates(
    y: np.ndarray, samples: int, dims: int, num_resamples: int, conf_level: float, seed: int
) -> tuple:
    """S1, S1_conf, ST, ST_conf from the outputs of :func:`paper_design`.

    The bootstrap draws N rows with replacement ``num_resamples`` times (the same rows for
    every input) and takes the spread of the re-estimated indices, as SALib does.
    """
    from scipy.stats import norm

    f_a = y[:samples]
    f_ba = y[samples : (dims + 1) * samples].reshape(dims, samples)
    f_ab = y[(dims + 1) * samples :].reshape(dims, samples)
    rows = np.random.default_rng(seed).integers(samples, size=(num_resamples, samples))
    f_a_boot = f_a[rows]
    z = norm.ppf(0.5 + conf_level / 2.0)
    out = np.empty((4, dims))
    for i in range(dims):
        out[0, i], out[2, i] = paper_indices(f_a, f_ba[i], f_ab[i])
        s1_boot, st_boot = paper_indices(f_a_boot, f_ba[i][rows], f_ab[i][rows])
        out[1, i] = z * s1_boot.std(ddof=1)
        out[3, i] = z * st_boot.std(ddof=1)
    return out[0], out[1], out[2], out[3]


def convergence(
    model: Model,
    names: Sequence[str],
    to_physical: UnitMap,
    sample_sizes: Sequence[int],
    seed: int,
    method: Union[str, StudyMethod] = 'saltelli',
    num_resamples: int = 100,
    conf_level: float = 0.95,
) -> list:
    """One :func:`sobol_indices` run per sample size (the paper's Fig. 10), same seed each."""
    method = study_method(method)
    for n in sample_sizes:
        method.check_samples(n)
    return [
        sobol_indices(
            model,
            names,
            to_physical,
            samples=n,
            seed=seed,
            method=method,
            num_resamples=num_resamples,
            conf_level=conf_level,
        )
        for n in sample_sizes
    ]
