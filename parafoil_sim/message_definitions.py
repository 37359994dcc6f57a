"""Message definitions and type hashes of installed ROS 2 interfaces, read from the ament index.

The schema text is rosbag2's ``ros2msg`` form: the type's own ``.msg`` text, then every nested
type once, depth first in sorted order, each after a newline, a line of 80 ``=`` and
``MSG: <name>`` where ``<name>`` is spelled as the field that uses it (``std_msgs/Header``).
Nothing here imports rclpy or needs a ROS graph.
"""

from dataclasses import dataclass
import importlib
import json
import os
import re
from typing import Any

from ament_index_python.packages import get_package_share_directory, PackageNotFoundError

DELIMITER = '=' * 80

# Field types of .msg files that are not nested messages.
PRIMITIVE_TYPES = frozenset(
    {
        'bool',
        'byte',
        'char',
        'float32',
        'float64',
        'int8',
        'uint8',
        'int16',
        'uint16',
        'int32',
        'uint32',
        'int64',
        'uint64',
        'string',
        'wstring',
    }
)

_TYPE_NAME = re.compile(r'^([A-Za-z][A-Za-z0-9_]*)/(?:(msg)/)?([A-Za-z][A-Za-z0-9_]*)$')
_FIELD_TYPE = re.compile(r'^([A-Za-z][A-Za-z0-9_/]*)')
_MAX_DEPTH = 50


class UnknownMessageType(ValueError):
    """A message type that the installed interface packages do not provide."""


@dataclass(frozen=True)
class TypeName:
    """A message type name split into its parts."""

    package: str
    name: str

    @property
    def full(self) -> str:
        """The ROS 2 spelling ``pkg/msg/Type``."""
        return f'{self.package}/msg/{self.name}'


def parse_type_name(type_name: str) -> TypeName:
    """Split ``pkg/msg/Type`` (or ``pkg/Type``) into package and name.

    Raises
    ------
    UnknownMessageType
        When the text is not a message type name.

    """
    match = _TYPE_NAME.match(type_name.strip())
    if not match:
        raise UnknownMessageType(
            f"'{type_name}' is not a message type name (expected package/msg/Type)"
        )
    return TypeName(match.group(1), match.group(3))


def _interface_file(type_name: TypeName, extension: str) -> str:
    try:
        share = get_package_share_directory(type_name.package)
    except (PackageNotFoundError, ValueError):
        raise UnknownMessageType(
            f"unknown message type '{type_name.full}': package '{type_name.package}' is not in "
            f'the ament index (AMENT_PREFIX_PATH={os.environ.get("AMENT_PREFIX_PATH", "")!r})'
        ) from None
    path = os.path.join(share, 'msg', type_name.name + extension)
    if not os.path.isfile(path):
        raise UnknownMessageType(f"unknown message type '{type_name.full}': no file {path}")
    return path


def msg_text(type_name: str) -> str:
    """Return the installed ``.msg`` text of a type, exactly as the package ships it."""
    with open(_interface_file(parse_type_name(type_name), '.msg'), encoding='utf-8') as f:
        return f.read()


def field_types(text: str, package: str) -> set[str]:
    """Return the nested message types a ``.msg`` text uses, spelled as its fields spell them.

    A type without a package (``Point`` inside geometry_msgs) is qualified with ``package``,
    as rosbag2 does.
    """
    found: set[str] = set()
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith('#'):
            continue
        match = _FIELD_TYPE.match(line)
        if not match:
            continue
        base = match.group(1)
        if base in PRIMITIVE_TYPES:
            continue
        found.add(base if '/' in base else f'{package}/{base}')
    return found


def message_definition(type_name: str) -> str:
    """Return the ``ros2msg`` schema text of a type with its nested definitions inlined.

    Raises
    ------
    UnknownMessageType
        When the type or one of its nested types is not installed.

    """
    root = parse_type_name(type_name)
    seen: set[str] = set()

    def append(name: TypeName, depth: int) -> str:
        if depth > _MAX_DEPTH:
            raise UnknownMessageType(f'nesting deeper than {_MAX_DEPTH} in {root.full}')
        text = msg_text(name.full)
        result = text
        for dependency in sorted(field_types(text, name.package)):
            if dependency in seen:
                continue
            seen.add(dependency)
            result += f'\n{DELIMITER}\nMSG: {dependency}\n'
            result += append(parse_type_name(dependency), depth + 1)
        return result

    return append(root, 0)


def type_hash(type_name: str) -> str:
    """Return the ``RIHS01_...`` type description hash that rosidl installed beside the .msg."""
    parsed = parse_type_name(type_name)
    with open(_interface_file(parsed, '.json'), encoding='utf-8') as f:
        description = json.load(f)
    for entry in description.get('type_hashes', []):
        if entry.get('type_name') == parsed.full:
            return str(entry['hash_string'])
    raise UnknownMessageType(f"no type hash for '{parsed.full}' in its .json description")


def message_class(type_name: str) -> Any:
    """Import and return the Python message class of a type (``std_msgs.msg.Float64``)."""
    parsed = parse_type_name(type_name)
    _interface_file(parsed, '.msg')
    try:
        module = importlib.import_module(f'{parsed.package}.msg')
        return getattr(module, parsed.name)
    except (ImportError, AttributeError) as error:
        raise UnknownMessageType(
            f"unknown message type '{parsed.full}': no Python module for it ({error})"
        ) from None
