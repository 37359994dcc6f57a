"""deploy_envelope: the lowest deploy altitude found on the batch, checked by the solver."""

import csv
import json
import math
import os
import subprocess

import numpy as np
from paths import REPO
import pytest
import rigid_body_oracle

from parafoil_sim.envelope.search import find_envelope, TOLERANCE_M
from parafoil_sim.model.guided import GuidedInputs
from parafoil_sim.model.guided_stepper import GuidedStepper
from parafoil_sim.model.outputs import GLIDE_BAND_DEG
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


def oracle_path_angle(x: np.ndarray) -> np.ndarray:
    """Path angle below the horizon of the oracle's states (columns), rad."""
    out = []
    for state in x.T:
        velocity = rigid_body_oracle.euler_matrix(*state[3:6]) @ state[6:9]
        out.append(math.asin(velocity[2] / np.linalg.norm(velocity)))
    return np.array(out)


def oracle_glide_entry_m(inputs: OpeningInputs, glide_rad: float, window_s: float) -> float:
    """Height of the load above the ground where the oracle's body enters the band for good.

    The opening is the point mass's (the guided stepper, held to its own oracle elsewhere);
    from t_f2 the rigid-body oracle, continued below the ground, sampled every 0.5 ms.
    """
    at_f2 = GuidedStepper(inputs, GuidedInputs(), 1e-3).advance_to(inputs.t_f2_s)
    assert not at_f2.landed
    v, theta = at_f2.velocity_mps, at_f2.path_angle_rad
    x0 = np.zeros(12)
    x0[:3] = at_f2.north_m, at_f2.east_m, -at_f2.altitude_m
    x0[5], x0[6], x0[8] = at_f2.heading_rad, v * math.cos(theta), v * math.sin(theta)
    below = {**inputs.as_dict(), 'ground_altitude_m': -1000.0}
    t_f2 = inputs.t_f2_s
    _, _, pieces, body = rigid_body_oracle.fly(below, x0, t_f2, t_f2 + window_s)
    times = np.linspace(t_f2, t_f2 + window_s, int(window_s / 5e-4) + 1)
    x = pieces[0].sol(times)
    outside = np.abs(oracle_path_angle(x) - glide_rad) > math.radians(GLIDE_BAND_DEG)
    assert not outside[-1]
    entry = np.flatnonzero(outside)[-1] + 1
    return body.load_altitude(x[:, entry]) - inputs.ground_altitude_m


def test_the_rigid_bodys_altitude_is_where_the_oracles_body_enters_its_glide():
    """descent_model = rigid_body: the criterion on the body's path angle about its trim's.
    The oracle's body, flown from the same full opening at the altitude found, enters the band
    for good with its load less than the bracket (0.5 m) above the ground: its trim from its
    own flight settled (120 s), its entry to 0.5 ms against the search's 20 ms steps."""
    cell = find_envelope((40.0,), (15.0,), (200.0,), OpeningInputs(), descent_model='rigid_body')
    (found,) = cell.cells
    assert cell.descent_model == 'rigid_body' and found.min_altitude_m is not None
    x0 = np.zeros(12)
    x0[2], x0[6], x0[8] = -2000.0, 7.0, 2.0
    _, settled, _, _ = rigid_body_oracle.fly(OpeningInputs().as_dict(), x0, 0.0, 120.0)
    glide_rad = oracle_path_angle(settled[:, None])[0]
    assert math.degrees(glide_rad) == pytest.approx(16.95, abs=0.01)  # docs/rigid_body.md
    inputs = OpeningInputs(deploy_angle_deg=15.0, deploy_altitude_m=found.min_altitude_m)
    # 20 ms steps of about 2.4 m/s of sink, the trims 0.02 deg apart: within 0.1 m of (0, 0.5]
    assert -0.1 < oracle_glide_entry_m(inputs, glide_rad, 10.0) < TOLERANCE_M + 0.1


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
        (('--descent-model', 'six_dof'), "descent_model = 'six_dof' is not one of"),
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
