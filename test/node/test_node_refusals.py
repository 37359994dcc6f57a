"""Refusals of opening_node: bad parameters, deploy during a drop, abort when idle, cycles.

The node keeps running through all of them and the next valid deploy works. A failed tick is
tested in process (a stepper made to fail), since nothing makes the real one fail on demand.
"""

import math
import re
import signal

from node_helpers import Graph, node_and_graph, PUBLISHED_REL, stamp_ns
import numpy as np
import pytest
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameterTypes
from rclpy.parameter import Parameter
from suite_groups import ROS_GRAPH

from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.parameters import InputError, OpeningInputs
from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.node.opening_node import OpeningNode
from parafoil_sim.node.parameters import declarations, NUMERIC_SPECS

pytestmark = ROS_GRAPH

NS = '/refusals'
NODE = f'{NS}/parafoil_opening'


node, graph = node_and_graph(NS, 'refusals', signal.SIGTERM)


def double(value: float) -> ParameterValue:
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)


def outside_values(spec):
    values = [math.nan, math.inf, -math.inf]
    if spec.lower is not None:
        values.append(spec.lower - max(1.0, abs(spec.lower)))
    if spec.upper is not None:
        values.append(spec.upper + max(1.0, abs(spec.upper)))
    return values


ALL_NAMES = [d.name for d in declarations()]


def model_message(spec, value) -> str:
    """The refusal in the model's words, from InputSpec.check (no ROS involved)."""
    with pytest.raises(InputError) as refused:
        spec.check(value)
    return str(refused.value)


@pytest.mark.parametrize('atomically', [True, False])
def test_every_out_of_bound_value_is_refused_with_the_model_message(node, graph, atomically):
    before = graph.get_parameters(NODE, *ALL_NAMES)
    for spec in NUMERIC_SPECS:
        for value in outside_values(spec):
            if atomically:
                result = graph.set_raw(NODE, spec.name, double(value)).result
            else:
                result = graph.set_parameters(NODE, atomically=False, **{spec.name: value})[0]
            assert not result.successful, (spec.name, value)
            assert result.reason == model_message(spec, value)
            # rclpy's words never, nor a dimensionless unit printed after the bound ('] 1')
            assert 'out of range' not in result.reason
            assert not re.search(r'[\])] 1( |$)', result.reason), result.reason
        assert graph.get_parameters(NODE, *ALL_NAMES) == before, spec.name
    assert node.alive()


@pytest.mark.parametrize('spec', [s for s in NUMERIC_SPECS if s.lower_open or s.upper_open])
def test_an_open_bound_endpoint_is_refused_when_set(graph, spec):
    endpoint = spec.lower if spec.lower_open else spec.upper
    result = graph.set_raw(NODE, spec.name, double(endpoint)).result
    assert not result.successful
    assert result.reason == model_message(spec, endpoint)
    assert graph.get_parameters(NODE, spec.name) == {spec.name: spec.default}


def test_a_refused_atomic_set_changes_no_parameter(graph):
    before = graph.get_parameters(NODE, *ALL_NAMES)
    result = graph.set_parameters(NODE, load_mass_kg=150.0, deploy_speed_mps=301.0).result
    assert not result.successful
    assert result.reason == 'deploy_speed_mps = 301 m/s is outside [10, 300] m/s'
    assert graph.get_parameters(NODE, *ALL_NAMES) == before


@pytest.mark.parametrize('atomically', [True, False])
def test_an_integer_is_taken_for_a_double(graph, atomically):
    value = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=250)
    try:
        if atomically:
            assert graph.set_raw(NODE, 'load_mass_kg', value).result.successful
        else:
            assert graph.set_parameters(NODE, atomically=False, load_mass_kg=250)[0].successful
        assert graph.get_parameters(NODE, 'load_mass_kg') == {'load_mass_kg': 250.0}
        types = graph.call(
            GetParameterTypes,
            f'{NODE}/get_parameter_types',
            GetParameterTypes.Request(names=['load_mass_kg']),
        ).types
        assert list(types) == [ParameterType.PARAMETER_DOUBLE]
    finally:
        assert graph.set_parameters(NODE, load_mass_kg=200.0).result.successful


def test_a_wrong_type_is_refused(graph):
    before = graph.get_parameters(NODE, *ALL_NAMES)
    wrong = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value='heavy')
    assert not graph.set_raw(NODE, 'load_mass_kg', wrong).result.successful
    boolean = ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=True)
    assert not graph.set_raw(NODE, 'load_mass_kg', boolean).result.successful
    assert graph.get_parameters(NODE, *ALL_NAMES) == before


def test_descriptors_state_the_bound_without_a_ros_range(graph):
    request = DescribeParameters.Request(names=[s.name for s in NUMERIC_SPECS])
    descriptors = graph.call(
        DescribeParameters, f'{NODE}/describe_parameters', request
    ).descriptors
    for spec, descriptor in zip(NUMERIC_SPECS, descriptors, strict=True):
        assert spec.bound_text() in descriptor.additional_constraints
        assert descriptor.type == ParameterType.PARAMETER_DOUBLE
        assert list(descriptor.floating_point_range) == []  # docs/node.md: why
        if spec.unit == '1':
            assert descriptor.description.endswith('dimensionless')


def test_deploy_during_a_drop_and_abort_when_idle_are_refused(node, graph):
    rec = graph.recording
    reply = graph.trigger(f'{NS}/abort')
    assert not reply.success and 'no drop is active' in reply.message
    rec.clear()
    before = graph.get_parameters(NODE, *ALL_NAMES)
    assert graph.trigger(f'{NS}/deploy').success
    assert graph.spin_until(lambda: 'initial_inflation' in rec.phases, 5.0), rec.phases
    reply = graph.trigger(f'{NS}/deploy')
    assert not reply.success and 'a drop is active' in reply.message
    assert graph.get_parameters(NODE, *ALL_NAMES) == before
    aborted = graph.trigger(f'{NS}/abort')
    assert aborted.success
    abort_time_s = float(re.match(r'aborted at t = ([0-9.]+) s', aborted.message).group(1))
    assert graph.spin_until(lambda: rec.phases[-1:] == ['aborted'], 5.0), rec.phases
    reply = graph.trigger(f'{NS}/abort')
    assert not reply.success and 'phase aborted' in reply.message
    # Nothing after the abort: the next drop's first message (stamped later than any of this
    # drop) is the barrier; every message of this drop before it is from t <= the abort time.
    first = len(rec.odometry)
    epoch_ns = stamp_ns(rec.odometry[0].header.stamp)
    assert graph.trigger(f'{NS}/deploy').success
    assert graph.spin_until(lambda: rec.phases.count('initial_inflation') == 2, 5.0)
    assert graph.trigger(f'{NS}/abort').success
    assert graph.spin_until(lambda: rec.phases.count('aborted') == 2, 5.0), rec.phases
    stamps = [stamp_ns(m.header.stamp) for m in rec.odometry]
    second_epoch = stamps[first]
    old = [(t - epoch_ns) * 1e-9 for t in stamps if t < second_epoch]
    assert len(old) == first and max(old) <= abort_time_s + 5e-4, 'kept publishing'
    assert node.alive()


def peak_of(reply) -> float:
    assert reply.success, reply.message
    return float(re.match(r'deployed: peak opening force ([0-9.]+) N', reply.message).group(1))


def test_parameter_changes_during_a_drop_apply_to_the_next(graph):
    """A load set while a drop flies: that drop keeps its 200 kg, the next one has 400 kg.

    Each drop's published force is compared tick by tick with the model's (the odometry
    stamps give each tick's simulated time), not its largest sample with the peak: that
    depends on the ticks' spacing around the peak, which a loaded machine stretches.
    """
    rec = graph.recording
    light = simulate_drop(OpeningInputs(), glide_duration_s=0.3)
    heavy = simulate_drop(OpeningInputs(load_mass_kg=400.0), glide_duration_s=0.3)
    assert graph.set_parameters(NODE, glide_duration_s=0.3, real_time_factor=5.0).result.successful
    try:
        for model, during in ((light, {'load_mass_kg': 400.0}), (heavy, {})):
            assert graph.settle()  # the last drop's messages in, before they are cleared
            rec.clear()
            reply = graph.trigger(f'{NS}/deploy')
            if during:
                assert graph.set_parameters(NODE, **during).result.successful
            assert graph.spin_until(lambda: rec.phases[-1:] == ['idle'] and rec.complete(), 10.0)
            assert peak_of(reply) == pytest.approx(model.summary.peak_force_n, abs=0.05)
            times, floats = rec.paired()
            assert times[-1] == pytest.approx(model.summary.final_time_s, abs=1e-6)
            np.testing.assert_allclose(
                floats['opening_force'],
                [model.force_at(t) for t in times],
                rtol=PUBLISHED_REL,
            )
        assert light.summary.peak_force_n == pytest.approx(8655.0, abs=0.05)  # the validation
    finally:
        restored = graph.set_parameters(
            NODE, load_mass_kg=200.0, glide_duration_s=10.0, real_time_factor=1.0
        )
    assert restored.result.successful


def test_fifty_deploy_abort_cycles_leave_it_working(node, graph):
    rec = graph.recording
    assert graph.set_parameters(
        NODE, glide_duration_s=10.0, real_time_factor=1.0
    ).result.successful
    rec.clear()
    for cycle in range(50):
        deployed = graph.trigger(f'{NS}/deploy')
        assert deployed.success, (cycle, deployed.message)
        aborted = graph.trigger(f'{NS}/abort')
        assert aborted.success, (cycle, aborted.message)
    assert graph.spin_until(lambda: rec.phases[-1:] == ['aborted'], 5.0), rec.phases
    assert 'initial_inflation' in rec.phases
    assert graph.set_parameters(
        NODE, glide_duration_s=0.3, real_time_factor=10.0
    ).result.successful
    rec.clear()
    reply = graph.trigger(f'{NS}/deploy')
    assert reply.success and reply.message.startswith('deployed: peak opening force')
    assert graph.spin_until(lambda: rec.phases[-1:] == ['idle'], 10.0), rec.phases
    # The number of ticks depends on the machine's load (a late tick is not made up): only
    # that the drop ran from its start to its end is asserted here.
    assert rec.phases[0] == 'initial_inflation' and rec.odometry
    assert node.alive()


def test_a_failed_tick_aborts_the_drop_and_not_the_node(monkeypatch):
    real = GuidedStepper.advance_to

    def failing(self, t_s):
        if t_s > 0.2:
            raise ZeroDivisionError('injected failure')
        return real(self, t_s)

    monkeypatch.setattr(GuidedStepper, 'advance_to', failing)
    graph = Graph('failed_tick_test')
    ns = '/failed_tick'
    opening = OpeningNode(context=graph.context, namespace=ns)
    graph.executor.add_node(opening)
    try:
        rec = graph.subscribe(ns)
        graph.wait_matched()
        opening.set_parameters([Parameter('real_time_factor', value=5.0)])
        rec.clear()
        assert graph.trigger(f'{ns}/deploy').success
        assert graph.spin_until(lambda: rec.phases[-1:] == ['aborted'], 5.0), rec.phases
        assert not opening.active
        monkeypatch.setattr(GuidedStepper, 'advance_to', real)
        rec.clear()
        opening.set_parameters([Parameter('glide_duration_s', value=0.2)])
        assert graph.trigger(f'{ns}/deploy').success
        assert graph.spin_until(lambda: rec.phases[-1:] == ['idle'], 5.0), rec.phases
    finally:
        graph.executor.remove_node(opening)
        opening.destroy_node()
        graph.close()


def test_the_node_survived(node, graph):
    assert graph.get_parameters(NODE, 'load_mass_kg') == {'load_mass_kg': 200.0}
    assert node.alive()
