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
- :func:`ensure_ament_prefix`: the ament index of a virtual environment's PyPI wheels, found
  without ``AMENT_PREFIX_PATH`` being set.
"""

import contextlib
import importlib.metadata
import os
from pathlib import Path
import sys
from typing import Any, Iterator, Optional, Sequence

import rclpy
from rclpy.executors import Executor, SingleThreadedExecutor

#: rclpy's major version in each distribution.
RCLPY_MAJOR_TO_DISTRO = {3: 'humble', 7: 'jazzy', 9: 'kilted'}


@contextlib.contextmanager
def ros_context(args: Optional[Sequence[str]] = None, **options: Any) -> Iterator[None]:
    """Initialise rclpy's default context, and shut it down (if still up) on leaving."""
    rclpy.init(args=None if args is None else list(args), **options)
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
