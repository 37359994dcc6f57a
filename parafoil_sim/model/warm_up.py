"""Load (or, once after an install, compile) the engines before a process needs them.

Above the engines: it imports the solver, the stepper and the batch and runs each once on a
short drop, with the argument types they use, so that the machine code is loaded from the
cache (or compiled and cached) now. ``make venv`` runs :func:`warm_up` once per install; the
node runs it before it spins, so that its first deploy and tick do not stall.
"""

import time
from typing import Optional

import numpy as np

from . import compiled, fleet
from .batch import drop_outputs, PAPER_STUDY_INPUTS, peak_forces
from .compiled import Engine
from .guided import BrakeSchedule, GuidedInputs, WindProfile
from .guided_solver import solve_guided
from .guided_stepper import GuidedStepper
from .parameters import OpeningInputs
from .rigid_stepper import RigidBodyStepper
from .solver import simulate_drop
from .solver_outputs import solver_outputs
from .stepper import GLIDE_STEP_S, OpeningStepper


def warm_up_batch(engine: Optional[Engine] = None) -> None:
    """Load (or compile) the batch alone: one validation-case drop with a 0.1 s glide."""
    inputs = OpeningInputs()
    row = [[getattr(inputs, name) for name in PAPER_STUDY_INPUTS]]
    peak_forces(np.array(row, dtype=float), glide_duration_s=0.1, engine=engine)


def warm_up(engine: Optional[Engine] = None) -> float:
    """Load (or compile and cache) every engine: one short drop through each; seconds taken.

    ``engine``: the implementation to warm up (default the compiled one).
    """
    start = time.perf_counter()
    inputs = OpeningInputs()
    simulate_drop(inputs, glide_duration_s=0.1, engine=engine)
    stepper = OpeningStepper(inputs, engine=engine)
    stepper.advance_to(0.01)
    stepper.aero_forces_n()
    warm_up_batch(engine)
    row = [[getattr(inputs, name) for name in PAPER_STUDY_INPUTS]]
    drop_outputs(np.array(row, dtype=float), glide_duration_s=0.1, engine=engine)  # every output
    warm_up_guided(engine)
    warm_up_snatch(engine)
    warm_up_reefed(engine)
    warm_up_rigid_body(engine)
    warm_up_noise(engine)
    return time.perf_counter() - start


def warm_up_snatch(engine: Optional[Engine] = None) -> None:
    """Load (or compile) the snatch's functions: a snatched drop's outputs, one tension.

    A drop without a snatch never calls them, so a process that warmed up on one (the node's
    prediction worker) would load them within its first snatched deploy's budget otherwise.
    """
    inputs = OpeningInputs(parafoil_mass_kg=10.0, snatch_speed_mps=8.0)
    solver_outputs(simulate_drop(inputs, glide_duration_s=0.1, engine=engine), 0.1)
    OpeningStepper(inputs, engine=engine).snatch_tension_n()


def warm_up_reefed(engine: Optional[Engine] = None) -> None:
    """Load (or compile) the reefed stage's functions: a short reefed drop's outputs.

    A drop without a reefed stage never calls the disreef's functions from the solver, so a
    process that warmed up on one (the node's prediction worker) would load them within its
    first reefed deploy's budget otherwise.
    """
    inputs = OpeningInputs(reefing_drag_area_ratio=0.1, reefing_duration_s=0.05)
    solver_outputs(simulate_drop(inputs, glide_duration_s=0.1, engine=engine), 0.1)


def warm_up_guided(engine: Optional[Engine] = None) -> None:
    """Load (or compile) the guided engines: a short steered flight through a wind profile.

    The node's stepper compiles on its first tick otherwise: seconds in which the drop's
    opening would pass unpublished.
    """
    inputs = OpeningInputs()
    where = GuidedInputs(wind_profile=WindProfile((0.0, 600.0), (1.0, 2.0), (0.0, 1.0)))
    stepper = GuidedStepper(inputs, where, engine=engine)
    stepper.set_command(0.2, 0.4)
    stepper.advance_to(inputs.t_f2_s + 0.1)
    stepper.sample()
    solve_guided(inputs, where, BrakeSchedule((0.0,), (0.2,), (0.4,)), 0.1, engine=engine)


def warm_up_rigid_body(engine: Optional[Engine] = None) -> None:
    """Load (or compile) the rigid-body descent: a short steered flight through a wind profile.

    A point-mass drop never calls its functions; the first rigid-body flight of a fresh install
    compiled them for some 20 s otherwise.
    """
    inputs = OpeningInputs()
    where = GuidedInputs(wind_profile=WindProfile((0.0, 600.0), (1.0, 2.0), (0.0, 1.0)))
    stepper = RigidBodyStepper(inputs, where, engine=engine)
    stepper.set_command(0.2, 0.4)
    stepper.advance_to(inputs.t_f2_s + 0.1)
    stepper.kinematics.at(stepper.sample())


def warm_up_noise(engine: Optional[Engine] = None) -> None:
    """Load (or compile) the sensor noise's generator (:mod:`.philox_normals`): one stream."""
    engine = compiled.engine() if engine is None else engine
    keys, rows = np.zeros((1, 2), dtype=np.uint64), np.zeros(1, dtype=np.int64)
    engine.philox_normals(keys, rows, np.zeros(4, dtype=np.uint64), np.empty((1, 1)))


def warm_up_fleet(engine: Optional[Engine] = None) -> float:
    """Load (or compile) the lockstep loop's kernels (:mod:`.fleet`); seconds taken.

    One glide tick of each plant. Only the study tools' lockstep loop calls them (not the
    node: :func:`warm_up` leaves them out), so ``make venv`` warms them up apart.
    """
    start = time.perf_counter()
    engine = compiled.engine() if engine is None else engine
    inputs = OpeningInputs()
    where = GuidedInputs(wind_profile=WindProfile((0.0, 600.0), (1.0, 2.0), (0.0, 1.0)))
    point_mass = GuidedStepper(inputs, where, engine=engine)
    rigid = RigidBodyStepper(inputs, where, engine=engine)
    for plant, c, kernel in (
        (point_mass, point_mass.kinematics.constants, engine.point_mass_ticks),
        (rigid, rigid.constants, engine.rigid_ticks),
    ):
        plant.advance_to(inputs.t_f2_s + 0.1)
        out = np.empty((1, fleet.TRUTH_COLUMNS))
        kernel(
            np.zeros(1, dtype=np.int64), np.array([plant.time_s]),
            np.array([plant.state], dtype=float), np.zeros(1, dtype=bool),
            np.array([plant.time_s + 0.1]), GLIDE_STEP_S, engine.sequence([c]),
            engine.sequence([plant.guided_constants]), np.zeros(1), np.zeros(1), np.ones((1, 3)),
            out,
        )  # fmt: skip
    return time.perf_counter() - start
