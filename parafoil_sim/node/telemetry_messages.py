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
- ``fix_velocity`` (frame ``map``, ENU): with noise sigma^2 on the diagonal of the linear
  part of the 6x6 covariance, zeros without; the angular part is not measured (rates zero,
  element 21, the first angular variance, -1, as the ublox driver's ``fix_velocity``).
- ``mag``: tesla (MagneticField.msg), with noise sigma^2 on the diagonal, zeros ("unknown")
  without.
- ``path`` (frame ``map``): the ground track's poses, each stamped with its own tick; the
  message is kept and only new poses are appended. ``landing``: one status, the summary's
  exact values.

Imports message packages only, no rclpy.
"""

from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, TwistWithCovarianceStamped, WrenchStamped
from nav_msgs.msg import Odometry, Path
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import (
    FluidPressure,
    Imu,
    JointState,
    MagneticField,
    NavSatFix,
    NavSatStatus,
)
from std_msgs.msg import Float64, String

from parafoil_sim import topics
from parafoil_sim.node.drop_session import GroundTrack, Tick
from parafoil_sim.node.drop_settings import CHILD_FRAME_ID, DropSettings
from parafoil_sim.node.health import DropStatus, STATUS_NAME
from parafoil_sim.sensors.landing import LandingSummary

#: The joint names of ``brake_state``, in the order of ``brake_command``'s data.
BRAKE_NAMES = ('left_brake', 'right_brake')
#: Name of the status on ``landing``.
LANDING_STATUS_NAME = 'parafoil_opening: landing'
#: Tesla per microtesla (MagneticField.msg is in tesla; the parameters in uT).
TESLA_PER_UT = 1e-6
#: Index of the first angular variance in a 6x6 twist covariance (row 3, column 3).
ANGULAR_UNKNOWN_INDEX = 21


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
        self.fix_velocity = TwistWithCovarianceStamped()
        self.mag = MagneticField()
        self.brake_state = JointState(name=list(BRAKE_NAMES), position=[0.0, 0.0])
        self.path = Path()
        self._path_track: GroundTrack | None = None
        self.clock = Clock(clock=self.stamp)
        stamped = (
            self.odometry,
            self.imu,
            self.riser_force,
            self.static_pressure,
            self.fix,
            self.fix_velocity,
            self.mag,
            self.brake_state,
            self.path,
        )
        for message in stamped:
            message.header.stamp = self.stamp  # one Time object: one stamp per tick
        #: The messages whose frame is the body frame.
        self._in_body = (self.imu, self.riser_force, self.static_pressure, self.fix, self.mag)
        #: The messages whose frame is the odometry's (``frame_id``).
        self._in_map = (self.odometry, self.fix_velocity, self.path)
        by_topic = {
            topics.ODOMETRY: self.odometry,
            topics.VELOCITY: self.velocity,
            topics.TRAJECTORY_ANGLE: self.trajectory_angle,
            topics.OPENING_FORCE: self.opening_force,
            topics.IMU: self.imu,
            topics.RISER_FORCE: self.riser_force,
            topics.STATIC_PRESSURE: self.static_pressure,
            topics.FIX: self.fix,
            topics.FIX_VELOCITY: self.fix_velocity,
            topics.MAG: self.mag,
            topics.BRAKE_STATE: self.brake_state,
        }
        #: The messages in the order of topics.TICK_TOPICS.
        self.ordered = tuple(by_topic[t] for t in topics.TICK_TOPICS)
        self._hardware_id = hardware_id
        self._settings: DropSettings | None = None
        # The fields refilled at every tick, looked up once (each step of a path such as
        # odometry.pose.pose.position is a Python property call; at 1000 Hz they show).
        pose, twist = self.odometry.pose.pose, self.odometry.twist.twist
        self._position, self._orientation = pose.position, pose.orientation
        self._linear, self._angular = twist.linear, twist.angular  # in the child frame
        self.imu.orientation = self._orientation  # the odometry's, one object
        self._accel = self.imu.linear_acceleration
        self._gyro = self.imu.angular_velocity
        self._force = self.riser_force.wrench.force
        self._ground_velocity = self.fix_velocity.twist.twist.linear
        self._field = self.mag.magnetic_field
        self._brakes = self.brake_state.position

    def fill(self, tick: Tick, settings: DropSettings) -> tuple:
        """Copy one tick into the messages; return them in the order of TICK_TOPICS."""
        if settings is not self._settings:
            self._configure(settings)
        sample, truth, sensors = tick.sample, tick.telemetry, tick.sensors
        stamp = self.stamp
        stamp.sec, stamp.nanosec = divmod(tick.stamp_ns, 1_000_000_000)
        # the centre of mass (the rigid body's O, the point mass's one point)
        position = self._position
        position.x, position.y, position.z = truth.odometry_position_m
        q = self._orientation  # also the imu's
        q.x, q.y, q.z, q.w = truth.orientation_xyzw
        linear = self._linear  # over ground, in the child frame
        linear.x, linear.y, linear.z = truth.odometry_velocity_mps
        angular = self._angular  # body rates, in the child frame
        angular.x = truth.body_rate_x_radps
        angular.y = truth.body_rate_y_radps
        angular.z = truth.body_rate_z_radps
        self.velocity.data = sample.velocity_mps
        self.trajectory_angle.data = sample.path_angle_rad
        self.opening_force.data = sample.opening_force_n
        a, g = self._accel, self._gyro
        a.x, a.y, a.z = sensors.accel_mps2
        g.x, g.y, g.z = sensors.gyro_radps
        force = self._force
        force.x = truth.riser_force_x_n
        force.y = truth.riser_force_y_n
        force.z = truth.riser_force_z_n
        self.static_pressure.fluid_pressure = sensors.static_pressure_pa
        fix = self.fix
        fix.latitude = sensors.latitude_deg
        fix.longitude = sensors.longitude_deg
        fix.altitude = sensors.altitude_m
        velocity = self._ground_velocity
        velocity.x, velocity.y, velocity.z = sensors.velocity_enu_mps
        field = self._field
        b_x, b_y, b_z = sensors.magnetic_field_ut
        field.x, field.y, field.z = TESLA_PER_UT * b_x, TESLA_PER_UT * b_y, TESLA_PER_UT * b_z
        brakes = self._brakes
        brakes[0], brakes[1] = sample.left_brake, sample.right_brake
        return self.ordered

    def fill_path(self, track: GroundTrack) -> Path:
        """The ``path`` message of ``track``: the poses added since the last call appended.

        Call after :meth:`fill` of the same tick (its stamp and frame).
        """
        poses = self.path.poses
        if track is not self._path_track:  # a new drop: a new track
            self._path_track = track
            poses.clear()
        frame_id = self.path.header.frame_id
        for point in track.points[len(poses) :]:
            pose = PoseStamped()
            pose.header.frame_id = frame_id
            pose.header.stamp.sec, pose.header.stamp.nanosec = divmod(
                point.stamp_ns, 1_000_000_000
            )
            position, q = pose.pose.position, pose.pose.orientation
            position.x, position.y, position.z = point.position_m
            q.x, q.y, q.z, q.w = point.orientation_xyzw
            poses.append(pose)
        return self.path

    def landing(self, summary: LandingSummary) -> DiagnosticArray:
        """The ``landing`` message of a summary, stamped as the tick (after :meth:`fill`)."""
        array = DiagnosticArray()
        array.header.stamp.sec, array.header.stamp.nanosec = self.stamp.sec, self.stamp.nanosec
        array.status = [
            DiagnosticStatus(
                level=DiagnosticStatus.OK,
                name=LANDING_STATUS_NAME,
                message=summary.text(),
                hardware_id=self._hardware_id,
                values=[KeyValue(key=k, value=v) for k, v in summary.key_values()],
            )
        ]
        return array

    def _configure(self, settings: DropSettings) -> None:
        # Frames and covariances: constant through a drop.
        self._settings = settings
        for message in self._in_map:
            message.header.frame_id = settings.frame_id
        for message in self._in_body:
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
        velocity = t.gnss_velocity_noise_mps**2 if noisy else 0.0
        covariance = [0.0] * 36
        for i in range(3):
            covariance[7 * i] = velocity
        covariance[ANGULAR_UNKNOWN_INDEX] = -1.0
        self.fix_velocity.twist.covariance = covariance
        mag = (TESLA_PER_UT * t.mag_noise_ut) ** 2 if noisy else 0.0
        self.mag.magnetic_field_covariance = diagonal((mag, mag, mag))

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
