"""Out of process: the installed opening_node and deploy, the validation drop at 5x real time.

Pairing: every tick publishes odometry, velocity, trajectory_angle and opening_force together,
so the i-th message of each topic belongs to one tick. The odometry stamp is the deploy epoch
plus the simulated time, and the first message of a drop is the state at t = 0, so
``stamp_i - stamp_0`` is the simulated time of message i.
"""

import re

from node_helpers import (
    node_and_graph,
    PUBLISHED_ANGLE_REL,
    PUBLISHED_REL,
    stamp_ns,
    start_deploy,
)
import numpy as np
import pytest
from suite_groups import ROS_GRAPH

from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.solver import simulate_drop

pytestmark = ROS_GRAPH

NS = '/live'
NODE = f'{NS}/parafoil_opening'
RTF = 5.0


node, graph = node_and_graph(NS, 'live', clock=True)


@pytest.fixture(scope='module')
def validation_drop(venv_bin, node, graph):
    """Deploy the validation case with `deploy --wait` while the test records every topic."""
    rec = graph.recording
    assert graph.spin_until(lambda: rec.phases == ['idle'], 10.0), rec.phases
    rec.clear()
    client = start_deploy(
        venv_bin, '--node', NODE, '--real-time-factor', str(RTF), '--wait', '--timeout-s', '10'
    )
    try:
        finished = graph.spin_until(lambda: client.poll() is not None, 20.0)
        out, err = client.communicate(timeout=5.0)
    finally:
        client.kill()
    assert finished, 'deploy --wait did not return'
    # The last tick publishes the end of the drop on every topic, then the phase: wait until
    # every topic holds as many messages as odometry and the end has arrived (reliable
    # delivery may repair a lost sample late).
    graph.spin_until(lambda: 'idle' in rec.phases and rec.complete(), 10.0)
    return client.returncode, out, err, rec


@pytest.fixture(scope='module')
def reference():
    return simulate_drop(OpeningInputs())


def test_deploy_replies_with_the_prediction_and_follows_the_drop(validation_drop, reference):
    status, out, err, rec = validation_drop
    assert status == 0, err
    lines = out.splitlines()
    assert lines[0] == (
        'deployed: peak opening force 8655.0 N at 0.364 s; t_f1 1.093 s; t_f2 1.486 s'
    )
    match = re.search(
        r'drop ended: idle; largest opening force seen ([0-9.]+) N in ([0-9]+) messages', lines[-1]
    )
    assert match, out
    assert float(match.group(1)) == pytest.approx(max(rec.floats['opening_force']), rel=1e-3)
    # Two receivers of one publication, both reliable: the client saw what the test saw.
    assert int(match.group(2)) == len(rec.floats['opening_force'])


def test_phases_arrive_in_order(validation_drop):
    rec = validation_drop[3]
    assert rec.phases == ['initial_inflation', 'filling', 'gliding', 'idle']


def test_published_values_equal_the_offline_trajectory(validation_drop, reference):
    rec = validation_drop[3]
    times, floats = rec.paired()
    odometry_speed = np.array([m.twist.twist.linear.x for m in rec.odometry])
    # the pairing is right: in still air the ground velocity along body x is the airspeed
    np.testing.assert_allclose(odometry_speed, floats['velocity'], rtol=1e-14)
    altitude = np.array([m.pose.pose.position.z for m in rec.odometry])
    ref_state = np.array([reference.state_at(t) for t in times])
    ref_force = np.array([reference.force_at(t) for t in times])
    # as closely as the pure session (test_node_session.PUBLISHED_REL), through real ticks
    np.testing.assert_allclose(floats['velocity'], ref_state[:, 0], rtol=PUBLISHED_REL)
    np.testing.assert_allclose(
        floats['trajectory_angle'], ref_state[:, 1], rtol=PUBLISHED_ANGLE_REL
    )
    np.testing.assert_allclose(floats['opening_force'], ref_force, rtol=PUBLISHED_REL)
    np.testing.assert_allclose(altitude, ref_state[:, 2], rtol=PUBLISHED_REL)
    assert rec.odometry[0].header.frame_id == 'map'
    assert rec.odometry[0].child_frame_id == 'parafoil'
    assert times[0] == 0.0
    assert times[-1] == pytest.approx(reference.summary.final_time_s, abs=1e-6)


def test_largest_published_force_is_the_model_force_at_its_tick(validation_drop, reference):
    """The largest force published is the largest of the model's forces at the published
    ticks, and none exceeds the predicted peak.

    How close it comes to the peak is the ticks' spacing around it: at 5x real time and
    100 Hz, 50 ms of simulated time, 0.3 % short at worst; a tick late on a loaded machine is
    not made up, and one 18 ms late at the peak left it 1 % short in CI. Not asserted here:
    that is the machine, not the node.
    """
    times, floats = validation_drop[3].paired()
    at_ticks = np.array([reference.force_at(t) for t in times])
    assert floats['opening_force'].max() == pytest.approx(at_ticks.max(), rel=PUBLISHED_REL)
    assert floats['opening_force'].max() <= reference.summary.peak_force_n * (1 + 1e-6)


def test_every_published_tick_arrived_from_t0_to_the_end(validation_drop, reference):
    """Counts compared between what was published and what arrived, not against the clock.

    Each tick publishes odometry and the three floats; the stamps say which ticks were
    published (the first at t = 0, the last at the end of the drop), so every topic must hold
    one message per stamp, in order, none twice. Rates and gaps are measured in
    bench/bench_node.py, not here.
    """
    times, floats = validation_drop[3].paired()
    assert times[0] == 0.0
    assert times[-1] == pytest.approx(reference.summary.final_time_s, abs=1e-6)
    assert np.all(np.diff(times) > 0.0)
    assert len(times) > 2
    assert {len(values) for values in floats.values()} == {len(times)}


def test_publish_clock_stamps_the_same_simulation_clock(node, graph):
    rec = graph.recording
    result = graph.set_parameters(
        NODE, publish_clock=True, glide_duration_s=0.5, real_time_factor=10.0
    )
    assert result.result.successful, result.result.reason
    rec.clear()
    reply = graph.trigger(f'{NS}/deploy')
    assert reply.success, reply.message
    assert graph.spin_until(lambda: rec.phases[-1:] == ['idle'], 10.0), rec.phases
    # A sample lost on the way is repaired by reliable delivery, possibly late: wait for the
    # two topics to hold as many messages, not a fixed time.
    graph.spin_until(lambda: len(rec.clock_ns) == len(rec.odometry), 5.0)
    odometry_ns = [stamp_ns(m.header.stamp) for m in rec.odometry]
    assert len(rec.clock_ns) == len(odometry_ns) > 1
    assert rec.clock_ns == odometry_ns
    assert odometry_ns == sorted(odometry_ns)
    restored = graph.set_parameters(
        NODE, publish_clock=False, glide_duration_s=10.0, real_time_factor=1.0
    )
    assert restored.result.successful
