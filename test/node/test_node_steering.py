"""Out of process: the installed opening_node steered through ``brake_command``.

A test publisher sends a command before the deploy (held through the opening, applied at
full open), then bad commands (length 1 and 3, NaN, -0.1, 1.5) and a flood at 10 kHz while
the drop runs. The recorded odometry must turn as the offline model (the guided solver, for
the same command from full open) predicts, ``brake_state`` must show the held command, the
drop must run to its end, and /diagnostics must count the ignored commands.
"""

import math
import signal
import time

from node_helpers import DATA_QOS, node_in, stamp_ns, watching
import numpy as np
import pytest
from rclpy.duration import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from suite_groups import ROS_GRAPH

from parafoil_sim import topics
from parafoil_sim.model.guided import BrakeSchedule, GuidedInputs
from parafoil_sim.model.guided_solver import solve_guided
from parafoil_sim.model.parameters import OpeningInputs

pytestmark = ROS_GRAPH

NS = '/steer'
NODE = f'{NS}/parafoil_opening'
RTF = 10.0
GLIDE_S = 60.0  # 6 s of wall time: the bad commands, their count, the flood
COMMAND = (0.1, 0.9)
BAD = ([0.5], [0.1, 0.2, 0.3], [math.nan, 0.0], [-0.1, 0.0], [0.0, 1.5])
FLOOD_HZ, FLOOD_S = 10_000.0, 0.5


def heading_of(q) -> float:
    """Heading (rad, clockwise from north) of the body x axis of an ENU quaternion."""
    x, y, z, w = q.x, q.y, q.z, q.w
    east = 1.0 - 2.0 * (y * y + z * z)
    north = 2.0 * (x * y + z * w)
    return math.atan2(east, north)


@pytest.fixture(scope='module')
def node(venv_bin, tmp_path_factory):
    """The installed node, in its own fixture: stopped even if the drop's setup fails."""
    with node_in(venv_bin, tmp_path_factory.mktemp('steer'), NS, signal.SIGINT) as process:
        yield process


@pytest.fixture(scope='module')
def steered(node):
    with watching(NS, 'steer_test') as graph:
        rec = graph.recording
        brake_states: list = []
        diagnostics: list = []
        graph.node.create_subscription(
            JointState, f'{NS}/brake_state', brake_states.append, DATA_QOS
        )
        graph.node.create_subscription(
            topics.DIAGNOSTICS.message_class(),
            '/diagnostics',
            diagnostics.append,
            topics.qos_profile(topics.DIAGNOSTICS.qos),
        )
        publisher = graph.node.create_publisher(
            Float64MultiArray,
            f'{NS}/brake_command',
            topics.qos_profile(topics.BRAKE_COMMAND.qos),
        )

        def ignored():
            counts = [
                int(
                    dict((kv.key, kv.value) for kv in m.status[0].values).get(
                        'brake_commands_ignored', -1
                    )
                )
                for m in diagnostics
                if m.status and m.status[0].hardware_id == 'parafoil_opening'
            ]
            return counts[-1] if counts else -1

        assert graph.spin_until(lambda: publisher.get_subscription_count() > 0, 10.0)
        result = graph.set_parameters(
            NODE, real_time_factor=RTF, glide_duration_s=GLIDE_S, deploy_altitude_m=2000.0
        )
        assert result.result.successful, result.result.reason
        publisher.publish(Float64MultiArray(data=list(COMMAND)))
        # the idle node holds it (reliable: acknowledged by its reader) for the deploy
        assert publisher.wait_for_all_acked(Duration(seconds=5.0))
        rec.clear()
        reply = graph.trigger(f'{NS}/deploy')
        assert reply.success, reply.message
        assert graph.spin_until(lambda: 'gliding' in rec.phases, 10.0), rec.phases
        for data in BAD:
            publisher.publish(Float64MultiArray(data=data))
            assert publisher.wait_for_all_acked(Duration(seconds=5.0))  # one by one
        # each taken by the node before the flood (its keep-last-10 queue would drop them
        # unread on a loaded machine): /diagnostics counts them, at 1 Hz
        assert graph.spin_until(lambda: ignored() >= len(BAD), 10.0), ignored()
        sent, start = 0, time.monotonic()
        while time.monotonic() - start < FLOOD_S:
            publisher.publish(Float64MultiArray(data=[0.2, 0.3, 0.4]))
            sent += 1
            if sent % 100 == 0:
                graph.executor.spin_once(timeout_sec=0.0)
            target = start + sent / FLOOD_HZ
            while time.monotonic() < target:
                pass
        assert graph.spin_until(lambda: rec.phases[-1:] == ['idle'], 20.0), rec.phases
        # the phase may come before the last ticks' messages: wait for the end of the window
        end_s = OpeningInputs().t_f2_s + GLIDE_S
        assert graph.spin_until(lambda: _span_s(rec.odometry) >= end_s - 1e-6, 20.0)
        assert graph.spin_until(lambda: len(brake_states) == len(rec.odometry), 5.0)

        seen = len(diagnostics)
        graph.spin_until(lambda: len(diagnostics) >= seen + 2, 5.0)  # 1 Hz, after the flood
        yield rec, brake_states, ignored(), sent, node


def _span_s(messages) -> float:
    """Simulated time from the first to the last message's stamp, s."""
    if not messages:
        return 0.0
    return 1e-9 * (stamp_ns(messages[-1].header.stamp) - stamp_ns(messages[0].header.stamp))


def test_bad_commands_and_a_flood_leave_the_drop_running_and_are_counted(steered):
    rec, brake_states, ignored, sent, node = steered
    assert rec.phases == ['initial_inflation', 'filling', 'gliding', 'idle']  # ran to its end
    assert node.alive()
    # every paced bad command, and at least part of the flood (keep last 10 may drop some)
    assert len(BAD) < ignored <= len(BAD) + sent
    assert sent > 0.5 * FLOOD_HZ * FLOOD_S  # the test did flood at about 10 kHz
    warning = 'brake_command messages since the last warning'
    assert warning in node.output()  # warned, with the counts
    warnings = node.output().count(warning)
    assert warnings < 20  # one per diagnostics period (1 s), not one per command


def test_brake_state_holds_the_command_from_full_open(steered):
    rec, brake_states, _, _, _ = steered
    t_f2 = OpeningInputs().t_f2_s
    stamps = np.array([stamp_ns(m.header.stamp) for m in brake_states])
    times = (stamps - stamps[0]) * 1e-9
    positions = np.array([list(m.position) for m in brake_states])
    assert list(brake_states[0].name) == ['left_brake', 'right_brake']
    assert np.all(positions[times <= t_f2] == 0.0)  # held through the opening
    assert np.all(positions[times > t_f2] == COMMAND)  # then in effect; bad ones ignored


def test_the_odometry_turns_as_the_offline_model_predicts(steered):
    rec = steered[0]
    stamps = np.array([stamp_ns(m.header.stamp) for m in rec.odometry])
    times = (stamps - stamps[0]) * 1e-9
    headings = np.unwrap([heading_of(m.pose.pose.orientation) for m in rec.odometry])
    inputs = OpeningInputs(deploy_altitude_m=2000.0)
    offline = solve_guided(inputs, GuidedInputs(), BrakeSchedule((0.0,), *zip(COMMAND)), GLIDE_S)
    expected = np.unwrap([offline.state(t)[2] for t in times])
    np.testing.assert_allclose(headings, expected, atol=1e-6)
    settled = times > inputs.t_f2_s + 10.0
    rate = np.polyfit(times[settled], headings[settled], 1)[0]
    rate_offline = np.polyfit(times[settled], expected[settled], 1)[0]
    assert rate == pytest.approx(rate_offline, rel=1e-6)
    assert rate > 0.1  # a right turn of more than 0.1 rad/s: the test is not vacuous
    east = np.array([m.pose.pose.position.x for m in rec.odometry])
    north = np.array([m.pose.pose.position.y for m in rec.odometry])
    ground = np.array([offline.state(t)[4:6] for t in times])
    assert np.max(np.hypot(east - ground[:, 0], north - ground[:, 1])) < 1e-3
