"""The plant of a flight: what the one flight loop steps, whatever the descent model.

The node's drop (:class:`parafoil_sim.node.drop_session.DropSession`) and the offline
closed loop (:func:`parafoil_sim.guidance.flight.fly_guided`) both fly a
:class:`parafoil_sim.flight_loop.Flight`, which steps a :class:`Plant` made by
:func:`make_plant`. The plant is the point mass of the guided descent
(:class:`.guided_stepper.GuidedStepper`) or, with ``descent_model = 'rigid_body'``, the rigid
body (:class:`.rigid_stepper.RigidBodyStepper`): the same interface, one branch each.
"""

from typing import Protocol

from .guided import GuidedInputs, GuidedSample
from .guided_stepper import GuidedStepper
from .input_specs import check_descent_model, DESCENT_MODEL_DEFAULT
from .kinematics import KinematicsSource
from .parameters import OpeningInputs
from .rigid_stepper import RigidBodyStepper
from .stepper import GLIDE_STEP_S


class Plant(Protocol):
    """A drop stepped in simulated time under a held brake command.

    ``advance_to`` moves the state to a later time (exactly, or to touchdown), holding
    :attr:`command` (acting from full opening); ``kinematics`` gives the truth the sensors
    read at any of its samples.
    """

    inputs: OpeningInputs
    command: tuple[float, float]
    kinematics: KinematicsSource

    @property
    def time_s(self) -> float:
        """Simulated time of the current state, s."""
        ...

    @property
    def landed(self) -> bool:
        """True once the load reached the ground."""
        ...

    @property
    def t_f2_s(self) -> float:
        """End of filling as flown, s: a reefed drop's is infinite until disreef t_r1."""
        ...

    def set_command(self, left: float, right: float) -> None:
        """Hold the brake command ``(left, right)``, each in [0, 1], from the current time."""
        ...

    def advance_to(self, t_s: float) -> GuidedSample:
        """Advance to simulated time ``t_s`` (or touchdown) and return the state there."""
        ...

    def sample(self) -> GuidedSample:
        """The current state."""
        ...


def make_plant(
    inputs: OpeningInputs,
    guided: GuidedInputs,
    opening_step_s: float,
    descent_model: str = DESCENT_MODEL_DEFAULT,
) -> Plant:
    """The plant of one drop: steps of ``opening_step_s`` through the opening, then the glide's.

    The glide step is the stepper's (:data:`.stepper.GLIDE_STEP_S`); ``descent_model`` one of
    :data:`.input_specs.DESCENT_MODELS`. The rigid body starts at the flown t_f2 (a reefed
    drop's from its disreef on, :attr:`Plant.t_f2_s`).
    """
    if check_descent_model(descent_model) == 'rigid_body':
        return RigidBodyStepper(inputs, guided, step_s=opening_step_s, glide_step_s=GLIDE_STEP_S)
    return GuidedStepper(inputs, guided, step_s=opening_step_s, glide_step_s=GLIDE_STEP_S)
