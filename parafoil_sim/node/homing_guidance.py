"""``homing_guidance``: the reference guidance node, sensors in, ``brake_command`` out.

A thin shell around :class:`parafoil_sim.guidance.controller.HomingController` (the pure law
of docs/guidance.md). It reads only what a real stack reads, ``fix``, ``fix_velocity``,
``mag``, ``static_pressure`` and ``phase`` (never the truth topics), and publishes
``brake_command`` (``[left, right]``) at ``control_rate_hz``. Run it in the simulator's
namespace: ``homing_guidance --ros-args -r __ns:=/parafoil -p target_latitude_deg:=...``.
Each new drop (a phase that is not ``gliding`` after one that was, or the first) starts a
fresh controller.
"""

import dataclasses
import sys
from typing import Any, Optional

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from parafoil_sim import topics
from parafoil_sim.cli import UsageError
from parafoil_sim.guidance.controller import CONTROL_RATE_SPEC, HomingController
from parafoil_sim.guidance.homing import GAIN_SPECS, HomingGains
from parafoil_sim.guidance.navigation import (
    GLIDING,
    NavigationSettings,
    SensorGate,
    TRIM_ANGLE_OF_ATTACK_SPEC,
)
from parafoil_sim.model.parameters import InputError, InputSpec
from parafoil_sim.node.parameters import numeric_declaration
from parafoil_sim.ros_parameters import declare_parameters
from parafoil_sim.ros_runner import Program, run
from parafoil_sim.sensors.settings import (
    DEPLOY_LATITUDE_DEFAULT_DEG,
    DEPLOY_LONGITUDE_DEFAULT_DEG,
    TARGET_SPECS_BY_NAME,
    TELEMETRY_SPECS_BY_NAME,
)

NODE_NAME = 'homing_guidance'
#: The warning about ignored sensor samples: at most one per this many seconds, with counts.
WARN_PERIOD_S = 1.0

#: The target (by default the simulator's default deploy point, with the simulator's bound
#: on a landing target), the local magnetic field and the control rate; with the law's gains,
#: every parameter of the node.
SETTING_SPECS: tuple[InputSpec, ...] = (
    dataclasses.replace(
        TARGET_SPECS_BY_NAME['target_latitude_deg'],
        default=DEPLOY_LATITUDE_DEFAULT_DEG,
        description='latitude of the target',
    ),
    dataclasses.replace(
        TARGET_SPECS_BY_NAME['target_longitude_deg'],
        default=DEPLOY_LONGITUDE_DEFAULT_DEG,
        description='longitude of the target',
    ),
    InputSpec('target_altitude_m', 0.0, -500.0, 9000.0, 'm', 'elevation of the target'),
    # the local field as the simulator's (one spec each: the stack is told the field the
    # simulated magnetometer reads, as a real one takes it from a magnetic model)
    TELEMETRY_SPECS_BY_NAME['magnetic_declination_deg'],
    TELEMETRY_SPECS_BY_NAME['magnetic_inclination_deg'],
    TRIM_ANGLE_OF_ATTACK_SPEC,  # the rigid body's compass levelling (docs/guidance.md)
    CONTROL_RATE_SPEC,  # the offline tools' bound; read at start (its timer), read only
)
#: Parameters read once, at start: a change at run time is refused (rclpy's read-only reason).
READ_ONLY = frozenset({CONTROL_RATE_SPEC.name})
PARAMETER_SPECS: tuple[InputSpec, ...] = SETTING_SPECS + GAIN_SPECS
PARAMETERS_BY_NAME: dict[str, InputSpec] = {s.name: s for s in PARAMETER_SPECS}


def _seconds(stamp: Any) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


class HomingGuidanceNode(Node):
    """Subscribes the sensors, runs the controller on a timer, publishes the brakes."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        declare_parameters(
            self,
            [numeric_declaration(spec, spec.name in READ_ONLY) for spec in PARAMETER_SPECS],
            NODE_NAME,
        )
        self.add_on_set_parameters_callback(self._on_set)
        self._check_start_values()
        self._gate = SensorGate()  # the last believed sample of each sensor (issue 28)
        self._phase: Optional[str] = None
        self._controller = self._new_controller()
        data, latched = (
            topics.qos_profile(topics.QosKind.DATA),
            topics.qos_profile(topics.QosKind.LATCHED),
        )
        for topic, keep in (
            (topics.FIX, self._on_fix),
            (topics.FIX_VELOCITY, self._on_fix_velocity),
            (topics.MAG, self._on_mag),
            (topics.STATIC_PRESSURE, self._on_static_pressure),
        ):
            self.create_subscription(topic.message_class(), topic.name, keep, data)
        self.create_subscription(
            topics.PHASE.message_class(), topics.PHASE.name, self._on_phase, latched
        )
        self._publisher = self.create_publisher(
            topics.BRAKE_COMMAND.message_class(), topics.BRAKE_COMMAND.name, data
        )
        rate = self.get_parameter('control_rate_hz').value
        self.create_timer(1.0 / rate, self._on_tick)
        self.create_timer(WARN_PERIOD_S, self._warn_ignored)

    def _value(self, name: str) -> float:
        return float(self.get_parameter(name).value)

    def _check_start_values(self) -> None:
        for spec in PARAMETER_SPECS:
            try:
                spec.check(self._value(spec.name))
            except InputError as error:
                raise UsageError(str(error)) from None

    def _on_set(self, parameters: list[Parameter]) -> SetParametersResult:
        for parameter in parameters:
            spec = PARAMETERS_BY_NAME.get(parameter.name)
            if spec is not None:
                try:
                    spec.check(parameter.value)
                except InputError as error:
                    return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    def _new_controller(self) -> HomingController:
        settings = NavigationSettings(
            target_latitude_deg=self._value('target_latitude_deg'),
            target_longitude_deg=self._value('target_longitude_deg'),
            target_altitude_m=self._value('target_altitude_m'),
            magnetic_declination_deg=self._value('magnetic_declination_deg'),
            magnetic_inclination_deg=self._value('magnetic_inclination_deg'),
            trim_angle_of_attack_deg=self._value(TRIM_ANGLE_OF_ATTACK_SPEC.name),
        )
        gains = HomingGains(**{spec.name: self._value(spec.name) for spec in GAIN_SPECS})
        return HomingController(settings, gains)

    # Each sample is checked and kept or counted here, nothing logged (a flood of bad
    # samples costs what good ones do); _warn_ignored says once a period what was ignored.
    def _on_fix(self, message: Any) -> None:
        self._gate.offer_fix(
            _seconds(message.header.stamp),
            message.status.status,
            message.latitude,
            message.longitude,
            message.altitude,
        )

    def _on_fix_velocity(self, message: Any) -> None:
        v = message.twist.twist.linear
        self._gate.offer_velocity(v.x, v.y, v.z)

    def _on_mag(self, message: Any) -> None:
        b = message.magnetic_field
        self._gate.offer_field(b.x, b.y, b.z)

    def _on_static_pressure(self, message: Any) -> None:
        self._gate.offer_pressure(message.fluid_pressure)

    def _warn_ignored(self) -> None:
        warning = self._gate.take_warning()
        if warning is not None:
            self.get_logger().warning(warning)

    def _on_phase(self, message: Any) -> None:
        if message.data != GLIDING and self._phase == GLIDING or self._phase is None:
            self._controller = self._new_controller()  # a new drop, or the first
        self._phase = message.data

    def _on_tick(self) -> None:
        readings = None if self._phase is None else self._gate.readings(self._phase)
        if readings is None:
            return
        command = self._controller.update(readings)
        for notice in self._controller.take_notices():
            self.get_logger().info(notice)
        message = topics.BRAKE_COMMAND.message_class()()
        message.data = [float(command.left), float(command.right)]
        self._publisher.publish(message)


USAGE = """usage: homing_guidance [-h] [--ros-args [-r __ns:=/parafoil] [-p NAME:=VALUE] ...]

The reference guidance node (docs/guidance.md): reads fix, fix_velocity, mag, static_pressure
and phase in its namespace, publishes brake_command at control_rate_hz to bring the load to
the target (target_latitude_deg, target_longitude_deg). SIGINT or SIGTERM stop it. Exit
status 0, or 2 for a bad or unknown parameter. control_rate_hz is read at start."""


def help_text() -> str:
    """``--help``: the usage, then every parameter with its default, meaning and bound."""
    lines = [USAGE, '', 'parameters:']
    for spec in PARAMETER_SPECS:
        read_only = ' (read at start)' if spec.name in READ_ONLY else ''
        lines.append(
            f'  {spec.name} = {spec.default:g}: {spec.description}, '
            f'{spec.with_unit(spec.bound_text())}{read_only}'
        )
    return '\n'.join(lines)


PROGRAM = Program(NODE_NAME, build=lambda stop: HomingGuidanceNode(), help_text=help_text)


def main(args: Optional[list[str]] = None) -> int:
    """Run the node until SIGINT or SIGTERM; exit 0 (2 for bad input at start)."""
    return run(PROGRAM, args)


if __name__ == '__main__':
    sys.exit(main())
