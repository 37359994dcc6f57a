"""The topic contract (parafoil_sim/topics.py) and the messages of a tick, without a ROS graph."""

import json
from pathlib import Path
import re

from ament_index_python.packages import get_package_share_directory
from paths import REPO
import pytest

from parafoil_sim import message_definitions, topics
from parafoil_sim.node.drop_session import DropSession
from parafoil_sim.node.drop_settings import DropSettings, FRAME_ID_DEFAULT
from parafoil_sim.node.telemetry_messages import TickMessages
from parafoil_sim.recorder import settings


def installed_msg(package: str, name: str) -> str:
    path = Path(get_package_share_directory(package)) / 'msg' / f'{name}.msg'
    return path.read_text()


def test_the_recorder_records_every_topic_of_the_contract_by_default():
    names = list(settings.TOPICS.default)
    assert names == [t.name for t in (*topics.STATE_TOPICS, *topics.TELEMETRY_TOPICS)]
    assert {'imu', 'riser_force', 'static_pressure', 'fix', '/diagnostics'} <= set(names)
    assert '/clock' not in names
    assert settings.TRANSIENT_LOCAL_TOPICS.default == ('phase',)


def test_the_contract_names_the_spec_topics_and_types():
    assert {t.name: t.type_name for t in topics.TOPICS} == {
        'velocity': 'std_msgs/msg/Float64',
        'trajectory_angle': 'std_msgs/msg/Float64',
        'opening_force': 'std_msgs/msg/Float64',
        'odometry': 'nav_msgs/msg/Odometry',
        'phase': 'std_msgs/msg/String',
        'imu': 'sensor_msgs/msg/Imu',
        'riser_force': 'geometry_msgs/msg/WrenchStamped',
        'static_pressure': 'sensor_msgs/msg/FluidPressure',
        'fix': 'sensor_msgs/msg/NavSatFix',
        'fix_velocity': 'geometry_msgs/msg/TwistWithCovarianceStamped',
        'mag': 'sensor_msgs/msg/MagneticField',
        'brake_state': 'sensor_msgs/msg/JointState',
        'path': 'nav_msgs/msg/Path',
        'landing': 'diagnostic_msgs/msg/DiagnosticArray',
        '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
        '/clock': 'rosgraph_msgs/msg/Clock',
    }
    sensors = {t.name for t in topics.TOPICS if t.source is topics.Source.SENSOR}
    # the only ones that carry noise
    assert sensors == {'imu', 'static_pressure', 'fix', 'fix_velocity', 'mag'}
    # path at most 2 Hz, landing once, /clock only on request: not every tick
    assert {t.name for t in topics.TOPICS if not t.every_tick} == {'path', 'landing', '/clock'}
    assert topics.PHASE.qos.transient_local and topics.PHASE.qos.depth == 1
    assert all(t.qos.depth == 10 for t in topics.TICK_TOPICS)
    assert topics.TICK_TOPICS[0] is topics.ODOMETRY


@pytest.mark.parametrize('topic', topics.TOPICS, ids=lambda t: t.name)
def test_every_schema_inlines_each_nested_type_as_installed(topic):
    text = message_definitions.message_definition(topic.type_name)
    root, *blocks = text.split('\n' + message_definitions.DELIMITER + '\n')
    assert root == installed_msg(topic.package, topic.message_name)
    names = []
    for block in blocks:
        header, body = block.split('\n', 1)
        name = header.removeprefix('MSG: ')
        assert re.fullmatch(r'[a-z_]+/[A-Za-z0-9]+', name), header  # pkg/Type, no /msg/
        package, message = name.split('/')
        assert body == installed_msg(package, message)
        names.append(name)
    assert len(names) == len(set(names))
    cls = topic.message_class()
    assert f'{cls.__module__.split(".")[0]}/msg/{cls.__name__}' == topic.type_name


def test_nested_types_of_the_telemetry_are_in_their_schemas():
    def nested(type_name):
        return set(
            re.findall(r'^MSG: (\S+)$', message_definitions.message_definition(type_name), re.M)
        )

    assert {'sensor_msgs/NavSatStatus', 'std_msgs/Header'} <= nested('sensor_msgs/msg/NavSatFix')
    assert {'geometry_msgs/Wrench', 'geometry_msgs/Vector3'} <= nested(
        'geometry_msgs/msg/WrenchStamped'
    )
    assert {'diagnostic_msgs/DiagnosticStatus', 'diagnostic_msgs/KeyValue'} <= nested(
        'diagnostic_msgs/msg/DiagnosticArray'
    )
    assert {'geometry_msgs/Quaternion', 'geometry_msgs/Vector3'} <= nested('sensor_msgs/msg/Imu')


def test_every_message_of_a_tick_carries_the_odometry_stamp():
    settings = DropSettings(update_rate_hz=1000.0)
    session = DropSession(settings, 0.0, 1_700_000_000_123_456_789)
    messages = TickMessages('test')
    for i in (0, 1, 364, 1200):
        tick = session.tick(i * 1e-3)
        filled = messages.fill(tick, settings)
        assert [type(m) for m in filled] == [t.message_class() for t in topics.TICK_TOPICS]
        odometry = filled[0]
        expected = divmod(tick.stamp_ns, 1_000_000_000)
        for message in filled:
            if hasattr(message, 'header'):
                assert (message.header.stamp.sec, message.header.stamp.nanosec) == expected
        assert (odometry.header.stamp.sec, odometry.header.stamp.nanosec) == expected
        assert messages.clock.clock.sec == expected[0]


def test_covariances_follow_the_settings():
    def filled(**values):
        settings = DropSettings.from_values(values)
        messages = TickMessages('test')
        messages.fill(DropSession(settings, 0.0, 0).tick(0.0), settings)
        return messages

    calm = filled()
    assert list(calm.imu.linear_acceleration_covariance) == [0.0] * 9  # Imu.msg: unknown
    assert calm.static_pressure.variance == 0.0
    assert calm.fix.position_covariance_type == calm.fix.COVARIANCE_TYPE_UNKNOWN
    assert calm.fix.status.status == calm.fix.status.STATUS_FIX
    noisy = filled(sensor_noise=True, imu_accel_noise_mps2=0.1, gnss_vertical_noise_m=4.0)
    accel = list(noisy.imu.linear_acceleration_covariance)
    assert accel == pytest.approx([0.01, 0, 0, 0, 0.01, 0, 0, 0, 0.01])
    assert list(noisy.imu.angular_velocity_covariance)[::4] == pytest.approx([0.005**2] * 3)
    assert noisy.static_pressure.variance == pytest.approx(100.0)
    assert noisy.fix.position_covariance_type == noisy.fix.COVARIANCE_TYPE_DIAGONAL_KNOWN
    assert list(noisy.fix.position_covariance)[::4] == pytest.approx([6.25, 6.25, 16.0])
    assert noisy.riser_force.header.frame_id == noisy.imu.header.frame_id == 'parafoil'


def test_foxglove_layout_has_a_3d_panel_of_the_path_and_the_odometry_in_map():
    layout = json.loads((REPO / 'config' / 'foxglove_layout.json').read_text())
    panels = [c for k, c in layout['configById'].items() if k.startswith('3D!')]
    assert len(panels) == 1
    (panel,) = panels
    assert panel['followTf'] == FRAME_ID_DEFAULT == 'map'
    assert {t for t, c in panel['topics'].items() if c['visible']} == {
        f'/parafoil/{topics.PATH.name}',
        f'/parafoil/{topics.ODOMETRY.name}',
    }
    assert panel['layers']['grid']['frameId'] == 'map'
    assert topics.PATH.frame == topics.ODOMETRY.frame  # both in the odometry's frame, map
    recorded = topics.recorded_names()
    assert topics.PATH.name in recorded and topics.ODOMETRY.name in recorded  # live_view too
    # every panel of the layout is placed
    placed = []

    def walk(node):
        if isinstance(node, str):
            placed.append(node)
        else:
            walk(node['first'])
            walk(node['second'])

    walk(layout['layout'])
    assert sorted(placed) == sorted(layout['configById'])


def test_docs_topic_table_is_the_contract():
    telemetry_doc = (REPO / 'docs' / 'telemetry.md').read_text()
    assert topics.markdown_table() in telemetry_doc
