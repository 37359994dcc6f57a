"""Session-wide isolation: every test session gets its own DDS domain on localhost only."""

import os
import random
import sys

# Set before any rclpy import or subprocess start, so nodes started by tests inherit them.
os.environ['ROS_DOMAIN_ID'] = str(random.SystemRandom().randint(1, 100))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
os.environ.setdefault('MPLBACKEND', 'Agg')
# The PyPI ROS 2 wheels keep their ament index in the environment prefix.
if not os.environ.get('AMENT_PREFIX_PATH'):
    os.environ['AMENT_PREFIX_PATH'] = sys.prefix

import pytest  # noqa: E402


@pytest.fixture(scope='session')
def venv_bin() -> str:
    """Directory holding the installed console scripts of this environment."""
    return os.path.dirname(sys.executable)
