"""The opening model: pure Python on numpy, compiled by numba, no ROS.

- :mod:`.input_specs`: the inputs, their defaults, bounds, units and columns (one list for all).
- :mod:`.parameters`: :class:`OpeningInputs`, one drop's inputs as a typed value, from that list.
- :mod:`.atmosphere`: the 1976 Standard Atmosphere.
- :mod:`.dynamics`: the one definition: constants, inflation law, equations, Eq. 2, ground.
- :mod:`.guided`: the guided descent on the same law: brakes, bank, wind profile.
- :mod:`.kernels`: the engines' loops around it (RK4, Dormand-Prince, peak searches).
- :mod:`.compiled`: both compiled by numba (cached), or as plain Python: the ``engine`` to pass.
- :mod:`.solver`: one drop, adaptive, stage by stage, peak resolved.
- :mod:`.stepper`: fixed-step stepper of the opening in the vertical plane; the steppers'
  steps, the switch to the glide's and the phase of each stage.
- :mod:`.guided_stepper`, :mod:`.guided_solver`: the guided flight stepped (the real-time
  node's engine) and solved accurately.
- :mod:`.kinematics`: the truth of a state the sensors read (:mod:`parafoil_sim.sensors`).
- :mod:`.plant`: the plant the one flight loop steps (:mod:`parafoil_sim.flight_loop`).
- :mod:`.geodesy`: the local tangent plane on WGS 84, the package's only Earth radii.
- :mod:`.batch`: many drops at once, in parallel, for the Sobol study.
- :mod:`.philox_normals`: numpy's Philox standard normals of many streams, compiled (the
  sensor noise's numbers, :mod:`parafoil_sim.sensors.noise`).
- :mod:`.warm_up`: loads every engine once, before a process needs them.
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
