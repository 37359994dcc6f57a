"""The parameters of ``opening_node``: the model inputs plus the node's own settings.

One list for each: the model inputs come from :data:`parafoil_sim.model.parameters.INPUT_SPECS`
and the node's numeric settings are
:data:`parafoil_sim.node.drop_session.SETTING_SPECS` (the same :class:`InputSpec` type, so
they are checked the same way). :func:`descriptors` turns both into ROS parameter descriptors.

ROS floating point ranges are closed and need both ends. An open bound such as ``(0, 300]``
is declared as ``[0, 300]``: ROS refuses values outside it on a set, and the deploy refuses the
open endpoint itself (and NaN, which no ROS range refuses) through :meth:`InputSpec.check`.
A missing bound becomes plus or minus the largest float.
"""

import sys
from typing import Any, NamedTuple

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
)

from parafoil_sim.model.parameters import INPUT_SPECS, InputSpec
from parafoil_sim.model.telemetry import (
    NOISE_SEED_DEFAULT,
    NOISE_SEED_MAX,
    SENSOR_NOISE_DEFAULT,
    TELEMETRY_SPECS,
)
from parafoil_sim.node.drop_session import (
    CHILD_FRAME_ID,
    FRAME_ID_DEFAULT,
    PUBLISH_CLOCK_DEFAULT,
    SETTING_SPECS,
)

NUMERIC_SPECS: tuple[InputSpec, ...] = INPUT_SPECS + SETTING_SPECS + TELEMETRY_SPECS


class Declaration(NamedTuple):
    """One parameter to declare: name, default value and descriptor."""

    name: str
    default: Any
    descriptor: ParameterDescriptor


def float_range(spec: InputSpec) -> FloatingPointRange:
    """Return the closed ROS range that contains the (possibly open) bound of ``spec``."""
    lower = -sys.float_info.max if spec.lower is None else float(spec.lower)
    upper = sys.float_info.max if spec.upper is None else float(spec.upper)
    return FloatingPointRange(from_value=lower, to_value=upper, step=0.0)


def numeric_descriptor(spec: InputSpec) -> ParameterDescriptor:
    """Return the descriptor of one floating point parameter: unit, bound and range."""
    return ParameterDescriptor(
        name=spec.name,
        type=ParameterType.PARAMETER_DOUBLE,
        description=f'{spec.description}, {spec.unit}',
        additional_constraints=f'allowed {spec.bound_text()} {spec.unit}; NaN is refused',
        floating_point_range=[float_range(spec)],
    )


def declarations() -> list[Declaration]:
    """Return every parameter of the node in declaration order (model inputs first)."""
    result = [Declaration(s.name, float(s.default), numeric_descriptor(s)) for s in NUMERIC_SPECS]
    result.append(
        Declaration(
            'publish_clock',
            PUBLISH_CLOCK_DEFAULT,
            ParameterDescriptor(
                name='publish_clock',
                type=ParameterType.PARAMETER_BOOL,
                description='publish /clock from the simulation clock while a drop runs',
            ),
        )
    )
    result.append(
        Declaration(
            'frame_id',
            FRAME_ID_DEFAULT,
            ParameterDescriptor(
                name='frame_id',
                type=ParameterType.PARAMETER_STRING,
                description=f'odometry frame (x downrange, z altitude); child frame '
                f'{CHILD_FRAME_ID!r}',
            ),
        )
    )
    result.append(
        Declaration(
            'sensor_noise',
            SENSOR_NOISE_DEFAULT,
            ParameterDescriptor(
                name='sensor_noise',
                type=ParameterType.PARAMETER_BOOL,
                description='add white Gaussian noise to imu, static_pressure and fix',
            ),
        )
    )
    result.append(
        Declaration(
            'noise_seed',
            NOISE_SEED_DEFAULT,
            ParameterDescriptor(
                name='noise_seed',
                type=ParameterType.PARAMETER_INTEGER,
                description='seed of the sensor noise: the same seed and ticks, the same noise',
                integer_range=[IntegerRange(from_value=0, to_value=NOISE_SEED_MAX, step=1)],
            ),
        )
    )
    return result
