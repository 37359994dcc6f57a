"""The messages of one tick, built once and refilled: values copied, nothing computed.

:class:`TickMessages` holds one message per topic of
:data:`parafoil_sim.topics.TICK_TOPICS` (plus phase, clock and diagnostics). Every header
shares one ``builtin_interfaces/Time``, so every message of a tick carries the odometry's
stamp by construction. Covariances follow the message definitions (REP 145):

- ``imu``: with noise, sigma^2 on the diagonals of the angular velocity and linear
  acceleration covariances. Without noise the values are the model's truth and the
  covariances are all zeros, which Imu.msg defines as "covariance unknown". The orientation is
  the odometry's (never noisy) and its covariance is all zeros for the same reason.
- ``static_pressure``: variance sigma^2 with noise, 0 ("variance unknown") without.
- ``fix``: with noise COVARIANCE_TYPE_DIAGONAL_KNOWN, east, north, up variances on the
  diagonal (ENU, row major); without, COVARIANCE_TYPE_UNKNOWN and zeros.

Imports message packages only, no rclpy.
"""

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import FluidPressure, Imu, JointState, NavSatFix, NavSatStatus
from std_msgs.msg import Float64, String

from parafoil_sim import topics
from parafoil_sim.node.drop_session import CHILD_FRAME_ID, DropSettings, Tick
from parafoil_sim.node.health import DropStatus, STATUS_NAME

#: The joint names of ``brake_state``, in the order of ``brake_command``'s data.
BRAKE_NAMES = ('left_brake', 'right_brake')


def diagonal(variances: tuple[float, float, float]) -> list[float]:
    """A row-major 3x3 covariance with ``variances`` on the diagonal."""
    x, y, z = variances
    return [x, 0.0, 0.0, 0.0, y, 0.0, 0.0, 0.0, z]


class TickMessages:
    """One message per topic, refilled at every tick."""

    def __init__(self, hardware_id: str) -> None:
        self.stamp = Time()
        self.odometry = Odometry(child_frame_id=CHILD_FRAME_ID)
        self.velocity, self.trajectory_angle, self.opening_force = Float64(), Float64(), Float64()
        self.imu = Imu()
        self.riser_force = WrenchStamped()
        self.static_pressure = FluidPressure()
        self.fix = NavSatFix(
            status=NavSatStatus(status=NavSatStatus.STATUS_FIX, service=NavSatStatus.SERVICE_GPS)
        )
        self.brake_state = JointState(name=list(BRAKE_NAMES), position=[0.0, 0.0])
        self.clock = Clock(clock=self.stamp)
        stamped = (
            self.odometry,
            self.imu,
            self.riser_force,
            self.static_pressure,
            self.fix,
            self.brake_state,
        )
        for message in stamped:
            message.header.stamp = self.stamp  # one Time object: one stamp per tick
        self._stamped = stamped
        by_topic = {
            topics.ODOMETRY: self.odometry,
            topics.VELOCITY: self.velocity,
            topics.TRAJECTORY_ANGLE: self.trajectory_angle,
            topics.OPENING_FORCE: self.opening_force,
            topics.IMU: self.imu,
            topics.RISER_FORCE: self.riser_force,
            topics.STATIC_PRESSURE: self.static_pressure,
            topics.FIX: self.fix,
            topics.BRAKE_STATE: self.brake_state,
        }
        #: The messages in the order of topics.TICK_TOPICS.
        self.ordered = tuple(by_topic[t] for t in topics.TICK_TOPICS)
        self._hardware_id = hardware_id
        self._settings: DropSettings | None = None

    def fill(self, tick: Tick, settings: DropSettings) -> tuple:
        """Copy one tick into the messages; return them in the order of TICK_TOPICS."""
        if settings is not self._settings:
            self._configure(settings)
        sample, truth, sensors = tick.sample, tick.telemetry, tick.sensors
        self.stamp.sec, self.stamp.nanosec = divmod(tick.stamp_ns, 1_000_000_000)
        odometry = self.odometry
        pose = odometry.pose.pose
        pose.position.x, pose.position.y, pose.position.z = (
            truth.map_x_m,
            truth.map_y_m,
            sample.altitude_m,
        )
        q = pose.orientation
        q.x, q.y, q.z, q.w = truth.orientation_xyzw
        linear = odometry.twist.twist.linear  # over ground, in the child frame
        linear.x, linear.y, linear.z = (
            truth.ground_velocity_x_mps,
            truth.ground_velocity_y_mps,
            truth.ground_velocity_z_mps,
        )
        angular = odometry.twist.twist.angular  # body rates, in the child frame
        angular.x, angular.y, angular.z = (
            truth.body_rate_x_radps,
            truth.body_rate_y_radps,
            truth.body_rate_z_radps,
        )
        self.velocity.data = sample.velocity_mps
        self.trajectory_angle.data = sample.path_angle_rad
        self.opening_force.data = sample.opening_force_n
        imu = self.imu
        imu.orientation = q
        a, g = imu.linear_acceleration, imu.angular_velocity
        a.x, a.y, a.z = sensors.accel_mps2
        g.x, g.y, g.z = sensors.gyro_radps
        force = self.riser_force.wrench.force
        force.x, force.z = truth.riser_force_x_n, truth.riser_force_z_n
        self.static_pressure.fluid_pressure = sensors.static_pressure_pa
        fix = self.fix
        fix.latitude, fix.longitude, fix.altitude = (
            sensors.latitude_deg,
            sensors.longitude_deg,
            sensors.altitude_m,
        )
        position = self.brake_state.position
        position[0], position[1] = sample.left_brake, sample.right_brake
        return self.ordered

    def _configure(self, settings: DropSettings) -> None:
        # Frames and covariances: constant through a drop.
        self._settings = settings
        self.odometry.header.frame_id = settings.frame_id
        for message in self._stamped[1:-1]:
            message.header.frame_id = CHILD_FRAME_ID
        t = settings.telemetry
        noisy = t.sensor_noise
        accel = t.imu_accel_noise_mps2**2 if noisy else 0.0
        gyro = t.imu_gyro_noise_radps**2 if noisy else 0.0
        self.imu.orientation_covariance = [0.0] * 9
        self.imu.linear_acceleration_covariance = diagonal((accel, accel, accel))
        self.imu.angular_velocity_covariance = diagonal((gyro, gyro, gyro))
        self.static_pressure.variance = t.pressure_noise_pa**2 if noisy else 0.0
        horizontal = t.gnss_horizontal_noise_m**2 if noisy else 0.0
        vertical = t.gnss_vertical_noise_m**2 if noisy else 0.0
        self.fix.position_covariance = diagonal((horizontal, horizontal, vertical))
        self.fix.position_covariance_type = (
            NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN
            if noisy
            else NavSatFix.COVARIANCE_TYPE_UNKNOWN
        )

    def phase(self, phase: str) -> String:
        """A phase message."""
        return String(data=phase)

    def diagnostics(self, status: DropStatus, stamp: Time) -> DiagnosticArray:
        """The /diagnostics message of one status."""
        array = DiagnosticArray()
        array.header.stamp = stamp
        array.status = [
            DiagnosticStatus(
                level=bytes([int(status.level)]),
                name=STATUS_NAME,
                message=status.message,
                hardware_id=self._hardware_id,
                values=[KeyValue(key=k, value=v) for k, v in status.values],
            )
        ]
        return array
