"""simulate_opening --descent-model: the option, the body's keys and columns, both models.

The point mass's figures against its recorded values (regression_values.py) and the guided
oracle (test/oracle.py); the rigid body's final figures against the rigid-body oracle
(test/rigid_body_oracle.py, DOP853 at rtol 1e-11), started from the guided oracle's state at
full opening by the spec's rule (rigid_body.md, "When it flies"): no code shared with the
package. The columns and keys are the spec's, named here as the contract names them.
"""

import contextlib
import csv
import io
import json
import math

import numpy as np
import oracle
import pytest
from regression_values import VALIDATION_SUMMARY
import rigid_body_oracle

from parafoil_sim.offline import simulate_opening

#: The keys and columns the contract adds (rigid_body.md, issue 26), as it names them.
NEW_KEYS = (
    'final_roll_deg',
    'final_pitch_deg',
    'final_yaw_rate_radps',
    'final_ground_speed_mps',
    'final_vertical_speed_mps',
    'final_angle_of_attack_deg',
    'final_sideslip_deg',
)
BODY_KEYS = (
    'final_roll_deg',
    'final_pitch_deg',
    'final_angle_of_attack_deg',
    'final_sideslip_deg',
)
NEW_COLUMNS = (
    'roll_deg',
    'pitch_deg',
    'roll_rate_radps',
    'pitch_rate_radps',
    'yaw_rate_radps',
    'angle_of_attack_deg',
    'sideslip_deg',
)
#: A turn right, a symmetric pull, a turn left still flown at the end, in a constant wind
#: (the rigid oracle's only wind).
GLIDE_S = 20.0
SCHEDULE = [(0.0, 0.0, 0.6), (8.0, 0.4, 0.4), (15.0, 0.7, 0.2)]
WIND = {'wind_east_mps': 3.0, 'wind_north_mps': -2.0}
CASE = ['--track-heading-deg', 30, '--wind-east-mps', 3, '--wind-north-mps', -2]


def _run(capsys, *argv):
    status = simulate_opening.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def _rows(path):
    with path.open(newline='') as stream:
        return list(csv.DictReader(stream))


@pytest.fixture(scope='module')
def brakes(tmp_path_factory):
    path = tmp_path_factory.mktemp('brakes') / 'brakes.csv'
    with path.open('w', newline='') as stream:
        writer = csv.writer(stream)
        writer.writerow(['time_s', 'left', 'right'])
        writer.writerows(SCHEDULE)  # the rows act from full opening, the times from line stretch
    return path


@pytest.mark.parametrize(
    'argv',
    [
        ['--descent-model', 'rigid'],
        ['--descent-model', ''],
        ['--descent-model', 'rigid_body', '--conditions', 'config/paper_conditions.yaml'],
    ],
)
def test_a_bad_descent_model_is_refused_in_one_line(tmp_path, capsys, argv):
    out_csv, out_png = tmp_path / 'out.csv', tmp_path / 'out.png'
    status, out, err = _run(capsys, *argv, '--csv', out_csv, '--plot', out_png, '--json')
    assert status == 2
    assert out == '' and len(err.strip().splitlines()) == 1
    assert 'descent_model' in err or '--descent-model' in err
    assert not out_csv.exists() and not out_png.exists()


def test_the_point_mass_is_the_default_and_keeps_its_keys(capsys, tmp_path):
    path = tmp_path / 'series.csv'
    status, out, err = _run(capsys, '--json', '--csv', path)
    assert status == 0, err
    default = json.loads(out)
    status, out, err = _run(capsys, '--json', '--descent-model', 'point_mass')
    assert status == 0, err
    assert json.loads(out) == default
    for key, value in VALIDATION_SUMMARY.items():  # recorded (compiled: as test_simulate_opening)
        assert default[key] == (pytest.approx(value, rel=1e-7) if type(value) is float else value)
    assert all(default[key] is None for key in BODY_KEYS)
    # still air, no brakes: the ground velocity is the air velocity of the path
    v, theta = default['final_speed_mps'], math.radians(default['final_path_angle_deg'])
    assert default['final_yaw_rate_radps'] == 0.0
    assert default['final_ground_speed_mps'] == pytest.approx(v * math.cos(theta), abs=1e-6)
    assert default['final_vertical_speed_mps'] == pytest.approx(-v * math.sin(theta), abs=1e-6)
    keys = list(default)
    at = keys.index('final_north_m')
    assert tuple(keys[at + 1 : at + 1 + len(NEW_KEYS)]) == NEW_KEYS  # beside the final_* keys
    rows = _rows(path)
    assert tuple(rows[0])[-len(NEW_COLUMNS) :] == NEW_COLUMNS
    assert all(row[c] == '' for row in rows for c in NEW_COLUMNS)
    assert float(rows[-1]['time_s']) == pytest.approx(VALIDATION_SUMMARY['final_time_s'], rel=1e-8)


def _png_size(path):
    """(width, height) of a PNG, from its IHDR chunk."""
    header = path.read_bytes()[:24]
    assert header[:8] == b'\x89PNG\r\n\x1a\n'
    return int.from_bytes(header[16:20], 'big'), int.from_bytes(header[20:24], 'big')


def test_the_point_mass_final_motion_is_the_oracles(capsys, brakes):
    argv = [*CASE, '--brakes', brakes, '--glide-duration-s', GLIDE_S, '--json']
    status, out, err = _run(capsys, *argv)
    assert status == 0, err
    summary = json.loads(out)
    values = {'track_heading_deg': 30.0, **WIND}
    reference = oracle.simulate_guided(values, SCHEDULE, None, GLIDE_S)
    assert not reference.landed
    dv, dtheta, dpsi, dh, de, dn, dphi = reference.rates(reference.end_s)
    assert abs(dpsi) > 0.01  # still turning: the yaw rate is not trivially zero
    assert summary['final_yaw_rate_radps'] == pytest.approx(dpsi, abs=1e-6)
    assert summary['final_ground_speed_mps'] == pytest.approx(math.hypot(de, dn), abs=1e-6)
    assert summary['final_vertical_speed_mps'] == pytest.approx(dh, abs=1e-6)
    assert all(summary[key] is None for key in BODY_KEYS)


@pytest.fixture(scope='module')
def rigid(tmp_path_factory, brakes):
    """The rigid body's run (--json and --csv) and the oracle's flight of the same drop."""
    path = tmp_path_factory.mktemp('rigid') / 'series.csv'
    argv = [*CASE, '--brakes', brakes, '--glide-duration-s', GLIDE_S, '--descent-model']
    summary = json.loads(_main(*argv, 'rigid_body', '--json', '--csv', path))
    # the point mass's opening (the guided oracle) to t_f2, then the body by the spec's rule
    opening = oracle.simulate_guided({'track_heading_deg': 30.0, **WIND}, (), None, 0.0)
    v, theta, psi, h, east, north, _ = opening.final()
    t_f2 = opening.end_s
    x0 = [north, east, -h, 0.0, 0.0, psi, v * math.cos(theta), 0.0, v * math.sin(theta), 0, 0, 0]
    wind_ne = (WIND['wind_north_mps'], WIND['wind_east_mps'])
    t, x, _, body = rigid_body_oracle.fly({}, x0, t_f2, t_f2 + GLIDE_S, SCHEDULE, wind_ne)
    return summary, _rows(path), (t, x, body, t_f2)


def _main(*argv):
    """simulate_opening's standard output (a module's fixture has no capsys)."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        status = simulate_opening.main([str(a) for a in argv])
    assert status == 0
    return out.getvalue()


def test_the_rigid_body_ends_where_the_oracle_ends(rigid):
    summary, _, (t, x, body, _) = rigid
    assert summary['final_time_s'] == pytest.approx(t, abs=1e-9) and not summary['landed']
    # O's position: the contract's 0.1 m; docs/rigid_body.md measures 1e-6 m after 2 min
    # (here 6e-9 m, the angles 1e-9 deg)
    assert summary['final_north_m'] == pytest.approx(x[0], abs=1e-5)
    assert summary['final_east_m'] == pytest.approx(x[1], abs=1e-5)
    assert summary['final_altitude_m'] == pytest.approx(-x[2], abs=1e-5)
    assert summary['final_roll_deg'] == pytest.approx(math.degrees(x[3]), abs=1e-6)
    assert summary['final_pitch_deg'] == pytest.approx(math.degrees(x[4]), abs=1e-6)
    assert summary['final_heading_deg'] == pytest.approx(math.degrees(x[5]) % 360.0, abs=1e-6)
    rates = body.rhs(x, 0.7, 0.2, (WIND['wind_north_mps'], WIND['wind_east_mps']))
    assert abs(rates[5]) > 0.01  # still turning
    assert summary['final_yaw_rate_radps'] == pytest.approx(rates[5], abs=1e-8)
    assert summary['final_ground_speed_mps'] == pytest.approx(math.hypot(*rates[:2]), abs=1e-7)
    assert summary['final_vertical_speed_mps'] == pytest.approx(-rates[2], abs=1e-7)
    # alpha and beta at the canopy P, from the oracle's state
    v_p = x[6:9] + np.cross(x[9:12], body.P)
    alpha = math.degrees(math.atan2(v_p[2], v_p[0]))
    beta = math.degrees(math.asin(v_p[1] / np.linalg.norm(v_p)))
    assert abs(beta) > 1e-3
    assert summary['final_angle_of_attack_deg'] == pytest.approx(alpha, abs=1e-6)
    assert summary['final_sideslip_deg'] == pytest.approx(beta, abs=1e-6)


def test_the_rigid_bodys_columns_are_filled_from_full_opening(rigid):
    summary, rows, (_, x, body, t_f2) = rigid
    before = [r for r in rows if float(r['time_s']) <= t_f2 - 1e-6]
    after = [r for r in rows if float(r['time_s']) > t_f2 + 1e-6]
    assert before and after
    assert all(r[c] == '' for r in before for c in NEW_COLUMNS)
    assert all(r[c] != '' for r in after for c in NEW_COLUMNS)
    last = {c: float(rows[-1][c]) for c in NEW_COLUMNS}
    # the cells have 9 significant digits
    assert float(rows[-1]['time_s']) == pytest.approx(summary['final_time_s'], rel=1e-8)
    assert last['roll_deg'] == pytest.approx(math.degrees(x[3]), abs=1e-4)
    assert last['pitch_deg'] == pytest.approx(math.degrees(x[4]), abs=1e-4)
    for column, k in (('roll_rate_radps', 9), ('pitch_rate_radps', 10), ('yaw_rate_radps', 11)):
        assert last[column] == pytest.approx(x[k], abs=1e-6)
    # the kinematics of the Euler angles: d psi / dt = (q sin(phi) + r cos(phi)) / cos(theta)
    phi, theta = math.radians(last['roll_deg']), math.radians(last['pitch_deg'])
    euler = last['pitch_rate_radps'] * math.sin(phi) + last['yaw_rate_radps'] * math.cos(phi)
    assert summary['final_yaw_rate_radps'] == pytest.approx(euler / math.cos(theta), abs=1e-7)
    # the swing after the opening shows in the pitch rate
    assert max(abs(float(r['pitch_rate_radps'])) for r in after) > 0.1


def test_the_rigid_bodys_plot_adds_the_swing_beside_todays_panels(tmp_path, brakes):
    plot = tmp_path / 'rigid.png'  # a short glide: the figure, not the flight
    _main('--brakes', brakes, '--glide-duration-s', 2, '--descent-model', 'rigid_body',
          '--plot', plot)  # fmt: skip
    width, height = _png_size(plot)
    # today's braked figure is three columns, 17 by 8.5 in (2:1): a fourth column widens it
    assert width / height > 1.2 * 17.0 / 8.5


def test_a_drop_that_lands_while_opening_is_the_point_mass_in_both_models(tmp_path):
    # the body starts just after t_f2: a drop down before that never flies it
    runs = {}
    for model in ('point_mass', 'rigid_body'):
        path = tmp_path / f'{model}.csv'
        argv = ['--deploy-altitude-m', 5, '--descent-model', model, '--json', '--csv', path]
        runs[model] = (json.loads(_main(*argv)), path.read_bytes())
    assert runs['rigid_body'] == runs['point_mass']
    summary = runs['rigid_body'][0]
    assert summary['landed'] and summary['final_time_s'] < summary['t_f2_s']
    assert all(summary[key] is None for key in BODY_KEYS)
