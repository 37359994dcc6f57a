"""The lowest deploy altitude at which a drop is open and gliding before the ground.

For each cell of a grid (deploy speed, path angle, load mass; every other input held), the
lowest deploy altitude above the ground at which the drop is fully open and has reached its
steady glide (the glide criterion of docs/outputs.md) above the ground: the altitude at which
``time_to_glide_s`` becomes defined. Found on the batch (:func:`.batch.drop_outputs`) for
every cell at once: a ladder of altitudes 25, 50, 100, ... m up to the input's bound brackets
each cell (the first altitude that reaches the glide, and the one below it that does not),
then bisection halves every bracket until it is at most :data:`TOLERANCE_M` wide. The result
is the top of the bracket, an altitude at which the drop was seen to reach its glide: at
most TOLERANCE_M above the true one, never below. A cell with no altitude on the ladder that
reaches the glide has none (None): its path angle does not settle within the glide window.

The search assumes that reaching the glide does not come and go with the altitude: above the
lowest altitude, the altitude lost to the glide changes only through the air density, a few
per cent per kilometre. Pure: numpy and the model, no command-line or plotting code.

With ``descent_model = rigid_body`` the glide after full opening is the rigid body's
(:func:`rigid_glide_reached`): the same criterion on the path angle of its centre of mass
through the air, about the steady glide angle of its trim (:func:`.model.rigid_trim.rigid_trim`),
each drop flown on its plant (the batch flies the point mass only).
"""

from dataclasses import asdict, dataclass
import itertools
import math
import time
from typing import Callable, Optional, Sequence

import numpy as np

from ..model.batch import drop_outputs
from ..model.input_specs import check_descent_model, DESCENT_MODEL_DEFAULT
from ..model.outputs import GLIDE_BAND_DEG
from ..model.parameters import DEFAULT_GLIDE_DURATION_S, OpeningInputs, SPECS_BY_NAME
from ..model.rigid_body import AIR_VELOCITY, climb_rate_mps, load_altitude_m
from ..model.rigid_stepper import RigidBodyStepper, start_state
from ..model.rigid_trim import rigid_trim
from ..model.stepper import drop_end_s

#: Width to which each altitude bracket is bisected, m.
TOLERANCE_M = 0.5
#: First rung of the bracketing ladder, m; each next one doubles, up to the input's bound.
FIRST_ALTITUDE_M = 25.0
#: The batch's columns: the grid's three inputs and the altitude searched.
COLUMNS = ('load_mass_kg', 'deploy_speed_mps', 'deploy_angle_deg', 'deploy_altitude_m')


@dataclass(frozen=True)
class EnvelopeCell:
    """One cell of the envelope; ``min_altitude_m`` None where no altitude reaches the glide."""

    deploy_speed_mps: float
    deploy_angle_deg: float
    load_mass_kg: float
    min_altitude_m: Optional[float]

    def as_dict(self) -> dict:
        """The cell as ``envelope.json`` writes it."""
        return asdict(self)


@dataclass(frozen=True)
class Envelope:
    """The envelope over a grid, and what it was computed with."""

    speeds_mps: tuple[float, ...]
    angles_deg: tuple[float, ...]
    masses_kg: tuple[float, ...]
    cells: tuple[EnvelopeCell, ...]  # masses outermost, then speeds, then angles
    base: OpeningInputs
    margin_m: float
    glide_duration_s: float
    evaluations: int
    seconds: float
    descent_model: str = DESCENT_MODEL_DEFAULT

    def altitude_grid(self, mass_kg: float) -> np.ndarray:
        """Minimum altitudes of one load mass as (angles, speeds), NaN where there is none."""
        grid = np.full((len(self.angles_deg), len(self.speeds_mps)), np.nan)
        for cell in self.cells:
            if cell.load_mass_kg == mass_kg and cell.min_altitude_m is not None:
                i = self.angles_deg.index(cell.deploy_angle_deg)
                j = self.speeds_mps.index(cell.deploy_speed_mps)
                grid[i, j] = cell.min_altitude_m
        return grid


def altitude_ladder_m(ground_altitude_m: float = 0.0) -> tuple[float, ...]:
    """The bracketing altitudes above the ground: 25 m doubling up to the top.

    The top is the deploy altitude's upper bound less the ground's elevation.
    """
    top = SPECS_BY_NAME['deploy_altitude_m'].upper - ground_altitude_m
    rungs = []
    altitude = FIRST_ALTITUDE_M
    while altitude < top:
        rungs.append(altitude)
        altitude *= 2.0
    return (*rungs, top)


def glide_reached(
    rows: np.ndarray,
    altitudes_m: np.ndarray,
    base: OpeningInputs,
    glide_duration_s: float,
    descent_model: str = DESCENT_MODEL_DEFAULT,
) -> np.ndarray:
    """True for each drop (row: mass, speed, angle) that reaches its glide above the ground.

    ``altitudes_m`` are above the ground (``base.ground_altitude_m``); the point mass's on the
    batch, the rigid body's drop by drop (:func:`rigid_glide_reached`).
    """
    if check_descent_model(descent_model) == 'rigid_body':
        glide_rad = rigid_trim(base).path_angle_rad  # the same for every cell (its docstring)
        return np.array(
            [
                rigid_glide_reached(
                    base.replace(
                        load_mass_kg=float(mass),
                        deploy_speed_mps=float(speed),
                        deploy_angle_deg=float(angle),
                        deploy_altitude_m=base.ground_altitude_m + float(altitude),
                    ),
                    glide_rad,
                    glide_duration_s,
                )
                for (mass, speed, angle), altitude in zip(rows, altitudes_m, strict=True)
            ],
            dtype=bool,
        )
    x = np.column_stack([rows, base.ground_altitude_m + altitudes_m])
    outputs = drop_outputs(
        x,
        names=COLUMNS,
        base=base,
        glide_duration_s=glide_duration_s,
        outputs=('time_to_glide_s',),
    )
    return ~outputs.undefined('time_to_glide_s')


def rigid_glide_reached(inputs: OpeningInputs, glide_rad: float, glide_duration_s: float) -> bool:
    """True if the rigid body of ``inputs`` reaches its glide above the ground.

    The opening on the plant (:class:`.rigid_stepper.RigidBodyStepper`) to the flown t_f2 (a
    drop that lands first does not reach it); from there the body with the ground taken away
    (the criterion is of the flight, as the point mass's: docs/outputs.md), in its steps, to
    the end of the window. t_g is the first step after the last one whose path angle (of O's
    velocity through the air) lies more than GLIDE_BAND_DEG from ``glide_rad``; reached if
    there is one and the load is above the ground there.
    """
    plant = RigidBodyStepper(inputs)
    if math.isinf(plant.t_f2_s):  # a reefed drop: its t_f2 is known at disreef
        plant.advance_to(plant.opening.kinematics.constants.t_r1_s)
    sample = plant.advance_to(plant.t_f2_s)
    if sample.landed:
        return False
    constants = plant.constants._replace(ground_altitude_m=-math.inf)
    band = math.radians(GLIDE_BAND_DEG)
    t, y, end_s = plant.t_f2_s, start_state(sample), drop_end_s(plant, glide_duration_s)
    step_s = plant.glide_step_s
    load_at_glide_m = None  # W's altitude at t_g, None while the path angle is out of band
    while t < end_s:
        t, y, _, _ = plant.engine.rigid_advance(
            t, y, False, min(t + step_s, end_s), step_s, constants, plant.guided_constants,
            0.0, 0.0,
        )  # fmt: skip
        speed = float(np.linalg.norm(y[AIR_VELOCITY]))
        path = math.asin(min(max(-climb_rate_mps(y) / speed, -1.0), 1.0))
        if abs(path - glide_rad) > band:
            load_at_glide_m = None
        elif load_at_glide_m is None:
            load_at_glide_m = load_altitude_m(y, constants)
    return load_at_glide_m is not None and load_at_glide_m > inputs.ground_altitude_m


def find_envelope(
    speeds_mps: Sequence[float],
    angles_deg: Sequence[float],
    masses_kg: Sequence[float],
    base: OpeningInputs,
    margin_m: float = 0.0,
    glide_duration_s: float = DEFAULT_GLIDE_DURATION_S,
    progress: Optional[Callable[[int], None]] = None,
    descent_model: str = DESCENT_MODEL_DEFAULT,
) -> Envelope:
    """The lowest deploy altitude of every cell, plus ``margin_m``.

    The cells' inputs are checked first (:class:`.InputError` names the input and the cell).
    ``progress`` is called with the number of drops of each batch run; ``descent_model`` is
    the glide's (:func:`glide_reached`).
    """
    check_descent_model(descent_model)
    started = time.perf_counter()
    grid = list(itertools.product(masses_kg, speeds_mps, angles_deg))
    for mass, speed, angle in grid:  # every cell a valid drop (bounds, wing loading)
        base.replace(load_mass_kg=mass, deploy_speed_mps=speed, deploy_angle_deg=angle)
    rows = np.array(grid, dtype=float).reshape(len(grid), 3)
    low = np.zeros(len(rows))  # an altitude that does not reach the glide (0: the ground)
    high = np.full(len(rows), np.nan)  # the lowest seen that does
    evaluations = 0

    def run(index, altitudes):
        nonlocal evaluations
        reached = glide_reached(rows[index], altitudes, base, glide_duration_s, descent_model)
        evaluations += len(index)
        if progress is not None:
            progress(len(index))
        return reached

    for altitude in altitude_ladder_m(base.ground_altitude_m):
        open_cells = np.flatnonzero(np.isnan(high))
        if open_cells.size == 0:
            break
        reached = run(open_cells, np.full(open_cells.size, altitude))
        high[open_cells[reached]] = altitude
        low[open_cells[~reached]] = altitude
    while True:
        bracketed = np.flatnonzero(~np.isnan(high) & (high - low > TOLERANCE_M))
        if bracketed.size == 0:
            break
        middle = 0.5 * (low[bracketed] + high[bracketed])
        reached = run(bracketed, middle)
        high[bracketed[reached]] = middle[reached]
        low[bracketed[~reached]] = middle[~reached]
    cells = tuple(
        EnvelopeCell(
            deploy_speed_mps=float(speed),
            deploy_angle_deg=float(angle),
            load_mass_kg=float(mass),
            min_altitude_m=None if np.isnan(h) else float(h) + float(margin_m),
        )
        for (mass, speed, angle), h in zip(grid, high, strict=True)
    )
    return Envelope(
        speeds_mps=tuple(float(v) for v in speeds_mps),
        angles_deg=tuple(float(v) for v in angles_deg),
        masses_kg=tuple(float(v) for v in masses_kg),
        cells=cells,
        base=base,
        margin_m=float(margin_m),
        glide_duration_s=float(glide_duration_s),
        evaluations=evaluations,
        seconds=time.perf_counter() - started,
        descent_model=descent_model,
    )
