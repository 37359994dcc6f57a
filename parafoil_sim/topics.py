"""The topic contract of ``opening_node``, written once: name, type, QoS, frame, units, content.

The node creates its publishers from :data:`TOPICS`, the recorder's default topic list and
types are :func:`recorded_names` and :func:`recorded_types`, the demo and the tests read the
same table, and the README's topic table is :func:`markdown_table`. Nothing here imports
rclpy: :func:`qos_profile` imports ``rclpy.qos`` only when it is called.

Names are relative (resolved in the node's namespace) except ``/diagnostics`` and ``/clock``,
which ROS tools expect at the root.
"""

from dataclasses import dataclass
import enum
import importlib
from typing import Any


class QosKind(enum.Enum):
    """How a topic is offered. All are reliable; only ``LATCHED`` is transient local."""

    #: Every tick of a drop: reliable, volatile, keep last 10.
    DATA = 'data'
    #: Sent on change and kept for late joiners: reliable, transient local, keep last 1.
    LATCHED = 'latched phase'
    #: 1 Hz health status while the node runs: reliable, volatile, keep last 10.
    DIAGNOSTICS = 'diagnostics'

    @property
    def depth(self) -> int:
        """History depth, messages."""
        return 1 if self is QosKind.LATCHED else 10

    @property
    def transient_local(self) -> bool:
        """True when a late subscriber receives the last message."""
        return self is QosKind.LATCHED


class Source(enum.Enum):
    """What a topic's values are: the model's truth, a simulated sensor, or node status."""

    #: The model's state; never carries noise.
    TRUTH = 'truth'
    #: What an instrument on the load would read; noisy when ``sensor_noise`` is true.
    SENSOR = 'sensor'
    #: The node's own state (phase, health, clock).
    STATUS = 'status'
    #: What a GNC stack sends the node (subscribed, not published).
    COMMAND = 'command'


@dataclass(frozen=True)
class Topic:
    """One topic of the contract.

    ``type_name`` is spelled ``pkg/msg/Type``; ``frame`` is the header's frame_id (empty for a
    message without a header); ``recorded`` says whether the recorder records it by default;
    ``every_tick`` whether each tick of a drop publishes it (:data:`TICK_TOPICS`).
    """

    name: str
    type_name: str
    qos: QosKind
    source: Source
    frame: str
    units: str
    content: str
    recorded: bool = True
    every_tick: bool = True

    def __post_init__(self) -> None:
        parts = self.type_name.split('/')
        if len(parts) != 3 or parts[1] != 'msg' or not all(parts):
            raise ValueError(f'topic {self.name}: type {self.type_name!r} is not pkg/msg/Type')

    @property
    def package(self) -> str:
        """Interface package, e.g. ``sensor_msgs``."""
        return self.type_name.split('/')[0]

    @property
    def message_name(self) -> str:
        """Message name without its package, e.g. ``Imu``."""
        return self.type_name.split('/')[2]

    def message_class(self) -> Any:
        """Import and return the Python message class (imports the interface package)."""
        return getattr(importlib.import_module(f'{self.package}.msg'), self.message_name)


#: The frame of the odometry, set by the node's ``frame_id`` parameter (default ``map``).
ODOMETRY_FRAME = 'map (frame_id)'
#: The child frame of the odometry and the frame of every sensor message.
BODY_FRAME = 'parafoil'

VELOCITY = Topic(
    'velocity',
    'std_msgs/msg/Float64',
    QosKind.DATA,
    Source.TRUTH,
    '',
    'm/s',
    'speed through the air along the path',
)
TRAJECTORY_ANGLE = Topic(
    'trajectory_angle',
    'std_msgs/msg/Float64',
    QosKind.DATA,
    Source.TRUTH,
    '',
    'rad',
    'path angle below the horizon',
)
OPENING_FORCE = Topic(
    'opening_force',
    'std_msgs/msg/Float64',
    QosKind.DATA,
    Source.TRUTH,
    '',
    'N',
    "opening force F_k of the paper's Eq. 2",
)
ODOMETRY = Topic(
    'odometry',
    'nav_msgs/msg/Odometry',
    QosKind.DATA,
    Source.TRUTH,
    ODOMETRY_FRAME,
    'm, m/s',
    'position over ground of the centre of mass (ENU: x east, y north of the deploy point, z'
    ' altitude, with wind drift; the point mass: its one point), orientation of `parafoil`'
    ' (the point mass: heading, path angle, bank; the rigid body: its attitude); twist over'
    ' ground and body rates in `parafoil`',
)
PHASE = Topic(
    'phase',
    'std_msgs/msg/String',
    QosKind.LATCHED,
    Source.STATUS,
    '',
    '',
    'idle, initial_inflation, reefed and disreef (a reefed drop), filling, gliding, landed,'
    ' aborted; sent on change',
)
IMU = Topic(
    'imu',
    'sensor_msgs/msg/Imu',
    QosKind.DATA,
    Source.SENSOR,
    BODY_FRAME,
    'm/s^2, rad/s',
    'specific force at the load, a - g (the point mass: aerodynamic force / M), and'
    ' three-axis body rate in the body frame, orientation of the odometry',
)
RISER_FORCE = Topic(
    'riser_force',
    'geometry_msgs/msg/WrenchStamped',
    QosKind.DATA,
    Source.TRUTH,
    BODY_FRAME,
    'N',
    'force of the risers on the load, m_w (a - g) less its own drag (the point mass: m_w x'
    ' specific force), with the snatch tension at line stretch; torque zero',
)
STATIC_PRESSURE = Topic(
    'static_pressure',
    'sensor_msgs/msg/FluidPressure',
    QosKind.DATA,
    Source.SENSOR,
    BODY_FRAME,
    'Pa',
    '1976 Standard Atmosphere static pressure at the altitude',
)
FIX = Topic(
    'fix',
    'sensor_msgs/msg/NavSatFix',
    QosKind.DATA,
    Source.SENSOR,
    BODY_FRAME,
    'deg, m',
    'latitude, longitude, altitude (above the ellipsoid) of the load',
)
FIX_VELOCITY = Topic(
    'fix_velocity',
    'geometry_msgs/msg/TwistWithCovarianceStamped',
    QosKind.DATA,
    Source.SENSOR,
    ODOMETRY_FRAME,
    'm/s',
    'GNSS velocity over ground in ENU (east, north, up; the time derivative of the fix),'
    ' covariance of the linear part; angular part not measured (covariance element 21 = -1)',
)
MAG = Topic(
    'mag',
    'sensor_msgs/msg/MagneticField',
    QosKind.DATA,
    Source.SENSOR,
    BODY_FRAME,
    'T',
    'the local magnetic field (declination, inclination, intensity parameters) in the banked'
    ' body frame, tesla',
)
BRAKE_STATE = Topic(
    'brake_state',
    'sensor_msgs/msg/JointState',
    QosKind.DATA,
    Source.TRUTH,
    '',
    '1',
    'brakes in effect: names left_brake, right_brake; positions in [0, 1] (zero before full open)',
)
PATH = Topic(
    'path',
    'nav_msgs/msg/Path',
    QosKind.DATA,
    Source.TRUTH,
    ODOMETRY_FRAME,
    'm',
    'ground track of the drop so far (odometry poses every 0.5 s simulated, and the last one:'
    ' the landing point), at most 2 Hz of wall time and once at the end of the drop',
    every_tick=False,
)
LANDING = Topic(
    'landing',
    'diagnostic_msgs/msg/DiagnosticArray',
    QosKind.DATA,
    Source.TRUTH,
    '',
    's, m, deg, m/s',
    'once when a drop lands: status `parafoil_opening: landing`, values time_s, east_m,'
    ' north_m, latitude_deg, longitude_deg, ground_speed_mps, vertical_speed_mps, heading_deg'
    ' (and miss_m, miss_bearing_deg with a target), exact decimal reprs; stamp of the landing',
    every_tick=False,
)
BRAKE_COMMAND = Topic(
    'brake_command',
    'std_msgs/msg/Float64MultiArray',
    QosKind.DATA,
    Source.COMMAND,
    '',
    '1',
    'subscribed: data = [left, right] in [0, 1], the last valid one holds (acts from full'
    ' open); other lengths, NaN or values outside [0, 1] are ignored and counted; not recorded'
    ' by default (brake_state is)',
    recorded=False,
)
DIAGNOSTICS = Topic(
    '/diagnostics',
    'diagnostic_msgs/msg/DiagnosticArray',
    QosKind.DIAGNOSTICS,
    Source.STATUS,
    '',
    '',
    '1 Hz: status `parafoil_opening: drop` (WARN under 95 % of update_rate_hz)',
)
CLOCK = Topic(
    '/clock',
    'rosgraph_msgs/msg/Clock',
    QosKind.DATA,
    Source.STATUS,
    '',
    'ns',
    'simulation clock, only with publish_clock true; not recorded by default',
    recorded=False,
    every_tick=False,
)

#: Every topic of the node, in the order a tick publishes them (odometry first: its stamp is
#: the stamp of every message of the tick).
TOPICS: tuple[Topic, ...] = (
    ODOMETRY,
    VELOCITY,
    TRAJECTORY_ANGLE,
    OPENING_FORCE,
    IMU,
    RISER_FORCE,
    STATIC_PRESSURE,
    FIX,
    FIX_VELOCITY,
    MAG,
    BRAKE_STATE,
    PATH,
    LANDING,
    PHASE,
    DIAGNOSTICS,
    CLOCK,
)
#: The topics the node subscribes.
SUBSCRIBED: tuple[Topic, ...] = (BRAKE_COMMAND,)
#: The five topics of the first contract (state and phase), in their historical order.
STATE_TOPICS: tuple[Topic, ...] = (VELOCITY, TRAJECTORY_ANGLE, OPENING_FORCE, ODOMETRY, PHASE)
#: The GNC telemetry beside them.
TELEMETRY_TOPICS: tuple[Topic, ...] = (
    IMU,
    RISER_FORCE,
    STATIC_PRESSURE,
    FIX,
    DIAGNOSTICS,
    BRAKE_STATE,
    FIX_VELOCITY,
    MAG,
    PATH,
    LANDING,
)
#: Published at every tick of a drop: eleven messages (and /clock with ``publish_clock``,
#: ``path`` at most 2 Hz, ``landing`` once).
TICK_TOPICS: tuple[Topic, ...] = tuple(t for t in TOPICS if t.qos is QosKind.DATA and t.every_tick)


def recorded() -> tuple[Topic, ...]:
    """Topics the recorder records by default: the five state topics, then the telemetry."""
    return tuple(t for t in (*STATE_TOPICS, *TELEMETRY_TOPICS) if t.recorded)


def recorded_names() -> list[str]:
    """Default ``topics`` parameter of the recorder."""
    return [t.name for t in recorded()]


def recorded_types() -> list[str]:
    """Default ``types`` parameter of the recorder, one per entry of :func:`recorded_names`."""
    return [t.type_name for t in recorded()]


def qos_profile(kind: QosKind) -> Any:
    """Return the rclpy ``QoSProfile`` of a kind (imports ``rclpy.qos`` here, not above)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    durability = (
        DurabilityPolicy.TRANSIENT_LOCAL if kind.transient_local else DurabilityPolicy.VOLATILE
    )
    return QoSProfile(
        depth=kind.depth, reliability=ReliabilityPolicy.RELIABLE, durability=durability
    )


def markdown_table() -> str:
    """The README's topic table: topic, type, truth or sensor, frame, units, content, QoS."""
    lines = [
        '| topic | type | source | frame | units | content | QoS |',
        '| --- | --- | --- | --- | --- | --- | --- |',
    ]
    for t in (*TOPICS, *SUBSCRIBED):
        frame = f'`{t.frame}`' if t.frame else '-'
        lines.append(
            f'| `{t.name}` | {t.type_name} | {t.source.value} | {frame} | {t.units or "-"} |'
            f' {t.content} | {t.qos.value} |'
        )
    return '\n'.join(lines)
