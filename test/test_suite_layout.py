"""The suite's own layout: folders that mirror the package, and the ROS tests in one group.

`make test` runs two pytest-xdist workers with ``--dist loadgroup``; the tests that start ROS 2
processes or a graph, or measure rates, budgets and races, must never run beside each other
(test/suite_groups.py). A module that starts any of them without ``pytestmark = ROS_GRAPH``
would run beside the others under load, so this test fails on it.
"""

import ast
import os
import re

from paths import REPO, TEST_DIR
import pytest
from suite_groups import ROS_GRAPH

#: Folders of test/ that hold no tests of a package folder.
NOT_MIRRORS = {'cross_distro', 'mutation', 'live_client', 'fastdds', '__pycache__'}
#: What starts a ROS graph or process in a test module: the helpers of node_helpers that make
#: one, an rclpy context of its own, or an installed ROS executable started by path.
ROS_HELPERS = {'Graph', 'NodeProcess', 'node_and_graph', 'node_in', 'watching', 'start_deploy'}
ROS_EXECUTABLES = ('opening_node', 'recorder', 'live_view', 'homing_guidance', 'deploy')
STARTS_ROS = re.compile(
    r'rclpy\.init\(|Context\(\)|recorder_cmd\(|os\.path\.join\(venv_bin, \'('
    + '|'.join(ROS_EXECUTABLES)
    + r')\'\)'
)


def module_paths() -> list:
    nested = [p for p in TEST_DIR.glob('*/test_*.py') if p.parent.name not in NOT_MIRRORS]
    return sorted(nested) + sorted(TEST_DIR.glob('test_*.py'))


def starts_ros(path) -> bool:
    text = path.read_text()
    tree = ast.parse(text)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module == 'node_helpers':
            if ROS_HELPERS & {alias.name for alias in node.names}:
                return True
    return bool(STARTS_ROS.search(text))


def declares_ros_group(path) -> bool:
    tree = ast.parse(path.read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == 'pytestmark' for t in node.targets
        ):
            return isinstance(node.value, ast.Name) and node.value.id == 'ROS_GRAPH'
    return False


def test_test_folders_mirror_the_package():
    packages = {p.name for p in (REPO / 'parafoil_sim').iterdir() if (p / '__init__.py').exists()}
    folders = {p.name for p in TEST_DIR.iterdir() if p.is_dir()} - NOT_MIRRORS
    assert folders <= packages, sorted(folders - packages)


@pytest.mark.parametrize('path', module_paths(), ids=lambda p: str(p.relative_to(TEST_DIR)))
def test_a_module_that_starts_ros_is_in_the_ros_group(path):
    assert declares_ros_group(path) == starts_ros(path), (
        'starts ROS but lacks pytestmark = ROS_GRAPH'
        if starts_ros(path)
        else 'declares ROS_GRAPH but starts no ROS process'
    )


@ROS_GRAPH
def test_the_ros_group_reaches_the_xdist_scheduler(request):
    """Under xdist the group is the node id's suffix: pytest 9.2 silently drops it (#1386)."""
    if 'PYTEST_XDIST_WORKER' not in os.environ:
        pytest.skip('not run by pytest-xdist')
    assert request.node.nodeid.endswith('@ros_graph'), request.node.nodeid
