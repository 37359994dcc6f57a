"""The xdist group of the tests that must not run beside each other (no tests in here).

`make test` runs the suite on two pytest-xdist workers with ``--dist loadgroup``. A test module
that starts ROS 2 processes or a ROS graph of its own (opening_node, recorder, live_view,
homing_guidance, deploy, an rclpy context), or that measures rates, CPU budgets and races,
declares ``pytestmark = ROS_GRAPH``: all of those run one after another on one worker, never
beside each other, while the other worker runs the pure tests. ``test/test_suite_layout.py``
fails when such a module does not declare it.

A module that starts a Dask cluster of its own (``dask scheduler``, ``dask worker``: no ROS)
declares ``pytestmark = DASK_CLUSTER``, so that its tests share one cluster on one worker.

A module whose module-scoped fixtures are long computations (fits, recordings) declares
``pytestmark = shared_fixtures(__name__)``: its tests run on one worker, so each fixture is
computed once, not once per worker that happens to get one of its tests.
"""

import pytest

#: One group for every test that starts ROS processes or checks rates, budgets and races.
ROS_GRAPH = pytest.mark.xdist_group('ros_graph')
#: The tests of one module that share a Dask cluster of processes (test/test_cli_studies.py).
DASK_CLUSTER = pytest.mark.xdist_group('dask_cluster')


def shared_fixtures(module: str) -> pytest.MarkDecorator:
    """The group of one module's tests that share its expensive module fixtures."""
    return pytest.mark.xdist_group(f'fixtures:{module}')
