"""The parameters of ``opening_node``: the model inputs plus the node's own settings.

One list for each: the model inputs come from :data:`parafoil_sim.model.parameters.INPUT_SPECS`
and the node's numeric settings are
:data:`parafoil_sim.node.drop_settings.SETTING_SPECS` (the same :class:`InputSpec` type, so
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

Two kinds beside the numbers: the wind profile (three double arrays, empty by default; each
is checked on its own when set, the three together by the model's :class:`WindProfile` at
start and at deploy) and the landing target (two doubles, NaN by default: no target).
"""

from typing import Any, Iterable, Mapping, Optional

from rcl_interfaces.msg import IntegerRange, ParameterDescriptor, ParameterType
from rclpy.parameter import Parameter

from parafoil_sim.model.input_specs import (
    check_descent_model,
    DESCENT_MODEL_DEFAULT,
    DESCENT_MODELS,
)
from parafoil_sim.model.parameters import INPUT_SPECS, InputError, InputSpec
from parafoil_sim.node.drop_settings import (
    CHILD_FRAME_ID,
    DESCENT_MODEL,
    FRAME_ID_DEFAULT,
    PUBLISH_CLOCK_DEFAULT,
    SETTING_SPECS,
    WIND_PROFILE_NAMES,
    wind_profile_of,
)
from parafoil_sim.ros_parameters import Declaration
from parafoil_sim.sensors.settings import (
    check_target_value,
    NOISE_SEED_DEFAULT,
    NOISE_SEED_MAX,
    SENSOR_NOISE_DEFAULT,
    TARGET_SPECS,
    TARGET_SPECS_BY_NAME,
    TELEMETRY_SPECS,
)

NUMERIC_SPECS: tuple[InputSpec, ...] = INPUT_SPECS + SETTING_SPECS + TELEMETRY_SPECS
#: How long a starting node watches the graph for a live node of its own name, s (read only:
#: it acts once, at start). Absence can only be concluded after a wait: discovery showed the
#: first node in 0.3 to over 2.5 s on this shared machine (2.5 s missed it once in 3 runs of
#: the test), so the default is 5 s; 0 skips the watch, for a launch file (or a test suite)
#: that gives every node its own namespace.
TWIN_WATCH_SPEC = InputSpec(
    'twin_watch_s', 5.0, 0.0, 60.0, 's', 'time a starting node watches the graph for its twin'
)
#: The node's settings read once, at start (declared read only); not drop parameters.
START_SPECS: tuple[InputSpec, ...] = (TWIN_WATCH_SPEC,)
NUMERIC_BY_NAME: dict[str, InputSpec] = {spec.name: spec for spec in NUMERIC_SPECS}
START_BY_NAME: dict[str, InputSpec] = {spec.name: spec for spec in START_SPECS}
#: What each wind-profile array holds: description and unit.
WIND_PROFILE_DESCRIPTIONS = {
    'wind_profile_altitudes_m': ('altitudes of the wind profile rows, strictly increasing', 'm'),
    'wind_profile_east_mps': ('wind towards east at each row', 'm/s'),
    'wind_profile_north_mps': ('wind towards north at each row', 'm/s'),
}


def numeric_descriptor(spec: InputSpec, read_only: bool = False) -> ParameterDescriptor:
    """Return the descriptor of one floating-point parameter: description, unit and bound."""
    return ParameterDescriptor(
        name=spec.name,
        type=ParameterType.PARAMETER_DOUBLE,
        description=f'{spec.description}, {spec.unit_label}',
        additional_constraints=f'allowed {spec.with_unit(spec.bound_text())}; NaN and inf refused',
        read_only=read_only,
    )


def numeric_declaration(spec: InputSpec, read_only: bool = False) -> Declaration:
    """The declaration of one floating-point parameter of an :class:`InputSpec`."""
    return Declaration(spec.name, float(spec.default), numeric_descriptor(spec, read_only))


def declarations() -> list[Declaration]:
    """Return every parameter of the node in declaration order (model inputs first)."""
    result = [numeric_declaration(s) for s in NUMERIC_SPECS]
    result += [numeric_declaration(s, read_only=True) for s in START_SPECS]
    for name in WIND_PROFILE_NAMES:
        description, unit = WIND_PROFILE_DESCRIPTIONS[name]
        result.append(
            Declaration(
                name,
                [],
                ParameterDescriptor(
                    name=name,
                    type=ParameterType.PARAMETER_DOUBLE_ARRAY,
                    description=f'{description}, {unit}; empty (default): the constant wind',
                    additional_constraints='the three wind_profile_* arrays of one length,'
                    ' altitudes strictly increasing, finite values; linear between rows,'
                    ' constant beyond the first and the last',
                ),
            )
        )
    for spec in TARGET_SPECS:
        result.append(
            Declaration(
                spec.name,
                spec.default,
                ParameterDescriptor(
                    name=spec.name,
                    type=ParameterType.PARAMETER_DOUBLE,
                    description=f'{spec.description}, {spec.unit_label}',
                    additional_constraints=f'NaN (no target) or'
                    f' {spec.with_unit(spec.bound_text())}; both set or both NaN',
                ),
            )
        )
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
            DESCENT_MODEL,
            DESCENT_MODEL_DEFAULT,
            ParameterDescriptor(
                name=DESCENT_MODEL,
                type=ParameterType.PARAMETER_STRING,
                description='the descent after full opening: the point mass of the guided'
                ' descent or the six-degree-of-freedom rigid body (docs/rigid_body.md)',
                additional_constraints=f'one of {", ".join(DESCENT_MODELS)}',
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


#: Array types an empty list may arrive as (rclpy reads ``[]`` as a byte array).
EMPTY_ARRAY_KINDS = (
    Parameter.Type.BYTE_ARRAY,
    Parameter.Type.BOOL_ARRAY,
    Parameter.Type.INTEGER_ARRAY,
    Parameter.Type.STRING_ARRAY,
)


def as_doubles(parameters: Iterable[Parameter]) -> list[Parameter]:
    """Return ``parameters`` with each integer value of a floating-point parameter as a float.

    ``-p load_mass_kg:=250`` and a service call with an integer both mean 250.0. A bool is
    not an integer here (its type is BOOL), so ``true`` stays a wrong type.
    An integer array (or an empty list, which ROS reads as no value or as a byte array) for a
    wind-profile array is that double array.
    """
    result = []
    for parameter in parameters:
        name, kind = parameter.name, parameter.type_
        numeric = name in NUMERIC_BY_NAME or name in START_BY_NAME or name in TARGET_SPECS_BY_NAME
        if numeric and kind == Parameter.Type.INTEGER:
            parameter = Parameter(name, Parameter.Type.DOUBLE, float(parameter.value))
        elif name in WIND_PROFILE_NAMES:
            if kind == Parameter.Type.INTEGER_ARRAY:
                values = [float(x) for x in parameter.value]
                parameter = Parameter(name, Parameter.Type.DOUBLE_ARRAY, values)
            elif kind == Parameter.Type.NOT_SET or (
                kind in EMPTY_ARRAY_KINDS and not parameter.value
            ):
                parameter = Parameter(name, Parameter.Type.DOUBLE_ARRAY, [])
        result.append(parameter)
    return result


def start_overrides(parameters: Iterable[Parameter]) -> list[Parameter]:
    """The start values (``-p``, params file) as :func:`as_doubles` takes them, for declaring.

    An empty wind-profile array is left out: rclpy declares an override by the Python type of
    its value, and ``[]`` would be a byte array; the declaration's default is that empty
    array (``OpeningNode._declare``).
    """
    return [
        p
        for p in as_doubles(parameters)
        if not (
            p.name in WIND_PROFILE_NAMES and p.type_ == Parameter.Type.DOUBLE_ARRAY and not p.value
        )
    ]


def start_setting(overrides: Iterable[Parameter], spec: InputSpec) -> float:
    """The start value of the start-only setting ``spec`` (its default when not given).

    ``overrides`` are the start values after :func:`refusal` accepted them.
    """
    for parameter in overrides:
        if parameter.name == spec.name:
            return float(parameter.value)
    return float(spec.default)


def refusal(parameters: Iterable[Parameter]) -> Optional[str]:
    """Return why ``parameters`` may not be set (the model's words), or None if they may.

    Each value is checked on its own against its bound, as the model checks it; a deploy
    checks the inputs together again (:meth:`DropSettings.from_values`).
    """
    for parameter in parameters:
        spec = NUMERIC_BY_NAME.get(parameter.name) or START_BY_NAME.get(parameter.name)
        value = parameter.value
        if spec is not None:
            if parameter.type_ != Parameter.Type.DOUBLE:
                return f'{spec.name} = {value!r} is not a number'
            try:
                spec.check(value)
            except InputError as error:
                return str(error)
        elif parameter.name in TARGET_SPECS_BY_NAME:
            if parameter.type_ != Parameter.Type.DOUBLE:
                return f'{parameter.name} = {value!r} is not a number'
            try:
                check_target_value(TARGET_SPECS_BY_NAME[parameter.name], value)
            except InputError as error:
                return f'{error} (or NaN: no target)'
        elif parameter.name in WIND_PROFILE_NAMES:
            reason = wind_profile_refusal(parameter)
            if reason is not None:
                return reason
        elif parameter.name == 'frame_id' and not (isinstance(value, str) and value.strip()):
            return f'frame_id = {value!r} must be a non-empty string'
        elif parameter.name == DESCENT_MODEL:
            try:
                check_descent_model(value)
            except InputError as error:
                return str(error)
    return None


def wind_profile_refusal(parameter: Parameter) -> Optional[str]:
    """Why one wind-profile array may not be set (the model's words), or None.

    On its own an array must hold finite numbers, and the altitudes must increase strictly;
    the lengths of the three are compared where they are set together (start, deploy).
    """
    if parameter.type_ == Parameter.Type.NOT_SET:
        return None  # declared by type, before its default is set (OpeningNode._declare)
    if parameter.type_ != Parameter.Type.DOUBLE_ARRAY:
        return f'{parameter.name} = {parameter.value!r} is not an array of numbers'
    values = list(parameter.value)
    rows = [float(k) for k in range(len(values))]
    columns = {name: rows for name in WIND_PROFILE_NAMES}
    columns[parameter.name] = values
    try:
        wind_profile_of(columns)  # the model's check (WindProfile)
    except InputError as error:
        return f'{parameter.name}: {error}'
    return None


def profile_refusal(values: Mapping[str, Any]) -> Optional[str]:
    """Why the three wind-profile arrays of ``values`` do not make a profile, or None."""
    try:
        wind_profile_of(values)  # the model's check (WindProfile)
    except InputError as error:
        return str(error)
    return None
