"""The opening model: pure Python on numpy and scipy, no ROS.

- :mod:`.parameters`: the inputs, their defaults, bounds and units (one list for all).
- :mod:`.atmosphere`: the 1976 Standard Atmosphere.
- :mod:`.dynamics`: inflation law, equations of motion, opening force.
- :mod:`.solver`: one drop with ``solve_ivp``, stage by stage, peak resolved.
- :mod:`.stepper`: fixed-step stepper for the real-time node.
- :mod:`.batch`: many drops at once, vectorised, for the Sobol study.
"""

from .parameters import INPUT_SPECS, InputError, InputSpec, OpeningInputs, SPECS_BY_NAME
from .solver import DropResult, simulate_drop, SolverError

__all__ = [
    'INPUT_SPECS',
    'SPECS_BY_NAME',
    'DropResult',
    'InputError',
    'InputSpec',
    'OpeningInputs',
    'SolverError',
    'simulate_drop',
]
