"""design_loads --output and --limit: any drop output, undefined drops as their own fraction."""

import csv
from fractions import Fraction
import json
import math

import numpy as np
from paths import REPO
import pytest

from parafoil_sim.loads import design_loads
from parafoil_sim.loads.config import load_config
from parafoil_sim.model.batch import peak_forces

SHIPPED = REPO / 'config' / 'design_loads.yaml'


def test_the_peak_force_is_the_batch_peak_to_the_bit():
    config = load_config(SHIPPED)
    result = design_loads.run_design_loads(config, samples=300, seed=5)
    expected = peak_forces(result.inputs, names=config.names, base=config.base)
    assert np.array_equal(result.peak_force_n, expected.peak_force_n)
    assert np.array_equal(result.peak_time_s, expected.peak_time_s)
    assert list(result.outputs) == ['peak_force_n']


@pytest.fixture(scope='module')
def low_drops(tmp_path_factory):
    """The shipped case released 10 to 60 m above the ground: some land before the glide."""
    root = tmp_path_factory.mktemp('low')
    config = root / 'low.yaml'
    config.write_text(
        SHIPPED.read_text().replace('{uniform: [430.0, 630.0]}', '{uniform: [10.0, 60.0]}')
    )
    out = root / 'out'
    status = design_loads.main(
        ['--config', str(config), '--samples', '400', '--seed', '3', '--out', str(out),
         '--output', 'peak_force_n,altitude_loss_to_glide_m,altitude_loss_opening_m',
         '--limit', 'altitude_loss_to_glide_m=27', '--no-progress']
    )  # fmt: skip
    assert status == 0
    rows = list(csv.DictReader((out / 'loads.csv').open()))
    return json.loads((out / 'loads.json').read_text()), rows, out


def test_one_record_per_output_in_its_unit(low_drops):
    record, rows, out = low_drops
    assert list(record) == ['peak_force_n', 'altitude_loss_to_glide_m', 'altitude_loss_opening_m']
    assert 'mean_n' in record['peak_force_n'] and 'undefined' not in record['peak_force_n']
    glide = record['altitude_loss_to_glide_m']
    assert glide['output'] == 'altitude_loss_to_glide_m' and glide['limit_m'] == 27.0
    assert set(glide['percentiles']['99']) == {'value_m', 'ci95_low_m', 'ci95_high_m'}
    for name in record:
        assert (out / f'loads_{name}.png').read_bytes()[:4] == b'\x89PNG'
    assert not (out / 'loads.png').exists()


def test_undefined_drops_are_their_own_fraction(low_drops):
    """Counted from the CSV's blank cells; the statistics are those of the other drops."""
    record, rows, _ = low_drops
    glide = record['altitude_loss_to_glide_m']
    values = [float(r['altitude_loss_to_glide_m']) for r in rows if r['altitude_loss_to_glide_m']]
    blank = len(rows) - len(values)
    assert 0 < blank < len(rows) and glide['undefined'] == blank
    assert glide['undefined_fraction']['value'] == blank / len(rows)
    low, high = glide['undefined_fraction']['ci95_low'], glide['undefined_fraction']['ci95_high']
    assert low < blank / len(rows) < high
    ordered = np.sort(values)
    k = math.ceil(Fraction(99, 100) * len(ordered))  # the order statistic x_(ceil(p N))
    assert glide['percentiles']['99']['value_m'] == pytest.approx(ordered[k - 1], rel=1e-8)
    above = sum(v > 27.0 for v in values) / len(values)
    assert glide['exceedance_probability']['value'] == pytest.approx(above, abs=1e-12)
    assert glide['mean_m'] == pytest.approx(np.mean(values), rel=1e-8)
    # fewer drops lose their opening than their glide to the ground
    assert record['altitude_loss_opening_m']['undefined'] < blank


def test_an_output_no_drop_has_is_written_and_drawn_as_such(tmp_path):
    """The shipped case has no snatch: its snatch force is undefined for every drop."""
    out = tmp_path / 'out'
    status = design_loads.main(
        ['--samples', '60', '--seed', '2', '--out', str(out), '--output',
         'peak_force_n,snatch_force_n', '--no-progress']
    )  # fmt: skip
    assert status == 0
    snatch = json.loads((out / 'loads.json').read_text())['snatch_force_n']
    assert snatch['undefined'] == 60 and snatch['undefined_fraction']['value'] == 1.0
    assert (out / 'loads_snatch_force_n.png').read_bytes()[:4] == b'\x89PNG'


@pytest.mark.parametrize(
    ('args', 'message'),
    [
        (('--output', 'time_to_glide'), "unknown output 'time_to_glide'"),
        (('--limit', 'peak_time_s=1'), 'not among --output'),
        (('--limit', 'peak_force_n'), 'expected NAME=VALUE'),
        (('--limit', 'peak_force_n=x'), "'x' is not a number"),
        (('--output', 'peak_time_s', '--limit-load-n', '9000'), 'not among --output'),
    ],
)
def test_bad_outputs_and_limits_exit_2(tmp_path, capsys, args, message):
    out = tmp_path / 'never'
    assert design_loads.main(['--samples', '100', '--out', str(out), *args]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
