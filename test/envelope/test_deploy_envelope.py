"""deploy_envelope: the lowest deploy altitude found on the batch, checked by the solver."""

import csv
import json
import os
import subprocess

from paths import REPO
import pytest

from parafoil_sim.envelope.search import find_envelope, TOLERANCE_M
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.model.solver_outputs import solver_outputs


def reaches_glide(inputs: OpeningInputs) -> bool:
    """The solver's verdict: fully open and in the steady glide above the ground."""
    outputs = solver_outputs(simulate_drop(inputs))
    return outputs.altitude_loss_opening_m is not None and outputs.time_to_glide_s is not None


@pytest.fixture(scope='module')
def envelope():
    return find_envelope((30.0, 50.0), (0.0, 30.0), (200.0, 400.0), OpeningInputs())


def test_found_altitude_reaches_the_glide_and_one_metre_lower_does_not(envelope):
    """At every cell, by the adaptive solver (not the batch that found it)."""
    assert len(envelope.cells) == 8
    for cell in envelope.cells:
        assert cell.min_altitude_m is not None
        inputs = OpeningInputs(
            load_mass_kg=cell.load_mass_kg,
            deploy_speed_mps=cell.deploy_speed_mps,
            deploy_angle_deg=cell.deploy_angle_deg,
            deploy_altitude_m=cell.min_altitude_m,
        )
        assert reaches_glide(inputs), cell
        assert not reaches_glide(inputs.replace(deploy_altitude_m=cell.min_altitude_m - 1.0))
        # and the drop 1 m lower is the one that lands first, not one that never settles
        low = simulate_drop(inputs.replace(deploy_altitude_m=cell.min_altitude_m - 1.0))
        assert low.summary.landed


def test_margin_is_added(envelope):
    with_margin = find_envelope((30.0, 50.0), (0.0, 30.0), (200.0, 400.0), OpeningInputs(), 15.0)
    for a, b in zip(envelope.cells, with_margin.cells, strict=True):
        assert b.min_altitude_m == pytest.approx(a.min_altitude_m + 15.0, abs=TOLERANCE_M)


def test_trends(envelope):
    """Heavier, slower and steeper drops need more altitude (a loaded canopy flies faster)."""
    at = {(c.load_mass_kg, c.deploy_speed_mps, c.deploy_angle_deg): c.min_altitude_m
          for c in envelope.cells}  # fmt: skip
    for speed in (30.0, 50.0):
        for angle in (0.0, 30.0):
            assert at[(400.0, speed, angle)] > at[(200.0, speed, angle)]
            assert at[(200.0, 30.0, angle)] > at[(200.0, 50.0, angle)]
            assert at[(200.0, speed, 30.0)] > at[(200.0, speed, 0.0)]


def run(venv_bin, *args):
    return subprocess.run(
        [os.path.join(venv_bin, 'deploy_envelope'), '--no-progress', *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=REPO,
    )


def test_command_writes_the_three_files(venv_bin, tmp_path):
    out = tmp_path / 'envelope'
    done = run(
        venv_bin,
        '--deploy-speeds-mps',
        '30,50',
        '--deploy-angles-deg',
        '0,30',
        '--load-masses-kg',
        '200,400',
        '--margin-m',
        '10',
        '--out',
        str(out),
    )
    assert done.returncode == 0, done.stderr
    assert 'lowest deploy altitude (m), load 400 kg' in done.stdout
    record = json.loads((out / 'envelope.json').read_text())
    assert record['margin_m'] == 10.0 and record['held']['canopy_area_m2'] == 60.0
    assert 'deploy_altitude_m' not in record['held'] and 'load_mass_kg' not in record['held']
    cells = record['cells']
    assert len(cells) == 8
    assert set(cells[0]) == {'deploy_speed_mps', 'deploy_angle_deg', 'load_mass_kg',
                             'min_altitude_m'}  # fmt: skip
    rows = list(csv.DictReader((out / 'envelope.csv').open()))
    assert [float(r['min_altitude_m']) for r in rows] == [c['min_altitude_m'] for c in cells]
    assert (out / 'envelope.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    again = run(venv_bin, '--out', str(out))
    assert again.returncode == 2 and 'already holds results' in again.stderr


def test_unreachable_cells_are_null_and_blank(venv_bin, tmp_path):
    """With a 2 s glide window the path angle has not settled: no altitude reaches it."""
    out = tmp_path / 'short'
    done = run(venv_bin, '--deploy-speeds-mps', '40', '--deploy-angles-deg', '0,15',
               '--glide-duration-s', '2', '--out', str(out))  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert 'raise --glide-duration-s' in done.stdout
    cells = json.loads((out / 'envelope.json').read_text())['cells']
    assert [c['min_altitude_m'] for c in cells] == [None, None]
    rows = list(csv.DictReader((out / 'envelope.csv').open()))
    assert [r['min_altitude_m'] for r in rows] == ['', '']


@pytest.mark.parametrize(
    ('args', 'message'),
    [
        (('--deploy-speeds-mps', '40,400'), 'deploy_speed_mps = 400 m/s is outside'),
        (('--deploy-angles-deg', '0,x'), "deploy_angle_deg = 'x' is not a number"),
        (('--deploy-speeds-mps', '40,,50'), 'expected numbers separated by commas'),
        (('--load-masses-kg', '5000'), 'wing loading'),
        (('--margin-m', '-1'), 'margin_m = -1 m is outside [0, 20000] m'),
        (('--deploy-speed-mps', '40'), 'use --deploy-speeds-mps'),
        (('--deploy-altitude-m', '40'), 'it is what the envelope finds'),
        (('--load-mass-kg', '100', '--load-masses-kg', '100,200'), 'not both'),
    ],
)
def test_bad_input_is_refused_with_nothing_written(venv_bin, tmp_path, args, message):
    out = tmp_path / 'never'
    done = run(venv_bin, *args, '--out', str(out))
    assert done.returncode == 2
    assert message in done.stderr
    assert not out.exists()


def test_docs_table_of_the_validation_case_to_the_printed_digit():
    """docs/envelope.md prints the command's table: the batch gives it again, digit for digit."""
    from parafoil_sim.envelope.deploy_envelope import format_table

    docs = (REPO / 'docs' / 'envelope.md').read_text(encoding='utf-8')
    table = format_table(find_envelope((30.0, 40.0, 50.0), (0.0, 15.0, 30.0), (200.0, 400.0),
                                       OpeningInputs()))  # fmt: skip
    for line in table.splitlines()[:-1]:  # the last line holds the run's time
        assert line in docs, line
