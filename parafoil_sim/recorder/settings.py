"""The recorder's settings, written once: name, default, bound, unit and description.

:data:`SETTINGS` is the one table. The recorder declares its ROS parameters from it
(:func:`parafoil_sim.recorder.recorder_node.descriptor`), checks every value against it
(:meth:`Setting.check`), ``config/recorder.yaml`` is :func:`recorder_yaml` (a test compares
the shipped file with it) and docs/recorder.md's parameter table is :func:`markdown_table`.
The writer (:class:`.mcap_file.McapRecording`) has no defaults of its own: the recorder and
``recorder --recover`` pass these. Nothing here imports rclpy.
"""

from dataclasses import dataclass
import textwrap
from typing import Optional, Union

from .. import topics
from .mcap_file import COMPRESSIONS

#: A setting's value: one of the ROS parameter types the recorder uses.
Value = Union[bool, int, float, str, tuple[str, ...]]


class SettingError(ValueError):
    """A value a setting does not allow; the message names the setting."""


@dataclass(frozen=True)
class Setting:
    """One parameter of the recorder.

    The type of ``default`` is the parameter's type (a tuple is a string array). ``lower``
    and ``upper`` are a closed bound of a number, ``choices`` the allowed strings; ``unit``
    is empty where there is none. ``in_yaml`` says whether ``config/recorder.yaml`` sets it
    (the topic lists come from the node's topic contract, :mod:`parafoil_sim.topics`, and
    the file only shows how to give them).
    """

    name: str
    default: Value
    unit: str
    description: str
    lower: Optional[float] = None
    upper: Optional[float] = None
    choices: tuple[str, ...] = ()
    in_yaml: bool = True

    @property
    def is_list(self) -> bool:
        """Whether the parameter is a string array."""
        return isinstance(self.default, tuple)

    def bound_text(self) -> str:
        """The allowed values in words: ``[0.01, 1] s``, ``zstd, lz4 or none``, or ''."""
        if self.choices:
            return f'{", ".join(self.choices[:-1])} or {self.choices[-1]}'
        if self.lower is None and self.upper is None:
            return ''
        text = f'[{_number(self.lower)}, {_number(self.upper)}]'
        return f'{text} {self.unit}' if self.unit else text

    def check(self, value: Value) -> Value:
        """Return ``value`` if this setting allows it, else raise :class:`SettingError`."""
        if self.choices and value not in self.choices:
            raise SettingError(
                f"parameter '{self.name}': unknown value {value!r} (choose {self.bound_text()})"
            )
        if self.lower is not None and not (self.lower <= value <= self.upper):
            shown = f'{_number(value)} {self.unit}' if self.unit else _number(value)
            raise SettingError(f"parameter '{self.name}' = {shown} is outside {self.bound_text()}")
        if isinstance(self.default, str) and not str(value).strip():
            raise SettingError(f"parameter '{self.name}' is empty")
        return value


def _number(value: float) -> str:
    """A bound or value as written: ``0.01``, ``1``, ``1073741824`` (no exponent)."""
    return str(int(value)) if float(value).is_integer() else f'{value:g}'


def _recorded_latched() -> tuple[str, ...]:
    return tuple(t.name for t in topics.recorded() if t.qos.transient_local)


TOPICS = Setting(
    'topics',
    tuple(topics.recorded_names()),
    '',
    'topics to record, resolved in the node namespace',
    in_yaml=False,
)
TYPES = Setting(
    'types',
    tuple(topics.recorded_types()),
    '',
    "message type of each entry of 'topics', pkg/msg/Type",
    in_yaml=False,
)
TRANSIENT_LOCAL_TOPICS = Setting(
    'transient_local_topics',
    _recorded_latched(),
    '',
    "entries of 'topics' subscribed transient local (latched: their last message published "
    'before the recorder started is recorded); the others volatile',
    in_yaml=False,
)
OUTPUT_DIR = Setting(
    'output_dir',
    'logs',
    '',
    'directory of the recordings (~ is the home directory), created if missing; a new '
    'timestamped file per run, never overwriting one',
)
FILE_PREFIX = Setting('file_prefix', 'parafoil', '', 'file name prefix, before the UTC time stamp')
COMPRESSION = Setting('compression', 'zstd', '', 'chunk compression', choices=tuple(COMPRESSIONS))
FLUSH_PERIOD_S = Setting(
    'flush_period_s',
    0.5,
    's',
    'period of the flush to disk: the most data a SIGKILL, power loss or full disk costs',
    lower=0.01,
    upper=1.0,
)
FSYNC = Setting('fsync', True, '', 'fsync at every flush, so flushed data survives a power loss')
CHUNK_SIZE_BYTES = Setting(
    'chunk_size_bytes',
    1024 * 1024,
    'bytes',
    'uncompressed chunk size after which a chunk closes between flushes; the free space '
    'needed at start',
    lower=1024,
    upper=1 << 30,
)
HISTORY_DEPTH = Setting(
    'history_depth',
    1000,
    'messages',
    'subscription queue depth per topic, between DDS and the recorder',
    lower=1,
    upper=1_000_000,
)

#: Every parameter of the recorder, in declaration order.
SETTINGS: tuple[Setting, ...] = (
    TOPICS,
    TYPES,
    TRANSIENT_LOCAL_TOPICS,
    OUTPUT_DIR,
    FILE_PREFIX,
    COMPRESSION,
    FLUSH_PERIOD_S,
    FSYNC,
    CHUNK_SIZE_BYTES,
    HISTORY_DEPTH,
)


def yaml_value(value: Value) -> str:
    """A value as written in a ROS params file."""
    if isinstance(value, bool):
        return 'true' if value else 'false'
    if isinstance(value, tuple):
        return '[' + ', '.join(value) + ']'
    return str(value)


def _described(setting: Setting) -> str:
    bound = setting.bound_text()
    unit = '' if not setting.unit or bound else f'{setting.unit}; '
    return f'{unit}{bound}: {setting.description}' if bound else f'{unit}{setting.description}'


def _comment(text: str) -> list[str]:
    """``text`` as comment lines of the params file, at most 99 columns."""
    return textwrap.wrap(text, 99, initial_indent='    # ', subsequent_indent='    # ')


def recorder_yaml() -> str:
    """The text of ``config/recorder.yaml``: every setting in the file at its default."""
    example = (topics.ODOMETRY, topics.IMU, topics.PHASE)
    lines = [
        '# Parameter defaults of the recorder (`recorder --ros-args --params-file '
        'config/recorder.yaml`).',
        '# Written from parafoil_sim/recorder/settings.py (SETTINGS); a test checks that they '
        'agree.',
        '# Topic names are relative: with `-r __ns:=/parafoil` they resolve to '
        '/parafoil/velocity etc.',
        '/**:',
        '  ros__parameters:',
        *_comment(
            "topics, types, transient_local_topics: by default the node's topic contract "
            f'(parafoil_sim/topics.py): {", ".join(TOPICS.default)}; '
            f'{", ".join(TRANSIENT_LOCAL_TOPICS.default)} latched. To record fewer, list them, '
            'e.g.:'
        ),
        f'    # topics: {yaml_value(tuple(t.name for t in example))}',
        f'    # types: {yaml_value(tuple(t.type_name for t in example))}',
        f'    # transient_local_topics: {yaml_value(TRANSIENT_LOCAL_TOPICS.default)}',
    ]
    for setting in SETTINGS:
        if setting.in_yaml:
            lines += _comment(_described(setting))
            lines.append(f'    {setting.name}: {yaml_value(setting.default)}')
    return '\n'.join(lines) + '\n'


def markdown_table() -> str:
    """docs/recorder.md's parameter table: name, default, allowed values and unit, meaning."""
    rows = ['| name | default | allowed, unit | meaning |', '| --- | --- | --- | --- |']
    for s in SETTINGS:
        allowed = s.bound_text() or s.unit
        rows.append(f'| `{s.name}` | `{yaml_value(s.default)}` | {allowed} | {s.description} |')
    return '\n'.join(rows) + '\n'
