"""simulate_opening's guided descent: the new options, --brakes, --wind-profile, the landing.

The landing of --json against the oracle (test/oracle.py, solve_ivp at rtol 1e-12, no
shared code) within the contract's 0.5 m; the miss distance and bearing against plane
geometry on the oracle's landing; bad files refused by name with exit 2 and no output.
"""

import csv
import json
import math

import oracle
import pytest

from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.offline import simulate_opening
from parafoil_sim.sensors.telemetry import Telemetry

SCHEDULE = [(0.0, 0.0, 0.6), (30.0, 0.5, 0.5), (45.0, 0.9, 0.1), (80.0, 0.7, 0.8), (95, 0, 0)]
PROFILE = ([0.0, 150.0, 300.0, 500.0], [1.0, 3.0, 7.0, 8.0], [0.0, -2.0, -6.0, -3.0])


def _write(path, header, rows):
    with path.open('w', newline='') as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows(rows)
    return path


def _run(capsys, *argv):
    status = simulate_opening.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.fixture
def files(tmp_path):
    brakes = _write(tmp_path / 'brakes.csv', ['time_s', 'left', 'right'], SCHEDULE)
    wind = _write(
        tmp_path / 'wind.csv', ['altitude_m', 'east_mps', 'north_mps'], zip(*PROFILE, strict=True)
    )
    return brakes, wind


def test_the_landing_is_the_oracles(files, capsys, tmp_path):
    brakes, wind = files
    target = (47.398, 8.552)
    status, out, err = _run(
        capsys, '--deploy-altitude-m', 440, '--track-heading-deg', 250, '--brakes', brakes,
        '--wind-profile', wind, '--glide-duration-s', 600, '--json',
        '--target-latitude-deg', target[0], '--target-longitude-deg', target[1],
        '--csv', tmp_path / 'series.csv',
    )  # fmt: skip
    assert status == 0, err
    summary = json.loads(out)
    reference = oracle.simulate_guided(
        {'deploy_altitude_m': 440.0, 'track_heading_deg': 250.0},
        SCHEDULE,
        oracle.WindProfile(*PROFILE),
        600.0,
    )
    assert reference.landed and reference.end_s > 120.0
    _, _, psi, _, east, north, _ = reference.final()
    landing = summary['landing']
    assert math.dist((landing['east_m'], landing['north_m']), (east, north)) < 0.5
    assert landing['time_s'] == pytest.approx(reference.end_s, abs=1e-3)
    assert landing['heading_deg'] == pytest.approx(math.degrees(psi) % 360.0, abs=1e-4)
    assert summary['final_east_m'] == landing['east_m'] and summary['landed'] is True
    # the miss: the target's local east/north (the package's own inverse of the fix, which
    # test_telemetry holds against WGS 84), then plane geometry on the oracle's landing
    t_east, t_north = Telemetry(OpeningInputs()).local_en_m(*target, 0.0)
    miss = math.hypot(east - t_east, north - t_north)
    assert landing['miss_m'] == pytest.approx(miss, abs=0.5)
    bearing = math.degrees(math.atan2(east - t_east, north - t_north)) % 360.0
    assert landing['miss_bearing_deg'] == pytest.approx(bearing, abs=0.5)
    with (tmp_path / 'series.csv').open() as stream:
        rows = list(csv.DictReader(stream))
    assert {'heading_deg', 'bank_deg', 'east_m', 'north_m', 'left_brake', 'right_brake'} <= set(
        rows[0]
    )
    assert float(rows[-1]['time_s']) == pytest.approx(reference.end_s, abs=1e-3)
    assert (float(rows[-1]['east_m']), float(rows[-1]['north_m'])) == pytest.approx(
        (east, north), abs=0.5
    )
    opened = [r for r in rows if 2.0 < float(r['time_s']) < 30.0]
    assert all((float(r['left_brake']), float(r['right_brake'])) == (0.0, 0.6) for r in opened)


def test_a_drop_that_does_not_land_has_no_landing(capsys):
    status, out, err = _run(capsys, '--json')
    assert status == 0, err
    summary = json.loads(out)
    assert summary['landing'] is None
    assert summary['final_heading_deg'] == 0.0  # no brakes: the deploy heading
    assert summary['final_east_m'] == 0.0 and summary['final_north_m'] > 0.0


@pytest.mark.parametrize(
    'header, rows, message',
    [
        (['time_s', 'left'], [(0, 1)], "no column 'right'"),
        (['time_s', 'left', 'right'], [(0, 0, 1.5)], 'right = 1.5 outside [0, 1]'),
        (['time_s', 'left', 'right'], [(0, 0, 'x')], "right = 'x' is not a number"),
        (['time_s', 'left', 'right'], [(5, 0, 0), (5, 1, 0)], 'does not increase'),
        (['time_s', 'left', 'right'], [], 'no rows'),
    ],
)
def test_a_bad_brake_file_is_refused_by_name(tmp_path, capsys, header, rows, message):
    path = _write(tmp_path / 'b.csv', header, rows)
    status, out, err = _run(capsys, '--brakes', path, '--csv', tmp_path / 'out.csv')
    assert status == 2 and out == ''
    assert message in err and str(path) in err
    assert not (tmp_path / 'out.csv').exists()


@pytest.mark.parametrize(
    'rows, message',
    [([(0, 1, 0), (0, 2, 0)], 'increase strictly'), ([(0, 'nan', 0)], 'not finite')],
)
def test_a_bad_wind_profile_is_refused_by_name(tmp_path, capsys, rows, message):
    path = _write(tmp_path / 'w.csv', ['altitude_m', 'east_mps', 'north_mps'], rows)
    status, _, err = _run(capsys, '--wind-profile', path)
    assert status == 2 and message in err


def test_ground_above_the_deploy_point_is_refused(capsys):
    status, _, err = _run(capsys, '--ground-altitude-m', 600)
    assert status == 2
    assert 'ground_altitude_m = 600 m is above deploy_altitude_m = 530 m' in err
