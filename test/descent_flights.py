"""Test helper: drops flown by the installed opening_node, steered and recorded (no tests here).

:class:`Pilot` is the test's graph beside one installed ``opening_node``: it deploys with
parameters (``deploy_with_parameters``), reads the node's simulated time from the odometry's
stamps (a stamp less the drop's first, docs/node.md "Stamps"), commands each row of a brake
schedule on ``brake_command`` at the first tick it sees at or after the row's time, and waits
for the end of the drop (phase ``idle`` and the odometry at ``t_f2 + glide_duration_s``).
With ``record_to`` the installed ``recorder`` records the drop (started before the deploy and
ready, stopped after the end with SIGINT: a finished file). What the drop flew comes back as
:class:`Flown`: the brakes as they acted (:func:`parafoil_sim.calibration.flight_log.
acting_brakes` on the node's ``brake_state``: a command acts from the tick before the one
that first shows it) and the last odometry.
"""

from dataclasses import dataclass
import math
import os
from pathlib import Path
import signal
import subprocess
from typing import Any, Optional, Sequence

from nav_msgs.msg import Odometry
from node_helpers import DATA_QOS, Graph, PHASE_QOS, stamp_ns
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from parafoil_sim import topics
from parafoil_sim.calibration.flight_log import acting_brakes
from parafoil_sim.model.guided import BrakeSchedule
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.node.services import DEPLOY_WITH_PARAMETERS

#: What the fit reads (fix, velocity, IMU, brakes, phase) and the truth (odometry).
RECORDED = (
    topics.FIX,
    topics.FIX_VELOCITY,
    topics.IMU,
    topics.BRAKE_STATE,
    topics.PHASE,
    topics.ODOMETRY,
)


@dataclass(frozen=True)
class Flown:
    """One drop as flown: its recording (or None), the brakes as they acted, its end."""

    recording: Optional[Path]
    brakes: BrakeSchedule  # times in simulated seconds from deploy
    end_enu_m: tuple[float, float, float]  # the last odometry: east, north, altitude
    end_time_s: float
    ticks: int  # brake_state messages received, one a tick


class Recorder:
    """The installed ``recorder`` in ``ns``, recording :data:`RECORDED` to ``output_dir``."""

    def __init__(self, venv_bin: str, ns: str, output_dir: Path) -> None:
        self.output_dir = output_dir
        self.log = output_dir.parent / f'{output_dir.name}.log'
        names = ','.join(t.name for t in RECORDED)
        types = ','.join(t.type_name for t in RECORDED)
        command = [os.path.join(venv_bin, 'recorder'), '--ros-args', '-r', f'__ns:={ns}']
        command += ['-p', f'output_dir:={output_dir}', '-p', 'fsync:=false']
        command += ['-p', f'topics:=[{names}]', '-p', f'types:=[{types}]']
        with open(self.log, 'w') as out:
            self.process = subprocess.Popen(command, stdout=out, stderr=subprocess.STDOUT)

    def ready(self) -> bool:
        assert self.process.poll() is None, self.log.read_text()
        return any(line.startswith('ready:') for line in self.log.read_text().splitlines())

    def finish(self) -> Path:
        """Stop it with SIGINT (exit 0: the file finished) and return its one file."""
        self.process.send_signal(signal.SIGINT)
        assert self.process.wait(timeout=30.0) == 0, self.log.read_text()
        files = sorted(self.output_dir.glob('*.mcap'))
        assert len(files) == 1, files
        return files[0]

    def kill(self) -> None:
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait(timeout=5.0)


class Pilot:
    """The test's graph beside the node in ``ns``: deploy, steer, follow, record."""

    def __init__(self, ns: str, name: str) -> None:
        self.ns = ns
        self.graph = Graph(name)
        node = self.graph.node
        self.odometry: list[Odometry] = []
        self.brake_states: list[JointState] = []
        self.phases: list[str] = []
        node.create_subscription(Odometry, f'{ns}/odometry', self.odometry.append, DATA_QOS)
        node.create_subscription(
            JointState, f'{ns}/brake_state', self.brake_states.append, DATA_QOS
        )
        node.create_subscription(
            String, f'{ns}/phase', lambda m: self.phases.append(m.data), PHASE_QOS
        )
        self.brake_command = node.create_publisher(
            Float64MultiArray, f'{ns}/brake_command', topics.qos_profile(topics.BRAKE_COMMAND.qos)
        )
        subscriptions = list(node.subscriptions)
        assert self.graph.spin_until(
            lambda: (
                self.phases
                and self.brake_command.get_subscription_count() > 0
                and all(s.get_publisher_count() > 0 for s in subscriptions)
            ),
            30.0,
        ), "the node's topics were not matched"

    def close(self) -> None:
        self.graph.close()

    def deploy(self, **values: Any) -> None:
        """``deploy_with_parameters``: the values and the deploy in one call."""
        request = SetParametersAtomically.Request(
            parameters=[Parameter(n, value=v).to_parameter_msg() for n, v in values.items()]
        )
        reply = self.graph.call(
            SetParametersAtomically, f'{self.ns}/{DEPLOY_WITH_PARAMETERS}', request
        )
        assert reply.result.successful, reply.result.reason

    def _time_s(self) -> float:
        """Simulated time of the last odometry received, s (-inf before the first)."""
        if not self.odometry:
            return -math.inf
        epoch = stamp_ns(self.odometry[0].header.stamp)
        return (stamp_ns(self.odometry[-1].header.stamp) - epoch) * 1e-9

    def fly(
        self,
        schedule: Sequence[tuple[float, float, float]],
        inputs: OpeningInputs,
        glide_s: float,
        record_to: Optional[tuple[str, Path]] = None,
        timeout_s: float = 120.0,
        **values: Any,
    ) -> Flown:
        """Deploy with ``values`` (``glide_duration_s`` ``glide_s``) and fly ``schedule``.

        ``inputs`` are the drop's model inputs (its t_f2 and deploy altitude); ``record_to``
        is ``(venv_bin, output_dir)`` to record the drop.
        """
        graph = self.graph
        assert graph.spin_until(lambda: self.phases[-1:] == ['idle'], 30.0), self.phases
        recorder = None
        if record_to is not None:
            recorder = Recorder(record_to[0], self.ns, record_to[1])
        try:
            if recorder is not None:
                assert graph.spin_until(recorder.ready, 60.0), recorder.log.read_text()
            del self.odometry[:], self.brake_states[:], self.phases[:]
            self.deploy(glide_duration_s=glide_s, **values)
            assert graph.spin_until(lambda: self.odometry, 10.0), 'no odometry after deploy'
            first = self.odometry[0].pose.pose.position
            # the drop's first message is its state at t = 0: the deploy point
            assert (first.x, first.y, first.z) == (0.0, 0.0, inputs.deploy_altitude_m), first
            for t_s, left, right in sorted(schedule):
                assert graph.spin_until(lambda t=t_s: self._time_s() >= t, timeout_s), t_s
                self.brake_command.publish(Float64MultiArray(data=[left, right]))
            end_s = inputs.t_f2_s + glide_s
            assert graph.spin_until(
                lambda: 'idle' in self.phases and self._time_s() >= end_s - 1e-6, timeout_s
            ), (self.phases, self._time_s())
            last_ns = stamp_ns(self.odometry[-1].header.stamp)
            # the last tick's brake_state too
            assert graph.spin_until(
                lambda: stamp_ns(self.brake_states[-1].header.stamp) >= last_ns, 10.0
            )
            recording = recorder.finish() if recorder is not None else None
        finally:
            if recorder is not None:
                recorder.kill()
        last = self.odometry[-1].pose.pose.position
        return Flown(
            recording,
            self._acting_brakes(),
            (last.x, last.y, last.z),
            self._time_s(),
            len(self.brake_states),
        )

    def _acting_brakes(self) -> BrakeSchedule:
        """The drop's brakes as they acted, in simulated seconds from deploy.

        The ticks are those of either stream (a message lost on one is rarely lost on
        both); a tick without its brake_state holds the brakes of the one before.
        """
        epoch = stamp_ns(self.odometry[0].header.stamp)
        shown = {stamp_ns(m.header.stamp): tuple(m.position) for m in self.brake_states}
        ticks = sorted(set(shown) | {stamp_ns(m.header.stamp) for m in self.odometry})
        held, series = (0.0, 0.0), []
        for tick in ticks:
            held = shown.get(tick, held)
            series.append(held)
        times_s, values = acting_brakes([(t - epoch) * 1e-9 for t in ticks], series)
        keep = [0] + [k for k in range(1, len(values)) if tuple(values[k]) != tuple(values[k - 1])]
        return BrakeSchedule(times_s[keep], values[keep, 0], values[keep, 1])
