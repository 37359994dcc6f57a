"""``homing_guidance``: the reference guidance node, sensors in, ``brake_command`` out.

A thin shell around :class:`parafoil_sim.guidance.controller.HomingController` (the pure law
of docs/guidance.md). It reads only what a real stack reads, ``fix``, ``fix_velocity``,
``mag``, ``static_pressure`` and ``phase`` (never the truth topics), and publishes
``brake_command`` (``[left, right]``) at ``control_rate_hz``. Run it in the simulator's
namespace: ``homing_guidance --ros-args -r __ns:=/parafoil -p target_latitude_deg:=...``.
Each new drop (a phase that is not ``gliding`` after one that was, or the first) starts a
fresh controller.
"""

import signal
import sys
import threading
from typing import Any, Optional

from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import NameValidationException, ParameterException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.signals import SignalHandlerOptions

from parafoil_sim import topics
from parafoil_sim.cli import ExitStatus, UsageError
from parafoil_sim.guidance.controller import HomingController
from parafoil_sim.guidance.homing import GAIN_SPECS, HomingGains
from parafoil_sim.guidance.navigation import GLIDING, NavigationSettings, SensorGate
from parafoil_sim.model.parameters import InputError, InputSpec
from parafoil_sim.model.telemetry import TELEMETRY_SPECS_BY_NAME
from parafoil_sim.node.parameters import numeric_descriptor
from parafoil_sim.ros_compat import (
    ensure_environment,
    fast_executor,
    own_arguments,
    ros_context,
    start_error,
    START_ERRORS,
)

NODE_NAME = 'homing_guidance'
SPIN_TIMEOUT_S = 0.1
#: The warning about ignored sensor samples: at most one per this many seconds, with counts.
WARN_PERIOD_S = 1.0

#: The target, the local magnetic field and the control rate; with the law's gains, every
#: parameter of the node.
SETTING_SPECS: tuple[InputSpec, ...] = (
    InputSpec('target_latitude_deg', 47.397742, -90.0, 90.0, 'deg', 'latitude of the target',
              lower_open=True, upper_open=True),
    InputSpec('target_longitude_deg', 8.545594, -180.0, 180.0, 'deg', 'longitude of the target'),
    InputSpec('target_altitude_m', 0.0, -500.0, 9000.0, 'm', 'elevation of the target'),
    # the local field as the simulator's (one spec each: the stack is told the field the
    # simulated magnetometer reads, as a real one takes it from a magnetic model)
    TELEMETRY_SPECS_BY_NAME['magnetic_declination_deg'],
    TELEMETRY_SPECS_BY_NAME['magnetic_inclination_deg'],
    InputSpec('control_rate_hz', 10.0, 1.0, 100.0, 'Hz', 'rate of brake_command'),
)  # fmt: skip
PARAMETER_SPECS: tuple[InputSpec, ...] = SETTING_SPECS + GAIN_SPECS
PARAMETERS_BY_NAME: dict[str, InputSpec] = {s.name: s for s in PARAMETER_SPECS}


def _seconds(stamp: Any) -> float:
    return stamp.sec + 1e-9 * stamp.nanosec


class HomingGuidanceNode(Node):
    """Subscribes the sensors, runs the controller on a timer, publishes the brakes."""

    def __init__(self) -> None:
        super().__init__(NODE_NAME)
        for spec in PARAMETER_SPECS:
            self.declare_parameter(spec.name, float(spec.default), numeric_descriptor(spec))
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
status 0, or 2 for a bad parameter."""


def main(args: Optional[list[str]] = None) -> int:
    """Run the node until SIGINT or SIGTERM; exit 0 (2 for bad input at start)."""
    argv = list(sys.argv if args is None else args)
    ensure_environment()
    try:
        own = own_arguments(argv)
    except UsageError as error:
        print(f'homing_guidance: {error}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    if own in (['-h'], ['--help']):
        print(USAGE)
        print('\nparameters:')
        for spec in PARAMETER_SPECS:
            print(f'  {spec.name} = {spec.default:g}: {spec.description}, '
                  f'{spec.with_unit(spec.bound_text())}')  # fmt: skip
        return ExitStatus.OK
    if own:
        print(f'homing_guidance: unknown argument {own[0]!r}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    try:
        with ros_context(argv, signal_handler_options=SignalHandlerOptions.NO):
            try:
                node = HomingGuidanceNode()
            except (ParameterException, NameValidationException, *START_ERRORS) as error:
                raise UsageError(start_error(error)) from None
            executor = fast_executor()
            executor.add_node(node)
            try:
                while not stop.is_set():
                    executor.spin_once(timeout_sec=SPIN_TIMEOUT_S)
            finally:
                executor.shutdown()
                node.destroy_node()
    except UsageError as error:
        print(f'homing_guidance: {error}', file=sys.stderr)
        return ExitStatus.BAD_INPUT
    finally:
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, signal.SIG_IGN)
    return ExitStatus.OK


if __name__ == '__main__':
    sys.exit(main())
