"""Out of process: the gyro of ``imu`` against the orientation the node itself publishes.

The body rate of a frame whose orientation is the unit quaternion q (body in map) is
``omega = 2 vec(q* dq/dt)``, in the body frame: an identity of the rotation group that shares
no code with the model's Euler-rate formulas (model/kinematics.py). Over a drop that turns
right, then left, then flies straight (commands on ``brake_command``), each component of
``imu.angular_velocity`` must equal it, dq/dt by central differences of ``imu.orientation``
between neighbouring ticks (at most 40 ms of simulated time apart), to 1e-3 rad/s, away from
the ticks where a command takes effect or the opening's stage changes (t_f1, t_f2: the rates
jump there),
noise off. Issue 28 item 9: with the roll and yaw rates'
signs flipped every other test passed.
"""

import signal

from node_helpers import DATA_QOS, node_in, stamp_ns, watching
import numpy as np
import pytest
from rclpy.duration import Duration
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import Float64MultiArray
from suite_groups import ROS_GRAPH

from parafoil_sim import topics
from parafoil_sim.model.parameters import OpeningInputs

pytestmark = ROS_GRAPH

NS = '/gyro'
NODE = f'{NS}/parafoil_opening'
#: Simulated seconds per wall second, and ticks per wall second: a tick every 20 ms of
#: simulated time (the spacing the differences below are taken over), 15 s of wall time for
#: the drop's 60 s glide.
RTF = 4.0
RATE_HZ = 200.0
GLIDE_S = 60.0  # the three holds (30 s) and the latency of each command, with room
#: Commands sent after full open, each once its predecessor is in effect: right, left, none.
COMMANDS = ((0.0, 0.7), (0.7, 0.0), (0.0, 0.0))
#: Simulated seconds each command is held before the next is sent.
HOLD_S = 10.0
#: The docs' and the issue's tolerance on the gyro, rad/s.
TOLERANCE_RADPS = 1e-3
#: Longest step of simulated time a difference is taken over, s: the three-point difference's
#: error is about h1 h2 |d3q/dt3| / 6, 2e-4 rad/s at most with steps to 70 ms (one run at 40 ms
#: nominal); a loaded machine spaces some ticks wider (the node is paced by the wall clock).
MAX_STEP_S = 0.04


def quaternion_rate_radps(times_s: np.ndarray, q_xyzw: np.ndarray) -> np.ndarray:
    """``2 vec(q* dq/dt)`` at the inner samples; rows (x, y, z).

    dq/dt by the three-point difference on unequal steps (second order: the ticks of a node
    paced by the wall clock are not evenly spaced in simulated time), h1 and h2 the steps
    before and after: ``(-h2/(h1 (h1+h2)) q0 + (h2-h1)/(h1 h2) q1 + h1/(h2 (h1+h2)) q2``.
    """
    q = q_xyzw.copy()
    for i in range(1, len(q)):  # q and -q are one rotation: keep the sequence continuous
        if np.dot(q[i], q[i - 1]) < 0.0:
            q[i] = -q[i]
    h1 = (times_s[1:-1] - times_s[:-2])[:, None]
    h2 = (times_s[2:] - times_s[1:-1])[:, None]
    dq = (
        -h2 / (h1 * (h1 + h2)) * q[:-2]
        + (h2 - h1) / (h1 * h2) * q[1:-1]
        + h1 / (h2 * (h1 + h2)) * q[2:]
    )
    x, y, z, w = (q[1:-1, k] for k in range(4))
    dx, dy, dz, dw = (dq[:, k] for k in range(4))
    # vector part of conj(q) * dq, conj(q) = (-x, -y, -z, w)
    vx = w * dx - x * dw - y * dz + z * dy
    vy = w * dy - y * dw - z * dx + x * dz
    vz = w * dz - z * dw - x * dy + y * dx
    return 2.0 * np.column_stack((vx, vy, vz))


@pytest.fixture(scope='module')
def node(venv_bin, tmp_path_factory):
    with node_in(venv_bin, tmp_path_factory.mktemp('gyro'), NS, signal.SIGINT) as process:
        process.wait_ready(300.0)  # a fresh numba cache (run_mutants.py) takes minutes
        yield process


@pytest.fixture(scope='module')
def turned(node):
    with watching(NS, 'gyro_test') as graph:
        rec = graph.recording
        imus: list = []
        brakes: list = []
        graph.node.create_subscription(Imu, f'{NS}/imu', imus.append, DATA_QOS)
        graph.node.create_subscription(JointState, f'{NS}/brake_state', brakes.append, DATA_QOS)
        publisher = graph.node.create_publisher(
            Float64MultiArray, f'{NS}/brake_command', topics.qos_profile(topics.BRAKE_COMMAND.qos)
        )
        assert graph.spin_until(lambda: publisher.get_subscription_count() > 0, 10.0)
        result = graph.set_parameters(
            NODE,
            real_time_factor=RTF,
            update_rate_hz=RATE_HZ,
            glide_duration_s=GLIDE_S,
            deploy_altitude_m=2000.0,
            sensor_noise=False,
        )
        assert result.result.successful, result.result.reason
        reply = graph.trigger(f'{NS}/deploy')
        assert reply.success, reply.message
        assert graph.spin_until(lambda: 'gliding' in rec.phases, 30.0), rec.phases
        for command in COMMANDS:
            start = len(brakes)
            publisher.publish(Float64MultiArray(data=list(command)))
            assert publisher.wait_for_all_acked(Duration(seconds=5.0))
            # in effect (full open passed), then held for HOLD_S of simulated time
            assert graph.spin_until(
                lambda c=command, s=start: brakes[s:] and tuple(brakes[-1].position) == c, 20.0
            ), command
            since = stamp_ns(brakes[-1].header.stamp)
            assert graph.spin_until(
                lambda s=since: stamp_ns(brakes[-1].header.stamp) - s > HOLD_S * 1e9, 30.0
            )
        # the three holds flown: the rest of the glide would be more of the straight one
        assert graph.trigger(f'{NS}/abort').success
        assert graph.spin_until(lambda: rec.phases[-1:] == ['aborted'], 30.0), rec.phases
        assert graph.spin_until(lambda: len(brakes) == len(imus) and imus, 10.0)
        yield imus, brakes


def test_the_gyro_is_the_rate_of_the_published_orientation(turned):
    imus, brakes = turned
    times = np.array([stamp_ns(m.header.stamp) for m in imus]) * 1e-9
    assert np.all(np.diff(times) > 0.0)  # every tick, in order (reliable, deep enough)
    assert [stamp_ns(m.header.stamp) for m in brakes] == [stamp_ns(m.header.stamp) for m in imus]
    q = np.array([[m.orientation.x, m.orientation.y, m.orientation.z, m.orientation.w]
                  for m in imus])  # fmt: skip
    gyro = np.array([[m.angular_velocity.x, m.angular_velocity.y, m.angular_velocity.z]
                     for m in imus])  # fmt: skip
    position = np.array([list(m.position) for m in brakes])
    # the rates jump where a command takes effect and where the opening's stage changes (t_f1
    # and t_f2: the first command, sent once `gliding` is seen, takes effect at t_f2 only when
    # it arrives in time; on a loaded machine it came ticks later and the jump at t_f2, 6.6e-3
    # rad/s in pitch, was left in): a difference over such a pair of ticks is no derivative
    steps = np.flatnonzero(np.any(np.diff(position, axis=0) != 0.0, axis=1))
    assert len(steps) == len(COMMANDS)  # right, left, straight: each took effect once
    opening = OpeningInputs(deploy_altitude_m=2000.0)
    for t_stage in (opening.t_f1_s, opening.t_f2_s):
        steps = [*steps, int(np.searchsorted(times, times[0] + t_stage)) - 1]
    keep = np.ones(len(imus) - 2, dtype=bool)  # the inner samples 1 .. n-2
    for step in steps:  # the jump is between samples step and step + 1
        keep[max(step - 2, 0) : step + 2] = False
    steps_s = np.diff(times)
    keep &= (steps_s[:-1] <= MAX_STEP_S) & (steps_s[1:] <= MAX_STEP_S)
    assert keep.mean() > 0.5, f'{keep.mean():.0%} of the ticks 40 ms or less apart'
    expected = quaternion_rate_radps(times, q)
    measured = gyro[1:-1]
    for axis, name in enumerate('xyz'):
        error = np.max(np.abs(measured[keep, axis] - expected[keep, axis]))
        assert error < TOLERANCE_RADPS, f'angular_velocity.{name}: {error:.2e} rad/s off'
    # the drop turned both ways, fast enough that a wrong sign would be seen
    yaw = expected[keep, 2]
    assert yaw.max() > 0.05 and yaw.min() < -0.05
    roll = np.abs(expected[keep, 0])
    assert roll.max() > 0.02
