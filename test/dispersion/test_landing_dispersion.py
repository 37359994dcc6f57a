"""landing_dispersion: the configuration's refusals, the wind's scale and turn against
Galilean invariance, the statistics against numpy's order statistics of landings.csv, a
user's controller, and the installed executable (files, keys, never overwriting)."""

import csv
import json
import math
import os
from pathlib import Path
import subprocess

import numpy as np
import pytest
import yaml

from parafoil_sim.dispersion import landing_dispersion
from parafoil_sim.model.geodesy import LocalTangentPlane

RELEASE = (47.397742, 8.545594)
#: The target 150 m east and 100 m north of the release point.
TARGET = LocalTangentPlane(*RELEASE).geodetic_deg(150.0, 100.0, 0.0)
#: Keys of landings.json for each mode (issue 19), besides samples and not_landed.
MODE_KEYS = {
    'cep50_m', 'cep90_m', 'miss_median_m', 'miss_p90_m', 'miss_max_m', 'mean_east_m',
    'mean_north_m', 'fraction_within_m',
}  # fmt: skip


def study(**changes) -> dict:
    """A small study: released 300 m up, a 2 m/s wind, scattered wind and release."""
    document = {
        'samples': 6,
        'seed': 3,
        'sensor_noise': True,
        'telemetry': {
            'deploy_latitude_deg': RELEASE[0],
            'deploy_longitude_deg': RELEASE[1],
            'wind_east_mps': 2.0,
            'wind_north_mps': 0.0,
            'target_latitude_deg': TARGET[0],
            'target_longitude_deg': TARGET[1],
        },
        'scatter': {
            'wind_scale': {'uniform': [0.5, 1.5]},
            'wind_rotation_deg': {'normal': [0.0, 30.0]},
            'release_east_error_m': {'normal': [0.0, 50.0]},
            'heading_error_deg': {'uniform': [-180.0, 180.0]},
        },
        'fixed': {'deploy_altitude_m': 300.0},
    }
    document.update(changes)
    return document


def write(tmp_path: Path, document: dict, name: str = 'study.yaml') -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return path


def run(tmp_path: Path, document: dict, out: str = 'out', *args: str) -> tuple[int, dict]:
    config = write(tmp_path, document)
    status = landing_dispersion.main(
        ['--config', str(config), '--out', str(tmp_path / out), '--no-progress', *args]
    )
    record = None
    if status == 0:
        record = json.loads((tmp_path / out / 'landings.json').read_text(encoding='utf-8'))
    return status, record


def rows(tmp_path: Path, out: str = 'out') -> list[dict]:
    with open(tmp_path / out / 'landings.csv', newline='', encoding='utf-8') as stream:
        return list(csv.DictReader(stream))


# --------------------------------------------------------------------------- refusals
@pytest.mark.parametrize(
    ('change', 'named'),
    [
        ({'sampels': 10}, "'sampels'"),
        ({'scatter': {'wind_speed': {'uniform': [0, 1]}}}, "'wind_speed'"),
        ({'scatter': {'wind_scale': {'normal': [1.0, 5.0]}}}, 'scatter.wind_scale'),
        ({'scatter': {}}, '`scatter`'),
        ({'telemetry': {'wind_east_mps': 1.0}}, 'target_latitude_deg'),
        ({'telemetry': {'noise_seed': 1}}, "'noise_seed'"),
        ({'controller': 'no_such_module:Law'}, 'no_such_module'),
        ({'controller': 'parafoil_sim.guidance.controller:Nope'}, 'Nope'),
        ({'control_rate_hz': 0}, 'control_rate_hz'),
        ({'glide_duration_s': 1e6}, 'glide_duration_s'),
        ({'inputs': {'load_mass_kg': {'uniform': [-5, 10]}}}, 'inputs.load_mass_kg'),
        ({'fixed': {'wing_span_m': 3.0}}, "'wing_span_m'"),
        ({'wind_profile': 'missing.csv'}, 'missing.csv'),
        ({'sensor_noise': 'yes'}, 'sensor_noise'),
        ({'descent_model': 'six_dof'}, 'descent_model'),
    ],
)
def test_a_bad_configuration_is_refused_naming_the_entry(tmp_path, capsys, change, named):
    status, _ = run(tmp_path, study(**change))
    err = capsys.readouterr().err
    assert status == 2
    assert len(err.splitlines()) == 1 and named in err, err
    assert not (tmp_path / 'out').exists()


# ------------------------------------------------------------------ wind: scale and turn
def unguided_points(tmp_path: Path, out: str) -> np.ndarray:
    return np.array(
        [(float(r['unguided_east_m']), float(r['unguided_north_m'])) for r in rows(tmp_path, out)]
    )


@pytest.mark.parametrize('descent_model', ['point_mass', 'rigid_body'])
def test_the_unguided_drift_is_the_turned_wind_times_one_flight_time(tmp_path, descent_model):
    """In a uniform wind the motion through the air is the wind's free: a drop lands where it
    would in calm air, moved by the wind times the (same) flight time. So turned by r
    clockwise, a 3 m/s wind towards east moves every landing by one distance on the bearing
    90 + r deg; and turning calm air changes nothing. The rigid body (its plant, not the
    guided solver) too: its air frame is inertial in a constant wind (rigid_body.md)."""
    scatter = {'wind_rotation_deg': {'uniform': [-180.0, 180.0]}}
    telemetry = dict(study()['telemetry'], wind_east_mps=0.0)
    samples = 6 if descent_model == 'point_mass' else 3  # three turns of the wind suffice
    calm = study(scatter=scatter, telemetry=telemetry, sensor_noise=False, samples=samples)
    model = ('--descent-model', descent_model)
    assert run(tmp_path, calm, 'calm', *model)[0] == 0
    still = unguided_points(tmp_path, 'calm')
    assert np.ptp(still, axis=0).max() < 1e-6
    windy = study(scatter=scatter, telemetry=dict(telemetry, wind_east_mps=3.0), samples=samples)
    windy['descent_model'] = descent_model  # the config's key, as the option's
    status, document = run(tmp_path, windy, 'windy')
    assert status == 0 and document['descent_model'] == descent_model
    moved = unguided_points(tmp_path, 'windy') - still[0]
    turns = np.array([float(r['wind_rotation_deg']) for r in rows(tmp_path, 'windy')])
    distance = np.hypot(*moved.T)
    assert distance.min() > 30.0  # a 3 m/s wind over a flight of tens of seconds
    assert np.ptp(distance) < 0.01, distance
    bearing = np.degrees(np.arctan2(moved[:, 0], moved[:, 1]))
    off = (bearing - (90.0 + turns) + 180.0) % 360.0 - 180.0
    assert np.abs(off).max() < 1e-3, off


def test_the_wind_scale_moves_the_landing_along_the_wind_in_proportion(tmp_path):
    scatter = {'wind_scale': {'uniform': [0.0, 2.0]}}
    telemetry = dict(study()['telemetry'], wind_east_mps=1.5, wind_north_mps=-2.0)
    assert run(tmp_path, study(scatter=scatter, telemetry=telemetry))[0] == 0
    points = unguided_points(tmp_path, 'out')
    scale = np.array([float(r['wind_scale']) for r in rows(tmp_path)])
    # landing = calm landing + scale * wind * T: a straight line in scale, along the wind
    slope, intercept = np.polyfit(scale, points, 1)[0], np.polyfit(scale, points, 1)[1]
    assert np.abs(intercept + np.outer(scale, slope) - points).max() < 0.01
    assert math.isclose(slope[0] / slope[1], 1.5 / -2.0, rel_tol=1e-6)


# ------------------------------------------------------------------ the statistics
def test_landings_json_is_the_order_statistics_of_landings_csv(tmp_path):
    """Every figure recomputed from the CSV with numpy's inverted-CDF quantile (the order
    statistic x_(ceil(p N))), the MPI and the counts within each radius."""
    status, record = run(tmp_path, study(samples=10))
    assert status == 0
    table = rows(tmp_path)
    assert len(table) == record['samples'] == 10 and record['seed'] == 3
    for mode in ('guided', 'unguided'):
        stats = record[mode]
        assert MODE_KEYS <= set(stats) and stats['not_landed'] == 0
        east = np.array([float(r[f'{mode}_east_m']) for r in table])
        north = np.array([float(r[f'{mode}_north_m']) for r in table])
        miss = np.hypot(east, north)
        scatter = np.hypot(east - east.mean(), north - north.mean())
        expected = {
            'miss_median_m': np.quantile(miss, 0.5, method='inverted_cdf'),
            'miss_p90_m': np.quantile(miss, 0.9, method='inverted_cdf'),
            'miss_max_m': miss.max(),
            'cep50_m': np.quantile(scatter, 0.5, method='inverted_cdf'),
            'cep90_m': np.quantile(scatter, 0.9, method='inverted_cdf'),
            'mean_east_m': east.mean(),
            'mean_north_m': north.mean(),
        }
        for key, value in expected.items():
            assert stats[key] == pytest.approx(value, rel=1e-7, abs=1e-6), (mode, key)
        for radius in ('25', '50', '100', '250'):
            share = np.count_nonzero(miss <= float(radius)) / len(miss)
            assert stats['fraction_within_m'][radius] == share
    # windy draws (a 2 m/s wind scaled and turned, the heading at release unknown)
    assert record['guided']['cep50_m'] < record['unguided']['cep50_m']
    assert record['guided']['miss_median_m'] < record['unguided']['miss_median_m']


def test_a_users_controller_named_module_class_flies_the_guided_drops(tmp_path):
    """``dispersion_controllers:FullLeft`` holds full left brake: in calm air the canopy
    spirals down near where it opened, while without brakes it glides hundreds of metres."""
    telemetry = dict(study()['telemetry'], wind_east_mps=0.0)
    document = study(
        controller='dispersion_controllers:FullLeft',
        telemetry=telemetry,
        scatter={'heading_error_deg': {'uniform': [-180.0, 180.0]}},
    )
    status, record = run(tmp_path, document)
    assert status == 0 and record['controller'] == 'dispersion_controllers:FullLeft'
    table = rows(tmp_path)
    # from the release point (150 m west and 100 m south of the target)
    guided = [math.hypot(float(r['guided_east_m']) + 150, float(r['guided_north_m']) + 100)
              for r in table]  # fmt: skip
    unguided = [
        math.hypot(float(r['unguided_east_m']) + 150, float(r['unguided_north_m']) + 100)
        for r in table
    ]
    assert max(guided) < 0.25 * min(unguided), (guided, unguided)


def test_two_worker_processes_land_every_draw_where_one_does(tmp_path):
    """``--jobs 2`` flies the draws in two spawned workers (a user's controller among them,
    imported there by name): landings.csv is byte for byte that of one process."""
    document = study(samples=4, controller='dispersion_controllers:FullLeft')
    assert run(tmp_path, document, 'one')[0] == 0
    assert run(tmp_path, document, 'two', '--jobs', '2')[0] == 0
    one = (tmp_path / 'one' / 'landings.csv').read_bytes()
    assert (tmp_path / 'two' / 'landings.csv').read_bytes() == one


@pytest.mark.parametrize('jobs', ['0', 'two', '100000'])
def test_a_bad_jobs_count_is_refused(tmp_path, capsys, jobs):
    assert run(tmp_path, study(), 'out', '--jobs', jobs)[0] == 2
    assert '--jobs' in capsys.readouterr().err
    assert not (tmp_path / 'out').exists()


def test_a_bad_descent_model_option_is_refused(tmp_path, capsys):
    assert run(tmp_path, study(), 'out', '--descent-model', 'six_dof')[0] == 2
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "descent_model = 'six_dof'" in err, err
    assert not (tmp_path / 'out').exists()


# ------------------------------------------------------------- the installed executable
def test_the_installed_executable_writes_its_files_and_never_overwrites(tmp_path, venv_bin):
    config = write(tmp_path, study(samples=3))
    command = [os.path.join(venv_bin, 'landing_dispersion'), '--config', str(config), '--out',
               str(tmp_path / 'out'), '--json']  # fmt: skip
    done = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    printed = json.loads(done.stdout)
    assert printed['samples'] == 3 and set(printed) >= {'samples', 'seed', 'guided', 'unguided'}
    files = {p.name: p.read_bytes() for p in (tmp_path / 'out').iterdir()}
    assert sorted(files) == ['landings.csv', 'landings.json', 'landings.png']
    assert files['landings.png'][:8] == b'\x89PNG\r\n\x1a\n'
    again = subprocess.run(command, capture_output=True, text=True, timeout=300)
    assert again.returncode == 2 and len(again.stderr.splitlines()) == 1, again.stderr
    assert 'landings.json' in again.stderr
    assert {p.name: p.read_bytes() for p in (tmp_path / 'out').iterdir()} == files
