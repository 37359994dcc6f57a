"""The xdist group of the tests that must not run beside each other (no tests in here).

`make test` runs the suite on two pytest-xdist workers with ``--dist loadgroup``. A test module
that starts ROS 2 processes or a ROS graph of its own (opening_node, recorder, live_view,
homing_guidance, deploy, an rclpy context), or that measures rates, CPU budgets and races,
declares ``pytestmark = ROS_GRAPH``: all of those run one after another on one worker, never
beside each other, while the other worker runs the pure tests. ``test/test_suite_layout.py``
fails when such a module does not declare it.
"""

import pytest

#: One group for every test that starts ROS processes or checks rates, budgets and races.
ROS_GRAPH = pytest.mark.xdist_group('ros_graph')
