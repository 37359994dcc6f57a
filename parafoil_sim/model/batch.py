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
contract is run again with the step that brings it within (:func:`.kernels.drop_outputs`). For
n < 1 the initial stage is graded, t = t_f1 s^(1/n) on a uniform grid in s, which makes the
(t/t_f1)^n law, singular at t = 0, linear in s. On the Table 4 box 2 % of the drops are
refined; a 6.3 s initial inflation (2000 m^2, 2000 kg) gets the steps its peak needs. The tests
check the result against the adaptive single-drop solver and the oracle over the input box.

The loop is :func:`.kernels.batch_outputs` over the one definition of the equations
(:mod:`.dynamics`), compiled by numba with the drops shared among the cores; the peak alone
runs on ``batch_peaks``, the same loop compiled with nothing else followed.
"""

from dataclasses import dataclass
import math
from typing import Callable, Iterator, Optional, Sequence

import numpy as np

from . import compiled
from .atmosphere import density_at_kgpm3, G0_MPS2
from .outputs import (
    GLIDE_BAND_DEG,
    GLIDE_OUTPUTS,
    LINE_OUTPUTS,
    OUTPUT_NAMES,
    OUTPUTS_BY_NAME,
)
from .parameters import (
    check_apparent_mass,
    check_ground_below_deploy,
    check_reefing,
    check_snatch_mass,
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
#: run again with more steps (kernels.drop_outputs), so the step near the peak follows the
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
    wing loading of every row (columns, else ``base``) within its bounds, and no ground above
    its deploy altitude.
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
    check_ground_below_deploy(
        column.get('ground_altitude_m', base.ground_altitude_m),
        column.get('deploy_altitude_m', base.deploy_altitude_m),
    )
    check_snatch_mass(
        column.get('snatch_speed_mps', base.snatch_speed_mps),
        column.get('parafoil_mass_kg', base.parafoil_mass_kg),
    )
    check_apparent_mass(column.get('apparent_mass', base.apparent_mass))
    check_reefing(
        *(
            column.get(name, getattr(base, name))
            for name in (
                'reefing_drag_area_ratio',
                'reefing_duration_s',
                'drag_area_initial_ratio',
                'drag_area_spread_ratio',
            )
        )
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
    out = np.empty((2, len(x)))
    engine = compiled.engine() if engine is None else engine
    for start, stop in _chunks(len(x), chunk_size):
        out[:, start:stop] = _peaks(
            engine, _input_rows(x[start:stop], names, base), glide_duration_s
        )
        if progress is not None:
            progress(stop - start)
    return BatchPeaks(peak_force_n=out[0].copy(), peak_time_s=out[1].copy())


def _chunks(count: int, chunk_size: int) -> Iterator[tuple[int, int]]:
    """``(start, stop)`` of each chunk of ``chunk_size`` drops (at least 1) of ``count``."""
    step = max(int(chunk_size), 1)
    for start in range(0, count, step):
        yield start, min(start + step, count)


def _input_rows(x: np.ndarray, names: Sequence[str], base: OpeningInputs) -> np.ndarray:
    """Every input of the drops of ``x`` (columns ``names``), in the specs' order.

    An input that is no column of ``x`` takes ``base``'s value: one row per drop, read by
    :data:`.input_specs.COLUMN` in the kernels.
    """
    names = list(names)
    rows = np.empty((len(x), len(INPUT_ORDER)))
    for k, name in enumerate(INPUT_ORDER):
        rows[:, k] = x[:, names.index(name)] if name in names else getattr(base, name)
    return rows


#: The kernels' grid and refinement settings, in their argument order (after the glide
#: duration): base step counts, the glide's step rule, the peak's error shares, the cap.
_GRID_SETTINGS = (
    STEPS_INITIAL_INFLATION,
    STEPS_FILLING,
    MIN_STEPS_GLIDE,
    GLIDE_RATE_STEP_PRODUCT,
    MAX_STEPS_GLIDE,
    PEAK_ERROR_SHARE * CONTRACT_TIME_S,
    PEAK_ERROR_SHARE * CONTRACT_FORCE_REL,
    MAX_STEPS_STAGE,
)


def _peaks(engine, rows: np.ndarray, glide_duration_s: float) -> np.ndarray:
    """Peak force and time (2, n) of the drops of ``rows``: ``batch_peaks``.

    That is :func:`.kernels.batch_outputs` compiled to follow the peak alone
    (:data:`.kernels.SPECIALISED`); its other rows are not written.
    """
    out = np.empty((_KERNEL_ROWS, len(rows)))
    engine.batch_peaks(
        rows,
        float(glide_duration_s),
        *_GRID_SETTINGS,
        0.0,
        False,
        False,
        False,
        out,
    )
    return out[:2]


#: Rows of the kernels' output array (:func:`.kernels.batch_outputs`).
_KERNEL_ROWS = 15


#: The outputs that follow from the peak force and time and the inputs alone.
PEAK_OUTPUTS = (
    'peak_force_n',
    'peak_time_s',
    'peak_load_factor',
    'opening_shock_factor',
    'dynamic_pressure_at_line_stretch_pa',
)


@dataclass(frozen=True)
class BatchOutputs:
    """Every drop output (:data:`~.outputs.OUTPUT_SPECS`) of N drops: NaN where undefined."""

    values: np.ndarray  # (len(OUTPUT_NAMES), N), rows in the order of OUTPUT_NAMES
    #: (N,) True where the path angle is in the glide band at the end of the window, above
    #: the ground or not: a drop without a glide time and with this False needs a longer
    #: glide window, one with it True lands before its glide (False where not followed).
    settled_in_window: np.ndarray
    #: The outputs computed; the others' rows are NaN.
    computed: tuple[str, ...] = OUTPUT_NAMES

    def column(self, name: str) -> np.ndarray:
        """The N values of the output ``name``; NaN for a drop that lands before it."""
        if name not in self.computed:
            raise ValueError(f'{name} was not computed; computed: {", ".join(self.computed)}')
        return self.values[OUTPUT_NAMES.index(OUTPUTS_BY_NAME[name].name)]

    def undefined(self, name: str) -> np.ndarray:
        """True for the drops without a value of ``name``."""
        return np.isnan(self.column(name))


def drop_outputs(
    samples: np.ndarray,
    names: Sequence[str] = PAPER_STUDY_INPUTS,
    base: Optional[OpeningInputs] = None,
    glide_duration_s: float = DEFAULT_GLIDE_DURATION_S,
    chunk_size: int = DEFAULT_CHUNK_SIZE,
    progress: Optional[Callable[[int], None]] = None,
    engine: Optional[compiled.Engine] = None,
    outputs: Sequence[str] = OUTPUT_NAMES,
) -> BatchOutputs:
    """The outputs of every row of ``samples``, in one pass (arguments as :func:`peak_forces`).

    ``outputs``: those needed (default all). The riser force and the glide criterion cost
    extra work per step and are followed only when asked, as are the snatch's outputs
    (:data:`~.outputs.LINE_OUTPUTS`: the drop's first milliseconds flown again on the
    snatch's grid); the other outputs come with the peak. Outputs of the peak alone
    (:data:`PEAK_OUTPUTS`) are computed by the peak's own kernel (``batch_peaks``:
    :func:`.kernels.batch_outputs` compiled with every follower frozen off, faster on the
    study's design than the general loop asked for nothing else: ``bench/bench_outputs.py``),
    the others by :func:`.kernels.batch_outputs`. ``peak_force_n`` and ``peak_time_s`` equal
    those of :func:`peak_forces` to the bit (the same grids and refinement), whatever is
    asked.
    """
    for name in outputs:
        if name not in OUTPUTS_BY_NAME:
            raise ValueError(f'unknown output {name!r}; known: {", ".join(OUTPUT_NAMES)}')
    riser = 'peak_riser_force_n' in outputs
    glide = any(name in GLIDE_OUTPUTS for name in outputs)
    line = any(name in LINE_OUTPUTS for name in outputs)
    base = OpeningInputs() if base is None else base
    x = checked_samples(samples, names, base)
    raw = np.empty((_KERNEL_ROWS, len(x)))
    engine = compiled.engine() if engine is None else engine
    rows = _input_rows(x, names, base)
    peak_only = set(outputs) <= set(PEAK_OUTPUTS)
    if peak_only:
        raw[2:] = math.nan
    for start, stop in _chunks(len(x), chunk_size):
        if peak_only:
            raw[:2, start:stop] = _peaks(engine, rows[start:stop], glide_duration_s)
            if progress is not None:
                progress(stop - start)
            continue
        engine.batch_outputs(
            rows[start:stop],
            float(glide_duration_s),
            *_GRID_SETTINGS,
            math.radians(GLIDE_BAND_DEG),
            riser,
            glide,
            line,
            chunk := np.empty((_KERNEL_ROWS, stop - start)),
        )
        raw[:, start:stop] = chunk
        if progress is not None:
            progress(stop - start)
    column = {name: rows[:, k] for k, name in enumerate(INPUT_ORDER)}
    altitude = column['deploy_altitude_m']
    rho = np.array([density_at_kgpm3(h) for h in altitude])
    q_k = 0.5 * rho * column['deploy_speed_mps'] ** 2
    spread_m2 = column['drag_area_spread_ratio'] * column['canopy_area_m2']
    values = {
        'peak_force_n': raw[0],
        'peak_time_s': raw[1],
        'peak_load_factor': raw[0] / (column['load_mass_kg'] * G0_MPS2),
        'peak_riser_force_n': raw[2],
        'altitude_loss_opening_m': altitude - raw[3],
        'altitude_loss_to_glide_m': altitude - raw[5],
        'time_to_glide_s': raw[4],
        'opening_shock_factor': raw[0] / (q_k * spread_m2),
        'dynamic_pressure_at_line_stretch_pa': q_k,
        'peak_line_force_n': raw[7],
        'snatch_force_n': raw[8],
        'snatch_time_s': raw[9],
        'snatch_duration_s': raw[10],
        'reefed_peak_force_n': raw[11],
        'reefed_peak_time_s': raw[12],
        'disreef_peak_force_n': raw[13],
        'disreef_peak_time_s': raw[14],
    }
    computed = tuple(
        name
        for name in OUTPUT_NAMES
        if (riser or name != 'peak_riser_force_n')
        and (glide or name not in GLIDE_OUTPUTS)
        and (line or name not in LINE_OUTPUTS)
        and (not peak_only or name in PEAK_OUTPUTS)
    )
    return BatchOutputs(np.array([values[name] for name in OUTPUT_NAMES]), raw[6] == 1.0, computed)
