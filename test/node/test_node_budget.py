"""The deploy prediction has a wall-time budget and never keeps the node from answering.

The inputs that wedged the node (issue 12) are now refused when they are set; with the slowest
predictions still inside the box, ``abort`` is answered and SIGTERM ends the node within 1 s,
the guarantee of docs/node.md ("Limits and guarantees"), whatever was deployed. The budget
itself is checked on :class:`BudgetedPredictor` with a prediction that waits for the test.
"""

import os
import signal
import threading
import time

from node_helpers import Graph, NodeProcess
import pytest
from std_srvs.srv import Trigger
from suite_groups import ROS_GRAPH

from parafoil_sim.node.drop_settings import DropSettings
from parafoil_sim.node.prediction import BudgetedPredictor, PREDICTION_BUDGET_S, PredictionRefused

pytestmark = ROS_GRAPH

#: The guarantee under test: abort answered and SIGTERM obeyed within this, s.
ANSWER_WITHIN_S = 1.0
#: Inputs of issue 12 that wedged the node or never ended, each refused when set now.
WEDGING = (
    ('load_mass_kg', 5e-324),
    ('load_mass_kg', 1e-8),
    ('lift_area_full_ratio', 1e308),
    ('drag_area_spread_ratio', 1e308),
    ('drag_area_full_ratio', 1e308),
    ('lambda_initial', 1e308),
    ('real_time_factor', 5e-324),
    ('deploy_speed_mps', 5e-324),
)
#: Among the slowest predictions inside the box: a glide ratio of 30 from 20 km, 3600 s of
#: glide (predicted over 600 s of it: 40 to 65 ms compiled).
SLOW_BUT_VALID = {
    'deploy_altitude_m': 20000.0,
    'drag_area_full_ratio': 0.05,
    'lift_area_full_ratio': 1.5,
    'load_mass_kg': 120.0,
    'glide_duration_s': 3600.0,
}


def _never_ends(settings):
    threading.Event().wait()  # a prediction that would never end (in the worker process)


def _fails(settings):
    raise FloatingPointError('no solution')


def test_budget_refuses_naming_it_and_kills_the_worker():
    predictor = BudgetedPredictor(budget_s=0.2, function=_never_ends)
    try:
        predictor.warm_up()
        worker = predictor._process
        with pytest.raises(PredictionRefused, match='longer than its budget of 0.2 s'):
            predictor(DropSettings())
        assert not worker.is_alive()  # killed, not left computing
        assert predictor._process is not worker and predictor._process.is_alive()
    finally:
        predictor.close()


def test_prediction_errors_reach_the_caller():
    predictor = BudgetedPredictor(budget_s=30.0, function=_fails)
    try:
        with pytest.raises(FloatingPointError, match='no solution'):
            predictor(DropSettings())
    finally:
        predictor.close()


def test_real_prediction_fits_the_budget_on_the_validation_case():
    predictor = BudgetedPredictor()
    try:
        predictor.warm_up()
        prediction = predictor(DropSettings())
    finally:
        predictor.close()
    assert prediction.reply().startswith('deployed: peak opening force ')
    assert PREDICTION_BUDGET_S + 0.1 + 0.2 < ANSWER_WITHIN_S  # wait + spin + shutdown


@pytest.fixture
def slow_node(venv_bin, tmp_path):
    ns = f'/budget_{os.getpid()}'
    graph = Graph('budget_test')
    node = NodeProcess(venv_bin, tmp_path, '-r', f'__ns:={ns}')
    name = f'{ns}/parafoil_opening'
    deploy = graph.node.create_client(Trigger, f'{ns}/deploy')
    abort = graph.node.create_client(Trigger, f'{ns}/abort')
    try:
        assert deploy.wait_for_service(timeout_sec=20.0), node.output()
        assert abort.wait_for_service(timeout_sec=20.0), node.output()
        yield graph, node, name, deploy, abort
    finally:
        node.stop(signal.SIGKILL)
        graph.close()


def test_wedging_inputs_of_the_issue_are_refused_when_set(slow_node):
    graph, _, name, _, _ = slow_node
    for parameter, value in WEDGING:
        result = graph.set_parameters(name, **{parameter: value}).result
        assert not result.successful, (parameter, value)
        assert parameter in result.reason or 'range' in result.reason, result.reason


def test_abort_is_answered_within_1_s_of_a_slow_deploy(slow_node):
    graph, node, name, deploy, abort = slow_node
    assert graph.set_parameters(name, **SLOW_BUT_VALID).result.successful
    deployed = deploy.call_async(Trigger.Request())
    sent = time.monotonic()
    aborted = abort.call_async(Trigger.Request())  # queued behind the deploy's prediction
    reply = graph.answer(aborted, 10.0)
    latency = time.monotonic() - sent
    print(f'abort answered {latency:.3f} s after it was sent behind a slow deploy')
    assert reply is not None and latency < ANSWER_WITHIN_S, (latency, node.output())
    deploy_reply = graph.answer(deployed, 10.0)
    assert deploy_reply is not None
    if deploy_reply.success:  # the prediction fitted its budget: the abort ended the drop
        assert reply.success and reply.message.startswith('aborted at t = '), reply.message
    else:  # over budget on a loaded machine: refused, naming the budget
        assert f'budget of {PREDICTION_BUDGET_S:g} s' in deploy_reply.message
        assert reply.message.startswith('refused: no drop is active')
    assert node.alive()


def test_sigterm_ends_the_node_within_1_s_of_a_slow_deploy(slow_node):
    graph, node, name, deploy, _ = slow_node
    assert graph.set_parameters(name, **SLOW_BUT_VALID).result.successful
    pending = deploy.call_async(Trigger.Request())
    graph.executor.spin_once(timeout_sec=0.0)
    node.process.send_signal(signal.SIGTERM)
    sent = time.monotonic()
    status = node.process.wait(timeout=10.0)
    latency = time.monotonic() - sent
    # never answered (the node is gone): dropped before the client is destroyed, which with a
    # request still pending crashed Kilted's rclpy once at teardown (ros2/rclpy#1508)
    deploy.remove_pending_request(pending)
    print(f'SIGTERM to exit {latency:.3f} s during a slow deploy')
    assert status == 0 and latency < ANSWER_WITHIN_S, (status, latency, node.output())
    assert 'Traceback' not in node.stderr()


def test_an_open_bound_endpoint_is_refused_when_set_naming_the_input(slow_node):
    # drag_area_spread_ratio is (0, 2]: its endpoint 0 is refused when it is set (every route
    # is checked then), in the model's words, and the parameter keeps its value.
    graph, _, name, _, _ = slow_node
    before = graph.get_parameters(name, 'drag_area_spread_ratio')
    result = graph.set_parameters(name, drag_area_spread_ratio=0.0).result
    assert not result.successful
    assert result.reason == 'drag_area_spread_ratio = 0 is outside (0, 2]', result.reason
    assert graph.get_parameters(name, 'drag_area_spread_ratio') == before
