"""How every ROS executable declares its parameters: one typed table, one declaring function.

Each node builds its table of :class:`Declaration` (name, default, descriptor) from its own
one list of settings (the model's and the node's ``InputSpec``, the guidance gains, the
recorder's ``SETTINGS``, live_view's server settings) and calls :func:`declare_parameters`,
which

- refuses, before anything is declared, a ``-p`` or params-file name that the node does not
  declare (a typo would be kept by rclpy and never used, and the node would run the
  default), naming the nearest known name (:func:`unknown_parameter`);
- declares each entry; an array whose default is empty is declared by its type and then set
  to its default (rclpy would read ``[]`` as a byte array).

:func:`parameter_value` reads a value back: an array given as ``[]`` at start (rcl reads an
empty YAML list as no value, which rclpy's ``get_parameter`` refuses as uninitialised) is
the empty list.
"""

import difflib
from typing import Any, Iterable, NamedTuple, Optional, Sequence

from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from parafoil_sim.cli import UsageError
from parafoil_sim.ros_compat import start_values

#: Parameters rclpy declares on every node itself; a -p or params-file value may set them.
RCLPY_PARAMETER_PREFIXES = ('qos_overrides.',)
#: The array types of a parameter.
ARRAY_TYPES = (
    ParameterType.PARAMETER_BYTE_ARRAY,
    ParameterType.PARAMETER_BOOL_ARRAY,
    ParameterType.PARAMETER_INTEGER_ARRAY,
    ParameterType.PARAMETER_DOUBLE_ARRAY,
    ParameterType.PARAMETER_STRING_ARRAY,
)


class Declaration(NamedTuple):
    """One parameter to declare: name, default value and descriptor (its type set)."""

    name: str
    default: Any
    descriptor: ParameterDescriptor


def unknown_parameter(names: Iterable[str], known: Sequence[str], prog: str) -> Optional[str]:
    """Why the first of ``names`` that is not ``known`` is refused, or None.

    rclpy's own parameters (``qos_overrides.*``) are accepted; the message names the nearest
    known name.
    """
    for name in names:
        if name in known or name.startswith(RCLPY_PARAMETER_PREFIXES):
            continue
        nearest = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
        hint = f'; did you mean {nearest[0]!r}?' if nearest else ''
        return f'unknown parameter {name!r}{hint} (see {prog} --help)'
    return None


def declare_parameters(node: Node, table: Sequence[Declaration], prog: str) -> None:
    """Declare every entry of ``table`` on ``node``, after refusing an unknown start value.

    Raises
    ------
    UsageError
        A start value whose name is neither in ``table`` nor one of rclpy's own.
    rclpy.exceptions.ParameterException
        A start value of the wrong type (rclpy's check, at the declaration).
    """
    known = [*node.list_parameters([], 0).names, *(d.name for d in table)]
    reason = unknown_parameter((p.name for p in start_values(node)), known, prog)
    if reason is not None:
        raise UsageError(reason)
    for declaration in table:
        _declare(node, declaration)


def _declare(node: Node, declaration: Declaration) -> None:
    name, default, descriptor = declaration
    if not (descriptor.type in ARRAY_TYPES and len(default) == 0):
        node.declare_parameter(name, default, descriptor)
        return
    kind = Parameter.Type(descriptor.type)
    parameter = node.declare_parameter(name, kind, descriptor)
    if parameter.type_ == Parameter.Type.NOT_SET:
        (result,) = node.set_parameters([Parameter(name, kind, default)])
        if not result.successful:
            raise RuntimeError(f'{name}: default {default!r} refused: {result.reason}')


def parameter_value(node: Node, name: str) -> Any:
    """The value of a declared parameter; an array given as ``[]`` (no value) is ``[]``."""
    try:
        return node.get_parameter(name).value
    except ParameterUninitializedException:
        if node.describe_parameter(name).type in ARRAY_TYPES:
            return []
        raise
