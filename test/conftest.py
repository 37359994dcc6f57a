"""Session-wide isolation: every test session gets its own DDS domain on localhost only."""

import importlib
from importlib import metadata
import os
from pathlib import Path
import pkgutil
import random
import sys

# Set before any rclpy import or subprocess start, so nodes started by tests inherit them.
# The whole valid range (Fast DDS maps domains 0 to 232 to UDP ports), so that suites run side
# by side on one machine rarely share a domain.
os.environ['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 232))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
# Fast DDS's reliable writers heartbeat every 3 s by default, and a reader acknowledges a
# sample only in answer to a heartbeat: a test that waits for each sample it sends to be
# acknowledged by the node (wait_for_all_acked: exact counts, nothing replaced in a keep-last
# history) waited up to 3 s a sample, 12 s for four. The suite's profile sets 50 ms (the
# writers of the tests and of the nodes they start; the ROS QoS is still rmw's). Fast DDS 3
# (Kilted) reads FASTDDS_DEFAULT_PROFILES_FILE and has its own schema; 2.x (Jazzy) the other.
# A profile the caller set is kept.


def _fast_dds_major() -> int:
    """Fast DDS's major version: the wheel ros-fastdds (3.x) or ros-fastrtps (2.x)."""
    try:
        return int(metadata.version('ros-fastdds').split('.')[0])
    except metadata.PackageNotFoundError:
        return int(metadata.version('ros-fastrtps').split('.')[0])


_FAST_DDS_MAJOR = _fast_dds_major()
os.environ.setdefault(
    'FASTDDS_DEFAULT_PROFILES_FILE' if _FAST_DDS_MAJOR >= 3 else 'FASTRTPS_DEFAULT_PROFILES_FILE',
    str(Path(__file__).parent / 'fastdds' / f'writers_fastdds{min(_FAST_DDS_MAJOR, 3)}.xml'),
)
os.environ.setdefault('MPLBACKEND', 'Agg')
# The PyPI ROS 2 wheels keep their ament index in the environment prefix.
if not os.environ.get('AMENT_PREFIX_PATH'):
    os.environ['AMENT_PREFIX_PATH'] = sys.prefix

import pytest  # noqa: E402


@pytest.fixture(scope='session')
def venv_bin() -> str:
    """Directory holding the installed console scripts of this environment."""
    return os.path.dirname(sys.executable)


@pytest.fixture
def no_gravity(monkeypatch):
    """g = 0 in every module of the model that holds standard gravity; the engine to pass.

    In fact 1e-12 m/s^2: zero to 1e-13 of the accelerations here, yet the load factor
    F / (m_w g) of the summary stays finite. The compiled engine holds g as a constant of its
    machine code, so the fixture's value is the plain definition: pass it to the engine,
    ``simulate_drop(inputs, engine=no_gravity)``.
    """
    import parafoil_sim.model
    from parafoil_sim.model import compiled

    for info in pkgutil.walk_packages(parafoil_sim.model.__path__, 'parafoil_sim.model.'):
        module = importlib.import_module(info.name)
        for name in ('G0_MPS2', 'G_MPS2', 'GRAVITY_MPS2'):
            if isinstance(getattr(module, name, None), float):
                monkeypatch.setattr(module, name, 1e-12)
    return compiled.plain_python()
