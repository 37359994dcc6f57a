"""Out of process: the installed opening_node flying the rigid body (docs/rigid_body.md).

One drop, deployed by the installed ``deploy --descent-model rigid_body`` from 150 m at 20
times real time, steered by two brake commands sent while it glides (a right turn, then
symmetric brake). The brakes in effect are read back from ``brake_state`` (each change acts
from the tick before the one that shows it), and the same commands are flown offline
(:func:`parafoil_sim.offline.body_flight.fly_plant`) and by the oracle
(test/rigid_body_oracle.py, sharing no code with the package). Checked:

- the node lands where the offline flight lands, within 1 mm: both integrate the same
  equations with the same RK4, the node's steps ending at its ticks and its opening at 5 ms
  steps, the offline's on a 50 ms grid at 1 ms; measured 1e-7 to 7e-7 m in-process over
  random tick sequences (the engines' contract with the oracle is 0.1 m, measured 1e-6 m);
- the IMU's pitch rate is the oracle's at every tick of the first 30 s after full open (the
  swing, both commands and the swings they start) to 1e-5 rad/s (the stepper and the
  oracle agree to 1e-6 after two minutes), and it swings after the opening: the body
  starts level at full open and oscillates into its trim, changing sign;
- the odometry is the centre of mass and the fix the load, 0.05319 spans apart; the IMU's
  orientation is the odometry's; /diagnostics carries the angle of attack and the sideslip.
"""

import math

from diagnostic_msgs.msg import DiagnosticArray
from node_helpers import DATA_QOS, deploy_while_spinning, node_and_graph, stamp_ns
import numpy as np
import pytest
from rclpy.duration import Duration
import rigid_body_oracle
from sensor_msgs.msg import Imu, JointState, NavSatFix
from std_msgs.msg import Float64MultiArray
from suite_groups import ROS_GRAPH

from parafoil_sim import topics
from parafoil_sim.model.guided import BrakeSchedule
from parafoil_sim.model.rigid_body import ARC_RATIO
from parafoil_sim.model.rigid_stepper import RigidBodyStepper
from parafoil_sim.model.stepper import opening_step_s
from parafoil_sim.node.drop_settings import DropSettings
from parafoil_sim.offline.body_flight import BodyColumns, fly_plant
from parafoil_sim.sensors.landing import LandingSummary
from parafoil_sim.sensors.telemetry import Telemetry

pytestmark = ROS_GRAPH

NS = '/rigid'
NODE = f'{NS}/parafoil_opening'
#: The drop: every value a ``deploy`` option, so the command sets them all in one call.
DROP = {
    'deploy_altitude_m': 150.0,
    'real_time_factor': 20.0,
    'update_rate_hz': 200.0,
    'glide_duration_s': 600.0,  # lands first
}
#: Brake commands sent once the simulated time passes t_f2 plus the key, s.
COMMANDS = {8.0: (0.0, 0.9), 20.0: (0.6, 0.6)}
LANDING_TOLERANCE_M = 1e-3
PITCH_RATE_TOLERANCE_RADPS = 1e-5
#: The pitch rate is compared with the oracle's from full open for this long, s.
COMPARED_S = 30.0


node, graph = node_and_graph(NS, 'rigid')


@pytest.fixture(scope='module')
def drop(graph, venv_bin):
    """The drop's messages: odometry, imu, fix, brake_state, diagnostics, the landing."""
    rec = graph.recording
    imu, fix, brakes, diagnostics, landings = [], [], [], [], []
    subscribe = graph.node.create_subscription
    subscribe(Imu, f'{NS}/imu', imu.append, DATA_QOS)
    subscribe(NavSatFix, f'{NS}/fix', fix.append, DATA_QOS)
    subscribe(JointState, f'{NS}/brake_state', brakes.append, DATA_QOS)
    subscribe(
        DiagnosticArray,
        '/diagnostics',
        diagnostics.append,
        topics.qos_profile(topics.DIAGNOSTICS.qos),
    )
    subscribe(
        DiagnosticArray,
        f'{NS}/{topics.LANDING.name}',
        landings.append,
        topics.qos_profile(topics.LANDING.qos),
    )
    publisher = graph.node.create_publisher(
        Float64MultiArray, f'{NS}/brake_command', topics.qos_profile(topics.BRAKE_COMMAND.qos)
    )
    assert graph.spin_until(lambda: publisher.get_subscription_count() > 0, 10.0)
    assert graph.spin_until(
        lambda: all(s.get_publisher_count() > 0 for s in graph.node.subscriptions), 10.0
    )
    rec.clear()
    options = [f'--{name.replace("_", "-")}={value!r}' for name, value in DROP.items()]
    done = deploy_while_spinning(
        graph, venv_bin, '--node', NODE, '--descent-model', 'rigid_body', *options
    )
    assert done.returncode == 0, done.stderr
    settings = DropSettings.from_values({**DROP, 'descent_model': 'rigid_body'})
    t_f2 = settings.inputs.t_f2_s

    def simulated_s() -> float:
        odometry = rec.odometry
        if len(odometry) < 2:
            return 0.0
        return 1e-9 * (stamp_ns(odometry[-1].header.stamp) - stamp_ns(odometry[0].header.stamp))

    for after_s, command in COMMANDS.items():
        assert graph.spin_until(lambda a=after_s: simulated_s() > t_f2 + a, 30.0), rec.phases
        publisher.publish(Float64MultiArray(data=list(command)))
        assert publisher.wait_for_all_acked(Duration(seconds=5.0))
    assert graph.spin_until(lambda: 'landed' in rec.phases, 60.0), rec.phases
    assert graph.spin_until(
        lambda: len(rec.odometry) == len(imu) == len(fix) == len(brakes) and landings, 10.0
    )
    seen = len(diagnostics)
    graph.spin_until(lambda: len(diagnostics) > seen, 3.0)  # one after the landing
    yield settings, rec, imu, fix, brakes, diagnostics, landings[-1]


def times_s(messages) -> np.ndarray:
    """Simulated time of each message from its stamp (the first is t = 0), s."""
    stamps = np.array([stamp_ns(m.header.stamp) for m in messages])
    return (stamps - stamps[0]) * 1e-9


def schedule_of(brakes) -> BrakeSchedule:
    """The commands as flown: each change acts from the tick before the one that shows it."""
    t = times_s(brakes)
    positions = [tuple(m.position) for m in brakes]
    rows = [
        (t[k - 1], *positions[k]) for k in range(1, len(t)) if positions[k] != positions[k - 1]
    ]
    assert [row[1:] for row in rows] == list(COMMANDS.values())  # each command, once
    times, left, right = zip(*rows, strict=True)
    return BrakeSchedule(tuple(float(x) for x in times), left, right)


@pytest.fixture(scope='module')
def offline(drop):
    """The offline flight of the node's commands, as the node flew them."""
    settings, brakes = drop[0], drop[4]
    return fly_plant(
        settings.inputs,
        settings.telemetry,
        settings.guided,
        schedule_of(brakes),
        settings.glide_duration_s,
        0.05,
        'rigid_body',
    )


def test_the_node_lands_where_the_offline_flight_of_its_commands_lands(drop, offline):
    settings, rec, _, _, _, _, landing_message = drop
    assert rec.phases == ['initial_inflation', 'filling', 'gliding', 'landed']
    landing = LandingSummary.from_key_values(
        (kv.key, kv.value) for kv in landing_message.status[0].values
    )
    assert offline.landed
    expected = offline.flight.landing(offline.final)
    miss = math.hypot(landing.east_m - expected.east_m, landing.north_m - expected.north_m)
    assert miss < LANDING_TOLERANCE_M
    assert landing.time_s == pytest.approx(expected.time_s, abs=1e-6)
    # the commands steered it (14.5 m measured): a thousand times the tolerance
    unbraked = fly_plant(
        settings.inputs,
        settings.telemetry,
        settings.guided,
        BrakeSchedule(),
        settings.glide_duration_s,
        0.05,
        'rigid_body',
    )
    free = unbraked.flight.landing(unbraked.final)
    assert math.hypot(landing.east_m - free.east_m, landing.north_m - free.north_m) > 1.0


def test_the_imu_pitch_rate_swings_after_the_opening_as_the_oracle_does(drop):
    settings, _, imu, _, brakes, _, _ = drop
    inputs = settings.inputs
    t = times_s(imu)
    pitch_rate = -np.array([m.angular_velocity.y for m in imu])  # FLU y is -q of FRD
    start = RigidBodyStepper(inputs, settings.guided, step_s=opening_step_s(inputs))  # node's
    start.advance_to(inputs.t_f2_s + 1e-9)  # the body's first state: the point mass's
    y0 = start.state
    x0 = rigid_body_oracle.oracle_state(y0)
    schedule = schedule_of(brakes)
    rows = list(zip(schedule.time_s, schedule.left, schedule.right, strict=True))
    values = {name: getattr(inputs, name) for name in rigid_body_oracle.DEFAULTS}
    # the swing, both commands and the swings they start (the oracle's DOP853 at rtol 1e-11
    # costs a second per 15 s flown)
    end_s = inputs.t_f2_s + COMPARED_S
    _, _, pieces, _ = rigid_body_oracle.fly(values, x0, start.time_s, end_s, rows)
    flying = (t > start.time_s) & (t <= end_s)
    expected = []
    for time_s in t[flying]:
        piece = next(p for p in pieces if p.t[0] <= time_s <= p.t[-1])
        expected.append(piece.sol(time_s)[10])
    expected = np.array(expected)
    assert np.max(np.abs(pitch_rate[flying] - expected)) < PITCH_RATE_TOLERANCE_RADPS
    # the swing: from rest at full open into an oscillation, before the first command
    swing = pitch_rate[flying & (t < schedule.time_s[0])]
    assert np.ptp(swing) > 0.05  # rad/s; the point mass's pitch rate is 0 after t_f2
    assert np.count_nonzero(np.diff(np.sign(swing)) != 0) >= 2  # it oscillates


def test_the_odometry_is_the_centre_of_mass_and_the_fix_the_load(drop):
    settings, rec, imu, fix, _, _, _ = drop
    telemetry = Telemetry(settings.inputs, settings.telemetry)
    span = math.sqrt(settings.inputs.aspect_ratio * settings.inputs.canopy_area_m2)
    t = times_s(rec.odometry)
    gaps = []
    for k in np.flatnonzero(t > settings.inputs.t_f2_s):
        pose, gnss = rec.odometry[k].pose.pose, fix[k]
        east, north = telemetry.local_en_m(gnss.latitude, gnss.longitude, gnss.altitude)
        centre = np.array([pose.position.x, pose.position.y, pose.position.z])
        gaps.append(np.linalg.norm(centre - (east, north, gnss.altitude)))
        q, r = imu[k].orientation, pose.orientation
        assert (q.x, q.y, q.z, q.w) == (r.x, r.y, r.z, r.w)
    assert np.array(gaps) == pytest.approx(ARC_RATIO * span, abs=1e-6)  # W is 0.05319 b below O


def test_the_diagnostics_carry_the_angle_of_attack_and_the_sideslip(drop, offline):
    diagnostics = drop[5]
    statuses = [
        dict((kv.key, kv.value) for kv in m.status[0].values)
        for m in diagnostics
        if m.status and m.status[0].hardware_id == 'parafoil_opening'
    ]
    gliding = [s for s in statuses if 'angle_of_attack_deg' in s]
    assert gliding, statuses
    body = [BodyColumns.of(step.sample) for step in offline.steps]
    alphas = [b.angle_of_attack_deg for b in body if b.angle_of_attack_deg is not None]
    betas = [b.sideslip_deg for b in body if b.sideslip_deg is not None]
    for status in gliding:
        assert min(alphas) - 1e-3 <= float(status['angle_of_attack_deg']) <= max(alphas) + 1e-3
        assert min(betas) - 1e-3 <= float(status['sideslip_deg']) <= max(betas) + 1e-3
    assert 'angle_of_attack_deg' in statuses[-1]  # after the landing: the last tick's
