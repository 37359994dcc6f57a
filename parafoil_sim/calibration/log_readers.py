"""Read a recorded flight into a :class:`.flight_log.FlightLog`: MCAP, rosbag2 folder, ULog.

- **MCAP** (a file, as ``recorder`` writes, or another system's) and **rosbag2 folders**
  (``metadata.yaml`` beside ``.mcap`` files): standard messages, decoded by ``mcap_ros2``
  from the schemas the file embeds (no ROS installation needed): the fix
  (sensor_msgs/NavSatFix), the ground velocity (geometry_msgs/TwistWithCovarianceStamped or
  TwistStamped, ENU in ``map``), the IMU (sensor_msgs/Imu: the attitude and body rates),
  the brakes (sensor_msgs/JointState by joint names, or std_msgs/Float64MultiArray
  ``[left, right]``; each sample shows the brakes that acted since the sample before it, as
  the node's ``brake_state`` does: :func:`.flight_log.acting_brakes`) and, when present,
  the phase (std_msgs/String: ``gliding`` starts the default window, ``landed`` or ``idle``
  ends it). A topic option names a topic exactly or by its last segments (``fix`` matches
  ``/parafoil/fix``). Times are the headers' stamps; the phase, which has no header, is put
  on the stamps' clock through the fixes received about when it was.
- **PX4 ULog** (``pyulog``): ``vehicle_gps_position`` or ``vehicle_global_position`` for the
  fix, ``vehicle_local_position`` (vx, vy, vz in NED) for the velocity, ``vehicle_attitude``
  (q, FRD to NED) for the attitude (the rates then taken as 0 at the start), and two fields
  of ``actuator_outputs`` or ``actuator_servos`` for the brakes, mapped linearly from a
  range onto [0, 1].

Anything that is not such a recording, or lacks a topic, is a :class:`UsageError` naming it.
"""

from dataclasses import dataclass
import math
from pathlib import Path
import re
from typing import Iterable, Optional

import numpy as np

from ..cli import UsageError
from .flight_log import acting_brakes, flight_log, FlightLog

#: Default topic names: the project's (topics.py), matched by their last segment.
DEFAULT_TOPICS = {
    'fix': 'fix',
    'velocity': 'fix_velocity',
    'imu': 'imu',
    'brakes': 'brake_state',
    'phase': 'phase',
}
#: The joint names of the brakes in a JointState (the node's brake_state).
DEFAULT_JOINTS = ('left_brake', 'right_brake')
#: Phases that start and end the default window.
GLIDE_PHASE = 'gliding'
END_PHASES = ('landed', 'idle', 'aborted')
VELOCITY_TYPES = ('geometry_msgs/msg/TwistWithCovarianceStamped', 'geometry_msgs/msg/TwistStamped')
BRAKE_TYPES = ('sensor_msgs/msg/JointState', 'std_msgs/msg/Float64MultiArray')


@dataclass(frozen=True)
class TopicNames:
    """The topics of a ROS recording to read (exact names or last segments)."""

    fix: str = DEFAULT_TOPICS['fix']
    velocity: str = DEFAULT_TOPICS['velocity']
    imu: str = DEFAULT_TOPICS['imu']
    brakes: str = DEFAULT_TOPICS['brakes']
    phase: str = DEFAULT_TOPICS['phase']
    joints: tuple[str, str] = DEFAULT_JOINTS


def euler_zyx(w, x, y, z):
    """Roll, pitch, yaw of a Z-Y-X rotation quaternion (arrays or floats), rad."""
    roll = np.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def attitude_of_flu_in_enu(w, x, y, z) -> tuple[float, float, float]:
    """Roll, pitch (nose up), heading (clockwise from north) of a FLU body in ENU, rad.

    The Z-Y-X angles of FLU in ENU are (roll, -pitch, pi/2 - heading): the node's
    orientation is ``q_z(pi/2 - psi) q_y(theta) q_x(phi)``.
    """
    roll, pitch, yaw = euler_zyx(w, x, y, z)
    return float(roll), float(-pitch), float(0.5 * math.pi - yaw)


def _match(topics: Iterable[str], wanted: str, what: str, required: bool) -> Optional[str]:
    topics = sorted(set(topics))
    if wanted in topics:
        return wanted
    found = [t for t in topics if t.endswith('/' + wanted.lstrip('/'))]
    if len(found) > 1:
        raise UsageError(f'the {what} topic {wanted!r} matches {", ".join(found)}: name one')
    if found:
        return found[0]
    if required:
        raise UsageError(
            f'no {what} topic {wanted!r} in the recording (topics: {", ".join(topics) or "none"})'
        )
    return None


def _mcap_files(path: Path) -> list[Path]:
    if path.is_dir():
        files = sorted(path.glob('*.mcap'))
        if not files:
            if list(path.glob('*.db3')):
                raise UsageError(
                    f'{path}: a rosbag2 folder in sqlite3 storage; convert it to MCAP first'
                    ' (ros2 bag convert)'
                )
            raise UsageError(f'{path} is a folder without .mcap files: not a rosbag2 recording')
        return files
    if not path.is_file():
        raise UsageError(f'{path}: no such file or folder')
    return [path]


def _stamp_s(message, log_time_ns: int) -> float:
    stamp = message.header.stamp
    ns = stamp.sec * 1_000_000_000 + stamp.nanosec
    return (ns if ns > 0 else log_time_ns) * 1e-9


def read_mcap(path: Path, names: TopicNames = TopicNames()) -> FlightLog:
    """The flight in an MCAP file or a rosbag2 folder of MCAP files."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path = Path(path)
    fixes, vels, rolls, brakes, phases = [], [], [], [], []
    fix_clock = []  # (log time, stamp) of each fix
    for file in _mcap_files(path):
        try:
            with file.open('rb') as stream:
                reader = make_reader(stream, decoder_factories=[DecoderFactory()])
                summary = reader.get_summary()
                channels = summary.channels.values() if summary else []
                types = {c.topic: summary.schemas[c.schema_id].name for c in channels}
                topic = {
                    'fix': _match(types, names.fix, 'fix', True),
                    'velocity': _match(types, names.velocity, 'velocity', True),
                    'imu': _match(types, names.imu, 'IMU', False),
                    'brakes': _match(types, names.brakes, 'brake', True),
                    'phase': _match(types, names.phase, 'phase', False),
                }
                _check_type(types, topic['fix'], ('sensor_msgs/msg/NavSatFix',))
                _check_type(types, topic['velocity'], VELOCITY_TYPES)
                _check_type(types, topic['brakes'], BRAKE_TYPES)
                wanted = [t for t in topic.values() if t is not None]
                for _, channel, message, ros in reader.iter_decoded_messages(topics=wanted):
                    kind = types[channel.topic]
                    if channel.topic == topic['fix']:
                        t = _stamp_s(ros, message.log_time)
                        fixes.append((t, ros.latitude, ros.longitude, ros.altitude))
                        fix_clock.append((message.log_time * 1e-9, t))
                    elif channel.topic == topic['velocity']:
                        twist = ros.twist.twist if kind == VELOCITY_TYPES[0] else ros.twist
                        v = twist.linear
                        vels.append((_stamp_s(ros, message.log_time), v.x, v.y, v.z))
                    elif channel.topic == topic['imu']:
                        q, g = ros.orientation, ros.angular_velocity
                        attitude = attitude_of_flu_in_enu(q.w, q.x, q.y, q.z)
                        rates = (g.x, -g.y, -g.z)  # FLU to FRD
                        rolls.append((_stamp_s(ros, message.log_time), *attitude, *rates))
                    elif channel.topic == topic['brakes']:
                        brakes.append(_brakes(ros, kind, message.log_time, names.joints))
                    else:
                        phases.append((message.log_time * 1e-9, ros.data))
        except (McapError, ValueError, EOFError, OSError) as error:
            if isinstance(error, UsageError):
                raise
            raise UsageError(f'{file} is not a readable MCAP recording: {error}') from None
    return _assemble(str(path), fixes, vels, rolls, brakes, phases, fix_clock)


def _check_type(types: dict, topic: str, allowed: tuple) -> None:
    if types[topic] not in allowed:
        raise UsageError(f'topic {topic} is {types[topic]}, not {" or ".join(allowed)}')


def _brakes(ros, kind: str, log_time_ns: int, joints: tuple[str, str]) -> tuple:
    if kind == BRAKE_TYPES[0]:
        try:
            left = ros.position[list(ros.name).index(joints[0])]
            right = ros.position[list(ros.name).index(joints[1])]
        except ValueError:
            raise UsageError(
                f'brake JointState has joints {list(ros.name)}, not {joints[0]} and {joints[1]}'
            ) from None
        return _stamp_s(ros, log_time_ns), left, right
    if len(ros.data) < 2:
        raise UsageError(f'brake Float64MultiArray of {len(ros.data)} values, not [left, right]')
    return log_time_ns * 1e-9, ros.data[0], ros.data[1]


def _assemble(source, fixes, vels, rolls, brakes, phases, fix_clock) -> FlightLog:
    fix = np.array(fixes, dtype=float).reshape(-1, 4)
    vel = np.array(vels, dtype=float).reshape(-1, 4)
    imu = np.array(rolls, dtype=float).reshape(-1, 7)
    brake = np.array(brakes, dtype=float).reshape(-1, 3)
    glide_start = end = None
    if phases and fix_clock:
        clock = np.array(sorted(fix_clock))
        for received_s, phase in sorted(phases):
            # the phase's stamp: that of the first fix received at or after it
            k = min(int(np.searchsorted(clock[:, 0], received_s)), len(clock) - 1)
            stamp = float(clock[k, 1])
            if phase == GLIDE_PHASE and glide_start is None:
                glide_start = stamp
            elif phase in END_PHASES and glide_start is not None and end is None:
                end = stamp
    brake_time_s, brakes = acting_brakes(brake[:, 0], brake[:, 1:])
    return flight_log(
        source,
        fix[:, 0],
        fix[:, 1],
        fix[:, 2],
        fix[:, 3],
        vel[:, 0],
        vel[:, 1:],
        brake_time_s,
        brakes,
        imu[:, 0],
        imu[:, 1:4],
        imu[:, 4:],
        glide_start,
        end,
    )


# --- PX4 ULog ---------------------------------------------------------------------------

#: Default brake fields of a ULog and the range each maps from onto [0, 1].
ULOG_BRAKE_DEFAULTS = ('actuator_servos.control[0]', 'actuator_servos.control[1]')
ULOG_RANGE_DEFAULTS = {'actuator_servos': (-1.0, 1.0), 'actuator_outputs': (1000.0, 2000.0)}
ULOG_POSITION_TOPICS = ('vehicle_gps_position', 'vehicle_global_position')
_FIELD = re.compile(r'^(actuator_outputs|actuator_servos)\.(\w+\[\d+\])$')


@dataclass(frozen=True)
class UlogBrakes:
    """Which ULog fields are the left and right brake, and the range mapped onto [0, 1]."""

    left: str = ULOG_BRAKE_DEFAULTS[0]
    right: str = ULOG_BRAKE_DEFAULTS[1]
    range: Optional[tuple[float, float]] = None  # default by topic (ULOG_RANGE_DEFAULTS)


def read_ulog(path: Path, brakes: UlogBrakes = UlogBrakes()) -> FlightLog:
    """The flight in a PX4 ULog file."""
    from pyulog import ULog

    path = Path(path)
    fields = []
    for option, name in (('--ulog-left', brakes.left), ('--ulog-right', brakes.right)):
        match = _FIELD.match(name)
        if not match:
            raise UsageError(
                f'{option} {name!r}: not a field of actuator_outputs or actuator_servos'
                ' (e.g. actuator_servos.control[0])'
            )
        fields.append((match.group(1), match.group(2)))
    if not path.is_file():
        raise UsageError(f'{path}: no such file')
    try:
        ulog = ULog(str(path))
    except Exception as error:  # pyulog raises bare exceptions on a file that is not a ULog
        raise UsageError(f'{path} is not a readable ULog: {error}') from None
    data = {d.name: d.data for d in ulog.data_list if d.multi_id == 0}
    position_topic = next((t for t in ULOG_POSITION_TOPICS if t in data), None)
    if position_topic is None:
        raise UsageError(f'{path}: no fix topic ({" or ".join(ULOG_POSITION_TOPICS)})')
    p = data[position_topic]
    lat, lon, alt = _ulog_position(p, position_topic, path)
    if 'vehicle_local_position' not in data:
        raise UsageError(f'{path}: no vehicle_local_position (the velocity)')
    v = data['vehicle_local_position']
    velocity = np.column_stack([v['vy'], v['vx'], -np.asarray(v['vz'])])  # NED to ENU
    attitude_t, attitude = np.array([]), np.zeros((0, 3))
    if 'vehicle_attitude' in data:  # FRD in NED: the Z-Y-X angles are roll, pitch, heading
        a = data['vehicle_attitude']
        q = (np.asarray(a[f'q[{k}]'], dtype=float) for k in range(4))
        attitude = np.column_stack(euler_zyx(*q))
        attitude_t = np.asarray(a['timestamp'], dtype=float) * 1e-6
    sides = []
    for (topic, name), option in zip(fields, ('--ulog-left', '--ulog-right'), strict=True):
        if topic not in data or name not in data[topic]:
            raise UsageError(f'{path}: no {topic}.{name} for {option}')
        low, high = brakes.range or ULOG_RANGE_DEFAULTS[topic]
        values = (np.asarray(data[topic][name], dtype=float) - low) / (high - low)
        sides.append((np.asarray(data[topic]['timestamp'], dtype=float) * 1e-6, values))
    (left_t, left), (right_t, right) = sides
    brake_t = np.unique(np.concatenate([left_t, right_t]))
    # each side's last value at each time (a step schedule)
    li = np.clip(np.searchsorted(left_t, brake_t, side='right') - 1, 0, None)
    ri = np.clip(np.searchsorted(right_t, brake_t, side='right') - 1, 0, None)
    return flight_log(
        str(path),
        np.asarray(p['timestamp'], dtype=float) * 1e-6,
        lat,
        lon,
        alt,
        np.asarray(v['timestamp'], dtype=float) * 1e-6,
        velocity,
        brake_t,
        np.column_stack([left[li], right[ri]]),
        attitude_t,
        attitude,
    )


def _ulog_position(p: dict, topic: str, path: Path):
    """Latitude, longitude (deg) and altitude (m) of a ULog position topic."""
    if 'latitude_deg' in p:  # vehicle_gps_position since PX4 1.14
        return p['latitude_deg'], p['longitude_deg'], p['altitude_msl_m']
    if topic == 'vehicle_gps_position' and 'lat' in p:  # before: 1e-7 deg and mm
        return (
            np.asarray(p['lat']) * 1e-7,
            np.asarray(p['lon']) * 1e-7,
            np.asarray(p['alt']) * 1e-3,
        )
    if 'lat' in p:  # vehicle_global_position: deg, m
        return p['lat'], p['lon'], p['alt']
    raise UsageError(f'{path}: {topic} has no latitude field')
