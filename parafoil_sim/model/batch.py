"""Many drops at once: the peak opening force of an N x D array of inputs.

The SALib model contract: ``peak_forces(X)`` takes an ``(N, D)`` array whose columns are
model inputs (by default the five of the paper's Table 4: load mass, canopy area, speed,
altitude and angle) and returns N peak forces and N peak times. Inputs that are not columns
are held at ``base``.

Each drop is integrated with classical Runge-Kutta on its own grid, stage by stage in the
stage's normalised time, so that every drop has its kinks t_f1 and t_f2 exactly on grid
points and no step crosses one. The peak is the largest grid value refined by a parabola
through its neighbours. Each stage starts on a fixed step count (the glide's from each
drop's own fastest rate); the contract (peak force to 0.1 %, peak time to 1 ms) then sets the
step where the peak is: the parabola's error is bounded from the third differences of the
grid (f''' h^3: time error ~ h^2, force error ~ h^3), and a stage whose bound exceeds half the
contract is run again with the step that brings it within (:func:`.kernels.drop_peak`). For
n < 1 the initial stage is graded, t = t_f1 s^(1/n) on a uniform grid in s, which makes the
(t/t_f1)^n law, singular at t = 0, linear in s. On the Table 4 box 2 % of the drops are
refined; a 6.3 s initial inflation (2000 m^2, 2000 kg) gets the steps its peak needs. The tests
check the result against the adaptive single-drop solver and the oracle over the input box.

The loop is :func:`.kernels.batch_peaks` over the one definition of the equations
(:mod:`.dynamics`), compiled by numba with the drops shared among the cores.
"""

from dataclasses import dataclass
from typing import Callable, Optional, Sequence

import numpy as np

from . import compiled
from .parameters import (
    check_wing_loading,
    DEFAULT_GLIDE_DURATION_S,
    INPUT_ORDER,
    InputError,
    OpeningInputs,
    SPECS_BY_NAME,
)

#: The columns of the paper's Sobol study (its Table 4), in its order.
PAPER_STUDY_INPUTS: tuple[str, ...] = (
    'load_mass_kg',
    'canopy_area_m2',
    'deploy_speed_mps',
    'deploy_altitude_m',
    'deploy_angle_deg',
)

STEPS_INITIAL_INFLATION = 80
STEPS_FILLING = 30
MIN_STEPS_GLIDE = 100
MAX_STEPS_GLIDE = 200_000
#: Glide steps are set per drop so that the fastest rate times the step stays below this.
GLIDE_RATE_STEP_PRODUCT = 0.5
#: The batch's contract (spec): peak force to 0.1 %, peak time to 1 ms.
CONTRACT_FORCE_REL = 1e-3
CONTRACT_TIME_S = 1e-3
#: Share of the contract given to the parabola that refines the peak between grid points; the
#: other half is left to the RK4 error of the state. A stage whose vertex error bound exceeds it is
#: run again with more steps (kernels.drop_peak), so the step near the peak follows the
#: contract, not the stage's length.
PEAK_ERROR_SHARE = 0.5
#: Most steps a stage is given when its peak asks for more (about 1 ms steps over 20 s).
MAX_STEPS_STAGE = 20_000
DEFAULT_CHUNK_SIZE = 4096


@dataclass(frozen=True)
class BatchPeaks:
    """Peak opening force (N) and its time (s), one element per drop."""

    peak_force_n: np.ndarray
    peak_time_s: np.ndarray


def validate_columns(samples: np.ndarray, names: Sequence[str]) -> np.ndarray:
    """Return ``samples`` as a float (N, D) array, or raise :class:`InputError`.

    The message names the input, the first offending row and its value.
    """
    x = np.asarray(samples, dtype=float)
    if x.ndim != 2 or x.shape[1] != len(names):
        raise InputError(f'samples must be an N x {len(names)} array, got shape {x.shape}')
    for j, name in enumerate(names):
        if name not in SPECS_BY_NAME:
            raise InputError(f'unknown model input {name!r}')
        spec = SPECS_BY_NAME[name]
        col = x[:, j]
        bad = ~np.isfinite(col)
        if spec.lower is not None:
            bad |= (col <= spec.lower) if spec.lower_open else (col < spec.lower)
        if spec.upper is not None:
            bad |= (col >= spec.upper) if spec.upper_open else (col > spec.upper)
        if bad.any():
            row = int(np.argmax(bad))
            try:
                spec.check(col[row])
            except InputError as error:
                raise InputError(f'row {row}: {error}') from None
    return x


def checked_samples(samples: np.ndarray, names: Sequence[str], base: OpeningInputs) -> np.ndarray:
    """``samples`` as a float (N, D) array of valid drops, or raise :class:`InputError`.

    Each column within its input's bounds (:func:`validate_columns`), no input twice, and the
    wing loading of every row (columns, else ``base``) within its bounds.
    """
    x = validate_columns(samples, names)
    names = list(names)
    if len(set(names)) != len(names):
        raise InputError(f'an input appears twice among the columns {names}')
    column = {name: x[:, j] for j, name in enumerate(names)}
    check_wing_loading(
        column.get('load_mass_kg', base.load_mass_kg)
        + column.get('parafoil_mass_kg', base.parafoil_mass_kg),
        column.get('canopy_area_m2', base.canopy_area_m2),
    )
    return x


def peak_forces(
    samples: np.ndarray,
    names: Sequence[str] = PAPER_STUDY_INPUTS,
    base: Optional[OpeningInputs] = None,
    glide_duration_s: float = DEFAULT_GLIDE_DURATION_S,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    progress: Optional[Callable[[int], None]] = None,
    engine: Optional[compiled.Engine] = None,
) -> BatchPeaks:
    """Peak opening force and peak time of every row of ``samples``.

    Parameters
    ----------
    samples
        ``(N, D)`` array; column j is the model input ``names[j]`` in its own unit.
    names
        The model inputs of the columns.
    base
        Values of the inputs that are not columns (default: the validation case).
    glide_duration_s
        Simulated time after full opening, s, as in :func:`simulate_drop`.
    chunk_size
        Drops integrated together; bounds the memory to a few MB per chunk.
    progress
        Called with the number of drops finished after each chunk.
    engine
        The implementation that runs: default the compiled one (:func:`.compiled.engine`),
        :func:`.compiled.plain_python` for the uncompiled definition.
    """
    base = OpeningInputs() if base is None else base
    x = checked_samples(samples, names, base)
    names = list(names)
    out = np.empty((2, len(x)))
    engine = compiled.engine() if engine is None else engine
    step = max(int(chunk_size), 1)
    for start in range(0, len(x), step):
        stop = min(start + step, len(x))
        rows = np.empty((stop - start, len(INPUT_ORDER)))  # every input, in the specs' order
        for k, name in enumerate(INPUT_ORDER):
            rows[:, k] = x[start:stop, names.index(name)] if name in names else getattr(base, name)
        engine.batch_peaks(
            rows,
            float(glide_duration_s),
            STEPS_INITIAL_INFLATION,
            STEPS_FILLING,
            MIN_STEPS_GLIDE,
            GLIDE_RATE_STEP_PRODUCT,
            MAX_STEPS_GLIDE,
            PEAK_ERROR_SHARE * CONTRACT_TIME_S,
            PEAK_ERROR_SHARE * CONTRACT_FORCE_REL,
            MAX_STEPS_STAGE,
            chunk := np.empty((2, stop - start)),
        )
        out[:, start:stop] = chunk
        if progress is not None:
            progress(stop - start)
    return BatchPeaks(peak_force_n=out[0].copy(), peak_time_s=out[1].copy())
