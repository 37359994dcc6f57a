"""One opening_node per namespace: a second one that finds a live twin refuses to start."""

import os
import signal

from node_helpers import Graph, NodeProcess
from std_srvs.srv import Trigger
from suite_groups import ROS_GRAPH

pytestmark = ROS_GRAPH


def test_second_node_in_a_namespace_exits_2_naming_the_first(venv_bin, tmp_path):
    ns = f'/twin_{os.getpid()}'
    graph = Graph('twin_test')
    (tmp_path / 'first').mkdir()
    (tmp_path / 'second').mkdir()
    (tmp_path / 'other').mkdir()
    first = NodeProcess(venv_bin, tmp_path / 'first', '-r', f'__ns:={ns}')
    second = other = None
    try:
        deploy = graph.node.create_client(Trigger, f'{ns}/deploy')
        assert deploy.wait_for_service(timeout_sec=20.0), first.output()
        second = NodeProcess(venv_bin, tmp_path / 'second', '-r', f'__ns:={ns}', twin_watch_s=None)
        # A node in another namespace, started beside the second: its watch for a twin sees
        # the first and the second, neither in its namespace.
        other = NodeProcess(venv_bin, tmp_path / 'other', '-r', f'__ns:={ns}_b', twin_watch_s=None)
        assert second.process.wait(timeout=30.0) == 2, second.output()
        message = second.stderr().strip()
        assert message == (
            f'opening_node: a node {ns}/parafoil_opening is already running; one opening_node'
            ' per namespace (start this one in another namespace: --ros-args -r __ns:=/other)'
        ), message
        assert 'ready:' not in second.output()
        # The first still answers, alone; the node in another namespace starts.
        assert first.alive()
        assert graph.trigger(f'{ns}/abort').message.startswith('refused: no drop is active')
        abort_b = graph.node.create_client(Trigger, f'{ns}_b/abort')
        assert abort_b.wait_for_service(timeout_sec=20.0), other.output()
        assert other.alive()
    finally:
        for process in (other, second, first):
            if process is not None:
                assert process.stop(signal.SIGINT) in (0, 2), process.output()
        graph.close()
