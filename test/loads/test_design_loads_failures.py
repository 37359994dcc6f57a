"""design_loads' failures: the reefed stage skipped, drawn per drop with a probability."""

import csv
import json

from design_loads_refusals import assert_config_refused
import numpy as np
import pytest
from scipy import stats

from parafoil_sim.cli import ConfigError
from parafoil_sim.distributions import InputDistribution, Kind
from parafoil_sim.loads import design_loads
from parafoil_sim.loads.config import config_from_mapping
from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.parameters import InputSpec

#: A reefed design: the validation case held at a tenth of its canopy area for 3 s.
REEFED = {
    'inputs': {
        'load_mass_kg': {'normal': [200.0, 4.0]},
        'deploy_speed_mps': {'truncnorm': [40.0, 2.0, 34.0, 46.0]},
    },
    'fixed': {'canopy_area_m2': 60.0, 'reefing_drag_area_ratio': 0.1, 'reefing_duration_s': 3.0},
}
OUTPUTS = ('peak_force_n', 'reefed_peak_force_n', 'disreef_peak_force_n')


def reefed_study(probability=None, **changes):
    document = {**REEFED, **changes}
    if probability is not None:
        document['failures'] = {'reefing_skipped': {'bernoulli': [probability]}}
    return config_from_mapping(document)


def run(config, samples, seed):
    return design_loads.run_design_loads(config, samples, seed, outputs=OUTPUTS)


def test_the_count_of_skipped_drops_is_binomial():
    """Over a seeded run the count lies in the binomial's 99.9 % interval; same seed, same."""
    n, p = 2000, 0.05
    config = reefed_study(p)
    result = run(config, n, seed=11)
    count = int(result.flew('reefing_skipped').sum())
    low, high = stats.binom(n, p).interval(0.999)
    assert low <= count <= high, (count, low, high)
    again = run(config, n, seed=11)
    np.testing.assert_array_equal(result.failed, again.failed)
    other = run(config, n, seed=12)
    assert not np.array_equal(result.failed, other.failed)


def test_each_skipped_drop_flies_with_no_reefed_stage():
    """A skipped drop's peak is the solver's of its inputs with r = t_r = 0, to 0.1 %."""
    config = reefed_study(0.2)
    result = run(config, 60, seed=4)
    skipped = result.flew('reefing_skipped')
    assert 3 <= skipped.sum() <= 30
    for k in range(result.samples):
        drawn = dict(zip(config.names, result.inputs[k], strict=True))
        if skipped[k]:
            drawn |= {'reefing_drag_area_ratio': 0.0, 'reefing_duration_s': 0.0}
        if not skipped[k] and k % 6:
            continue  # every skipped drop and every sixth reefed one
        solved = simulate_drop(
            config.base.replace(**drawn), glide_duration_s=config.glide_duration_s
        )
        assert result.peak_force_n[k] == pytest.approx(solved.summary.peak_force_n, rel=1e-3)
        # the reefed stage's outputs: none for a skipped drop, a value for a reefed one
        assert np.isnan(result.outputs['reefed_peak_force_n'].values[k]) == bool(skipped[k])
    # skipping the reefed stage raises the peak: the reefed design's loads are far below
    assert result.peak_force_n[skipped].min() > 1.5 * result.peak_force_n[~skipped].max()


def test_every_drop_skipped_is_the_unreefed_study_to_the_bit():
    """Probability 1: the study with r and t_r held at 0, output by output."""
    n, seed = 80, 2
    fixed = {**REEFED['fixed'], 'reefing_drag_area_ratio': 0.0, 'reefing_duration_s': 0.0}
    unreefed = run(reefed_study(fixed=fixed), n, seed)
    always = run(reefed_study(1.0), n, seed)
    assert always.flew('reefing_skipped').all()
    np.testing.assert_array_equal(always.inputs, unreefed.inputs)
    for name in OUTPUTS:
        np.testing.assert_array_equal(always.outputs[name].values, unreefed.outputs[name].values)


def test_probability_zero_is_todays_study_to_the_bit(tmp_path, monkeypatch):
    """Over several chunks: the failures' draws leave the inputs' stream as it is."""
    monkeypatch.setattr(design_loads, 'CHUNK_SIZE', 32)
    n, seed = 100, 7
    today = run(reefed_study(), n, seed)
    never = run(reefed_study(0.0), n, seed)
    assert not never.flew('reefing_skipped').any()
    np.testing.assert_array_equal(never.inputs, today.inputs)
    np.testing.assert_array_equal(never.peak_time_s, today.peak_time_s)
    for name in OUTPUTS:
        np.testing.assert_array_equal(never.outputs[name].values, today.outputs[name].values)
    # with failures drawn, the drops' inputs are still today's: the two studies are paired
    sometimes = run(reefed_study(0.3), n, seed)
    np.testing.assert_array_equal(sometimes.inputs, today.inputs)
    same = ~sometimes.flew('reefing_skipped')
    np.testing.assert_array_equal(sometimes.peak_force_n[same], today.peak_force_n[same])


def test_loads_json_and_csv_record_the_failure(tmp_path):
    config = tmp_path / 'reefed.yaml'
    config.write_text(
        json.dumps({**REEFED, 'failures': {'reefing_skipped': {'bernoulli': [0.1]}}})
    )
    out = tmp_path / 'out'
    outputs = ['peak_force_n', 'reefed_peak_force_n']
    options = ['--config', str(config), '--samples', '60', '--seed', '5', '--no-progress']
    assert design_loads.main([*options, '--out', str(out), '--output', ','.join(outputs)]) == 0
    record = json.loads((out / 'loads.json').read_text())
    rows = list(csv.DictReader((out / 'loads.csv').open()))
    flew = [row for row in rows if row['reefing_skipped'] == '1']
    assert {row['reefing_skipped'] for row in rows} == {'0', '1'}
    for name in outputs:
        failure = record[name]['failures']['reefing_skipped']
        assert failure == {
            'distribution': 'bernoulli',
            'probability': 0.1,
            'unit': '1',
            'drops': len(flew),
        }
    assert all(row['reefed_peak_force_n'] == '' for row in flew)
    # without failures: no entry
    today = reefed_study()
    assert 'failures' not in design_loads.record(today, run(today, 60, seed=5))['peak_force_n']


@pytest.mark.parametrize(
    'failures,fixed,needle',
    [
        ({'reefing_skipped': {'bernoulli': [1.5]}}, None, 'within [0, 1]'),
        ({'reefing_skipped': {'bernoulli': [-0.01]}}, None, 'within [0, 1]'),
        ({'reefing_skipped': {'bernoulli': [0.1, 0.2]}}, None, 'probability'),
        ({'reefing_skipped': {'uniform': [0.0, 1.0]}}, None, 'bernoulli'),
        ({'cutter_late': {'bernoulli': [0.1]}}, None, 'reefing_skipped'),
        ({}, None, 'failures'),
        # the shipped case has no reefed stage to skip
        ({'reefing_skipped': {'bernoulli': [0.1]}}, {'canopy_area_m2': 60.0}, 'reefed stage'),
    ],
)
def test_bad_failures_are_refused_with_exit_2_and_nothing_written(
    tmp_path, capsys, failures, fixed, needle
):
    document = {**REEFED, 'failures': failures}
    if fixed is not None:
        document['fixed'] = fixed
    assert_config_refused(tmp_path, capsys, document, needle)


def test_a_varied_reefed_stage_may_be_skipped():
    """Not refused where the reefed stage is varied; a skipped drop flies r = t_r = 0."""
    config = reefed_study(
        0.1,
        inputs={
            'load_mass_kg': {'normal': [200.0, 4.0]},
            'reefing_drag_area_ratio': {'uniform': [0.08, 0.12]},
            'reefing_duration_s': {'uniform': [2.0, 4.0]},
        },
        fixed={'canopy_area_m2': 60.0},
    )
    x = np.array([[200.0, 0.1, 3.0]] * 2)
    names, rows = config.flown(x, np.array([[0.0], [1.0]]))
    assert names == config.names
    np.testing.assert_array_equal(rows, [[200.0, 0.1, 3.0], [200.0, 0.0, 0.0]])
    np.testing.assert_array_equal(x, [[200.0, 0.1, 3.0]] * 2)  # the drawn inputs kept
    result = run(config, 60, seed=1)
    assert 0 < result.flew('reefing_skipped').sum() < 60


def test_a_held_reefed_stage_is_added_as_columns():
    config = reefed_study(0.1)
    names, rows = config.flown(np.array([[200.0, 40.0]] * 2), np.array([[0.0], [1.0]]))
    assert names == (*config.names, 'reefing_drag_area_ratio', 'reefing_duration_s')
    np.testing.assert_array_equal(rows, [[200.0, 40.0, 0.1, 3.0], [200.0, 40.0, 0.0, 0.0]])


def test_the_default_inputs_have_no_reefed_stage_to_skip():
    assert OpeningInputs().reefing_drag_area_ratio == 0.0
    with pytest.raises(ConfigError, match='every drop flies it already'):
        config_from_mapping(
            {'inputs': REEFED['inputs'], 'failures': {'reefing_skipped': {'bernoulli': [0.1]}}}
        )


def test_a_bernoulli_variable_puts_nothing_outside_a_closed_range_holding_0_and_1():
    """Discrete: a value at a bound is inside a closed bound, outside an open one."""
    closed = InputSpec('x', 0.0, 0.0, 1.0, '1', 'an event')
    item = InputDistribution('x', Kind.BERNOULLI, (0.3,), closed, 'failures')
    assert item.outside_probability() == 0.0
    open_low = InputSpec('x', 1.0, 0.0, 1.0, '1', 'an event', lower_open=True)
    assert InputDistribution('x', Kind.BERNOULLI, (0.3,), open_low).outside_probability() == (
        pytest.approx(0.7)
    )
    open_high = InputSpec('x', 0.0, 0.0, 1.0, '1', 'an event', upper_open=True)
    assert InputDistribution('x', Kind.BERNOULLI, (0.3,), open_high).outside_probability() == (
        pytest.approx(0.3)
    )
    draws = item.sample(np.random.default_rng(0), 1000)
    assert set(np.unique(draws)) <= {0.0, 1.0}
