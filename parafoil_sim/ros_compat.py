"""The one place where the supported ROS 2 distributions differ, for the nodes and clients.

Tested: Jazzy (rclpy 7.1, the default) and Kilted (rclpy 9.1). Supported by reading only:
Humble (rclpy 3), which has no ``rclpy.experimental`` (EventsExecutor), no type hashes and no
``Subscription.get_publisher_count``; each has a fallback here. Nothing else in the package
asks which distribution runs.

- :func:`ros_context`: ``rclpy.init`` and shutdown as a context manager. Kilted's
  ``rclpy.init()`` returns one; Jazzy's returns None.
- :func:`fast_executor`: rclpy's C++ EventsExecutor where it exists, else the
  SingleThreadedExecutor.
- :func:`publisher_count`: publishers matched to a subscription.
- :func:`ros_distro`: the name of the distribution that runs, for the rosbag2 metadata.
- :func:`ensure_environment`: what an executable run by its full path with nothing set needs
  (:func:`ensure_ament_prefix`, :func:`ensure_log_dir`).
- :func:`own_arguments`, :func:`ros_context`: bad ROS arguments at start (params file, ``-p``,
  ``-r``) as a one-line :class:`~parafoil_sim.cli.UsageError`, not rclpy's traceback.
- :func:`add_pre_set_callback`: a callback that may rewrite parameters before they are
  checked (Iron and later; on Humble an integer for a double stays a wrong type).
- :func:`start_values`, :func:`rewrite_overrides`: the ``-p`` and params-file values a node
  was started with, read, or rewritten before they are declared.
- :func:`isolate_from_graph`: no discovery at all, for a process that builds a node only to
  describe it (``opening_node --help``).
"""

import contextlib
import importlib.metadata
import os
from pathlib import Path
import re
import sys
import tempfile
from typing import Any, Callable, Iterator, Optional, Sequence

import rclpy
from rclpy.exceptions import NameValidationException
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.utilities import remove_ros_args
from rclpy.validate_namespace import validate_namespace
from rclpy.validate_node_name import validate_node_name

from parafoil_sim.cli import UsageError

#: rclpy's major version in each distribution.
RCLPY_MAJOR_TO_DISTRO = {3: 'humble', 7: 'jazzy', 9: 'kilted'}


@contextlib.contextmanager
def ros_context(args: Optional[Sequence[str]] = None, **options: Any) -> Iterator[None]:
    """Initialise rclpy's default context, and shut it down (if still up) on leaving.

    Raises
    ------
    UsageError
        In one line, when rcl refuses the ROS arguments (params file, ``-p``, ``-r``).
    """
    try:
        rclpy.init(args=None if args is None else list(args), **options)
    except START_ERRORS as error:  # a params file or -p / -r rule that rcl cannot parse
        raise UsageError(start_error(error)) from None
    try:
        yield
    finally:
        rclpy.try_shutdown()


def fast_executor() -> Executor:
    """The EventsExecutor where the distribution has it (Jazzy, Kilted), else the default."""
    try:
        from rclpy.experimental import EventsExecutor
    except ImportError:  # Humble
        return SingleThreadedExecutor()
    return EventsExecutor()


def reader_qos(transient_local: bool, depth: int) -> QoSProfile:
    """The QoS a reader of the node's topics asks for (the recorder, the live view).

    Reliable, keep last ``depth`` (the reader's queue, whatever the writer keeps: a reader of
    depth 1 loses a latched phase when the next comes before it is taken); transient local for
    a latched topic (its last message, published before the reader started, arrives), volatile
    otherwise (a transient-local request would not match a volatile publisher).
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if transient_local
        else DurabilityPolicy.VOLATILE,
    )


def publisher_count(node: Any, subscription: Any) -> int:
    """Number of publishers matched to ``subscription`` (by topic name where not exposed)."""
    count = getattr(subscription, 'get_publisher_count', None)
    if count is not None:
        return count()
    return node.count_publishers(subscription.topic_name)  # Humble


def ros_distro() -> str:
    """Name of the running distribution: ``ROS_DISTRO`` if set, else from rclpy's version."""
    name = os.environ.get('ROS_DISTRO')
    if name:
        return name
    for dist in ('ros-jazzy-rclpy', 'ros-rclpy', 'rclpy'):
        try:
            major = int(importlib.metadata.version(dist).split('.')[0])
        except (importlib.metadata.PackageNotFoundError, ValueError):
            continue
        if dist == 'ros-jazzy-rclpy':
            return 'jazzy'
        return RCLPY_MAJOR_TO_DISTRO.get(major, f'rclpy{major}')
    return 'unknown'


def ensure_ament_prefix() -> None:
    """Add the interpreter's prefix to ``AMENT_PREFIX_PATH`` when it holds an ament index.

    The PyPI wheels install their ament index into the virtual environment's prefix; a ROS 2
    install sets ``AMENT_PREFIX_PATH`` itself by sourcing its setup file. Run as installed
    (``.venv/bin/recorder``), nothing is set, so the lookup of a package's share directory
    would fail: the prefix of the running interpreter is added then.
    """
    prefix = Path(sys.prefix)
    if not (prefix / 'share' / 'ament_index').is_dir():
        return
    paths = [p for p in os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
    if str(prefix) not in paths:
        os.environ['AMENT_PREFIX_PATH'] = os.pathsep.join([*paths, str(prefix)])


def ensure_log_dir() -> None:
    """Give rcl a log directory when none can be derived (no ROS_LOG_DIR, ROS_HOME or HOME).

    Without one, ``rclpy.init`` fails with "Failed to get logging directory".
    """
    if any(os.environ.get(name) for name in ('ROS_LOG_DIR', 'ROS_HOME', 'HOME')):
        return
    os.environ['ROS_LOG_DIR'] = os.path.join(tempfile.gettempdir(), f'ros-{os.getuid()}', 'log')


def ensure_environment() -> None:
    """Everything a console script needs from the environment, found when nothing is set."""
    ensure_ament_prefix()
    ensure_log_dir()


#: rclpy's errors for ROS arguments it cannot parse (params file, -p, -r) at ``rclpy.init``.
START_ERRORS: tuple[type[Exception], ...] = tuple(
    getattr(_rclpy, name)
    for name in ('RCLError', 'UnknownROSArgsError', 'RCLInvalidROSArgsError')
    if hasattr(_rclpy, name)
)


def start_error(error: Exception) -> str:
    """One line for an error of :data:`START_ERRORS`, without rcl's source locations."""
    if type(error).__name__ == 'UnknownROSArgsError':
        return f'unknown ROS arguments {error} (quote a value with spaces?)'
    text = re.sub(r',? at /[^,]*\.c(pp)?:\d+', '', str(error))
    return ' '.join(text.split())


def own_arguments(argv: Sequence[str]) -> list[str]:
    """The arguments after the program name that are not ROS arguments.

    Raises
    ------
    UsageError
        In one line, when rcl cannot parse the ROS arguments (params file, ``-p``, ``-r``).
    """
    args = list(argv)
    for flag, rule in zip(args, args[1:], strict=False):
        if flag in ('-r', '--remap'):
            _check_name_rule(rule)
    try:
        return remove_ros_args(args)[1:]
    except START_ERRORS as error:
        raise UsageError(start_error(error)) from None


def _check_name_rule(rule: str) -> None:
    """Refuse ``__ns:=`` / ``__node:=`` with a name ROS rejects, saying why (rcl only warns)."""
    for key, validate, kind in (
        ('__ns:=', validate_namespace, 'namespace'),
        ('__node:=', validate_node_name, 'node name'),
    ):
        _, found, name = rule.partition(key)
        if found:
            try:
                validate(name)
            except NameValidationException as error:
                reason = str(error).splitlines()[0].split(': ', 1)[-1].rstrip(':')
                raise UsageError(f'{kind} {name!r} is not valid: {reason}') from None


def add_pre_set_callback(node: Any, callback: Callable[[list], list]) -> None:
    """Register a pre-set parameters callback where rclpy has them (not on Humble)."""
    register = getattr(node, 'add_pre_set_parameters_callback', None)
    if register is not None:
        register(callback)


def start_values(node: Any) -> list:
    """The ``-p`` and params-file values (rclpy Parameters) the node was started with."""
    return list(node._parameter_overrides.values())


def rewrite_overrides(node: Any, rewrite: Callable[[list], list]) -> list:
    """Replace the node's parameter overrides by ``rewrite(overrides)``; return the new list.

    rclpy parses ``-p`` and ``--params-file`` into ``Node._parameter_overrides`` (a dict of
    rclpy Parameters by name, the same from Humble to Kilted) and applies them when a
    parameter is declared, without a pre-set callback: this is the only hook before that.
    """
    overrides = rewrite(list(node._parameter_overrides.values()))
    node._parameter_overrides = {parameter.name: parameter for parameter in overrides}
    return overrides


def isolate_from_graph() -> None:
    """Turn DDS discovery off for this process (call before ``rclpy.init``)."""
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'OFF'  # Iron and later; Humble ignores it
