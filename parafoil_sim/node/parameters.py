"""The parameters of ``opening_node``: the model inputs plus the node's own settings.

One list for each: the model inputs come from :data:`parafoil_sim.model.parameters.INPUT_SPECS`
and the node's numeric settings are
:data:`parafoil_sim.node.drop_session.SETTING_SPECS` (the same :class:`InputSpec` type, so
they are checked the same way). :func:`declarations` turns both into ROS parameters.

Every route that sets a parameter (``-p``, a params file, ``set_parameters``,
``set_parameters_atomically``) is checked by :func:`refusal`, with the model's message
(``deploy_speed_mps = 301 m/s is outside (0, 300] m/s``), and an integer given for a
floating-point parameter is taken as that float (:func:`as_doubles`).

The descriptors carry the bound as text (``additional_constraints`` and the description),
not as a ``FloatingPointRange``: rclpy (7.1 Jazzy, 9.1 Kilted) checks a range in
``_apply_descriptor`` before any ``on_set`` callback, so a value outside it would be refused
with rclpy's ``out of range Min: ... Max: ...`` instead of the model's message, and a
pre-set callback can only change the list, not refuse it. A closed ROS range could not say
``(0, 300]`` anyway. docs/node.md ("Parameters") explains the choice.
"""

from typing import Any, Iterable, NamedTuple, Optional

from rcl_interfaces.msg import IntegerRange, ParameterDescriptor, ParameterType
from rclpy.parameter import Parameter

from parafoil_sim.model.parameters import INPUT_SPECS, InputError, InputSpec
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
NUMERIC_BY_NAME: dict[str, InputSpec] = {spec.name: spec for spec in NUMERIC_SPECS}


class Declaration(NamedTuple):
    """One parameter to declare: name, default value and descriptor."""

    name: str
    default: Any
    descriptor: ParameterDescriptor


def numeric_descriptor(spec: InputSpec) -> ParameterDescriptor:
    """Return the descriptor of one floating-point parameter: description, unit and bound."""
    return ParameterDescriptor(
        name=spec.name,
        type=ParameterType.PARAMETER_DOUBLE,
        description=f'{spec.description}, {spec.unit_label}',
        additional_constraints=f'allowed {spec.with_unit(spec.bound_text())}; NaN and inf refused',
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
                description=f'odometry frame (ENU: x east, y north, z altitude); child frame '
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


def as_doubles(parameters: Iterable[Parameter]) -> list[Parameter]:
    """Return ``parameters`` with each integer value of a floating-point parameter as a float.

    ``-p load_mass_kg:=250`` and a service call with an integer both mean 250.0. A bool is
    not an integer here (its type is BOOL), so ``true`` stays a wrong type.
    """
    result = []
    for parameter in parameters:
        if parameter.name in NUMERIC_BY_NAME and parameter.type_ == Parameter.Type.INTEGER:
            parameter = Parameter(parameter.name, Parameter.Type.DOUBLE, float(parameter.value))
        result.append(parameter)
    return result


def refusal(parameters: Iterable[Parameter]) -> Optional[str]:
    """Return why ``parameters`` may not be set (the model's words), or None if they may.

    Each value is checked on its own against its bound, as the model checks it; a deploy
    checks the inputs together again (:meth:`DropSettings.from_values`).
    """
    for parameter in parameters:
        spec = NUMERIC_BY_NAME.get(parameter.name)
        value = parameter.value
        if spec is not None:
            if parameter.type_ != Parameter.Type.DOUBLE:
                return f'{spec.name} = {value!r} is not a number'
            try:
                spec.check(value)
            except InputError as error:
                return str(error)
        elif parameter.name == 'frame_id' and not (isinstance(value, str) and value.strip()):
            return f'frame_id = {value!r} must be a non-empty string'
    return None
