"""Out of process: the installed homing_guidance fed bad sensor samples (issue 28 item 4).

The test is the simulator: it publishes ``phase`` (gliding), ``fix``, ``fix_velocity``,
``mag`` and ``static_pressure`` itself. Between good samples it sends what killed the node or
blinded it for the rest of the drop (0 Pa and -100 Pa, NaN and 1e308 velocities, NaN fields,
a NO_FIX fix at (0, 0)), each acknowledged by the node's reader before the next. The node
must keep running, publish only finite commands in [0, 1], steer on the good samples that
follow (the command follows them), and its warnings must count every bad sample by reason.
"""

import math
import os
import re
import signal
import subprocess
import time

from geometry_msgs.msg import TwistWithCovarianceStamped
from node_helpers import Graph
import pytest
from rclpy.duration import Duration
from sensor_msgs.msg import FluidPressure, MagneticField, NavSatFix, NavSatStatus
from std_msgs.msg import Float64MultiArray, String
from suite_groups import ROS_GRAPH

from parafoil_sim import topics
from parafoil_sim.guidance.navigation import SampleRefusal
from parafoil_sim.model.atmosphere import pressure_pa

pytestmark = ROS_GRAPH

NS = '/homing_bad'
TARGET = (47.397742, 8.545594)
#: (sensor, sample, reason): the attack's samples, two of each.
BAD = (
    ('pressure', 0.0, SampleRefusal.PRESSURE),
    ('pressure', -100.0, SampleRefusal.PRESSURE),
    ('velocity', (math.nan, math.nan, math.nan), SampleRefusal.VELOCITY),
    ('velocity', (1e308, 0.0, -4.0), SampleRefusal.VELOCITY),
    ('field', (math.nan, 0.0, -4e-5), SampleRefusal.FIELD),
    ('field', (math.nan, math.nan, math.nan), SampleRefusal.FIELD),
    ('fix', (NavSatStatus.STATUS_NO_FIX, 0.0, 0.0), SampleRefusal.NO_FIX),
    ('fix', (NavSatStatus.STATUS_NO_FIX, 0.0, 0.0), SampleRefusal.NO_FIX),
)
SO_FAR = re.compile(r'ignored: \d+ sensor samples .*; (\d+) so far')


class Sensors:
    """The test's publishers of the four sensor topics and the phase, in ``NS``."""

    def __init__(self, graph: Graph) -> None:
        node, data = graph.node, topics.qos_profile(topics.QosKind.DATA)
        self.graph = graph
        self.fix = node.create_publisher(NavSatFix, f'{NS}/fix', data)
        self.velocity = node.create_publisher(
            TwistWithCovarianceStamped, f'{NS}/fix_velocity', data
        )
        self.field = node.create_publisher(MagneticField, f'{NS}/mag', data)
        self.pressure = node.create_publisher(FluidPressure, f'{NS}/static_pressure', data)
        self.phase = node.create_publisher(
            String, f'{NS}/phase', topics.qos_profile(topics.QosKind.LATCHED)
        )
        self.commands: list = []
        node.create_subscription(
            Float64MultiArray, f'{NS}/brake_command', lambda m: self.commands.append(list(m.data)),
            data,
        )  # fmt: skip

    def send(self, publisher, message) -> None:
        publisher.publish(message)
        assert publisher.wait_for_all_acked(Duration(seconds=5.0))  # one at a time, each taken

    def good(self, heading_east: bool) -> None:
        """A good sample of each sensor: 600 m up, gliding east or west at 10 m/s."""
        now = self.graph.node.get_clock().now().to_msg()
        fix = NavSatFix(latitude=TARGET[0] + 0.003, longitude=TARGET[1], altitude=600.0)
        fix.header.stamp = now
        fix.status.status = NavSatStatus.STATUS_FIX
        self.send(self.fix, fix)
        self.send(self.velocity, self.velocity_message((10.0 if heading_east else -10.0, 0, -4)))
        # the field (24 uT north, 41 uT down) in the body of a level canopy flying east or west
        field = (0.0, 2.4e-5, -4.1e-5) if heading_east else (0.0, -2.4e-5, -4.1e-5)
        self.send(self.field, self.field_message(field))
        self.send(self.pressure, FluidPressure(fluid_pressure=float(pressure_pa(600.0))))

    def velocity_message(self, v) -> TwistWithCovarianceStamped:
        message = TwistWithCovarianceStamped()
        message.twist.twist.linear.x, message.twist.twist.linear.y = float(v[0]), float(v[1])
        message.twist.twist.linear.z = float(v[2])
        return message

    def field_message(self, b) -> MagneticField:
        message = MagneticField()
        f = message.magnetic_field
        f.x, f.y, f.z = (float(x) for x in b)
        return message

    def bad(self, sensor: str, sample) -> None:
        if sensor == 'pressure':
            self.send(self.pressure, FluidPressure(fluid_pressure=sample))
        elif sensor == 'velocity':
            self.send(self.velocity, self.velocity_message(sample))
        elif sensor == 'field':
            self.send(self.field, self.field_message(sample))
        else:
            status, lat, lon = sample
            fix = NavSatFix(latitude=lat, longitude=lon, altitude=0.0)
            fix.header.stamp = self.graph.node.get_clock().now().to_msg()
            fix.status.status = status
            self.send(self.fix, fix)

    def wait_commands(self, count: int, timeout_s: float = 20.0) -> list:
        start = len(self.commands)
        assert self.graph.spin_until(lambda: len(self.commands) >= start + count, timeout_s)
        return self.commands[start:]


@pytest.fixture
def guidance(venv_bin, tmp_path):
    log = tmp_path / 'homing_guidance.err'
    with open(log, 'wb') as err:
        process = subprocess.Popen(
            [os.path.join(venv_bin, 'homing_guidance'), '--ros-args', '-r', f'__ns:={NS}',
             '-p', f'target_latitude_deg:={TARGET[0]!r}',
             '-p', f'target_longitude_deg:={TARGET[1]!r}', '-p', 'control_rate_hz:=20.0'],
            stdout=subprocess.DEVNULL, stderr=err,
        )  # fmt: skip
    yield process, log
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
        assert process.wait(timeout=10.0) == 0
    assert 'Traceback' not in log.read_text()


def finite_brakes(commands: list) -> bool:
    return all(
        len(c) == 2 and all(math.isfinite(v) and 0.0 <= v <= 1.0 for v in c) for c in commands
    )


def test_bad_samples_are_ignored_counted_and_the_guidance_steers_on_good_ones(guidance):
    process, log = guidance
    graph = Graph('homing_bad')
    try:
        sensors = Sensors(graph)
        publishers = (sensors.fix, sensors.velocity, sensors.field, sensors.pressure)
        assert graph.spin_until(
            lambda: (
                all(p.get_subscription_count() > 0 for p in publishers)
                and sensors.phase.get_subscription_count() > 0
            ),
            60.0,
        ), log.read_text()
        sensors.send(sensors.phase, String(data='gliding'))
        sensors.good(heading_east=True)
        east = sensors.wait_commands(5)
        assert finite_brakes(east)
        for sensor, sample, _ in BAD:
            sensors.bad(sensor, sample)
            assert finite_brakes(sensors.wait_commands(2))
            assert process.poll() is None, log.read_text()
        # good samples again, flying the other way: the command follows them, finitely
        sensors.good(heading_east=False)
        sensors.wait_commands(3)  # those computed before the last good sample arrived
        west = sensors.wait_commands(5)
        assert finite_brakes(west)
        assert west[-1] != east[-1]  # the law steers on the new samples, not the old ones
        # every bad sample counted in the warnings, by reason (one warning a second)
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            so_far = [int(n) for n in SO_FAR.findall(log.read_text())]
            if so_far and so_far[-1] == len(BAD):
                break
            graph.spin_until(lambda: False, 0.2)  # spin while the node's next warning is due
        text = log.read_text()
        assert so_far and so_far[-1] == len(BAD), text
        for reason in SampleRefusal:
            expected = sum(1 for _, _, r in BAD if r is reason)
            said = sum(int(n) for n in re.findall(rf'(\d+) {re.escape(reason.value)}', text))
            assert said == expected, (reason, text)
        warnings = len(SO_FAR.findall(text))
        assert 1 <= warnings <= len(BAD)  # throttled: at most one a second, with counts
        assert process.poll() is None
    finally:
        graph.close()
