"""simulate_opening, run as users run it: the installed console script."""

import csv
import json
import os
import subprocess

from paths import REPO
import pytest
from regression_values import VALIDATION_SUMMARY


def run(venv_bin, *args, cwd=REPO):
    return subprocess.run(
        [os.path.join(venv_bin, 'simulate_opening'), *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
    )


def test_json_summary_of_the_validation_case(venv_bin):
    done = run(venv_bin, '--json')
    assert done.returncode == 0, done.stderr
    summary = json.loads(done.stdout)
    # the model's recorded output (regression_values.py); test_oracle.py checks the model
    assert summary['peak_force_n'] == pytest.approx(VALIDATION_SUMMARY['peak_force_n'], rel=1e-7)
    assert summary['peak_time_s'] == pytest.approx(VALIDATION_SUMMARY['peak_time_s'], rel=1e-7)
    for key in (
        't_f1_s',
        't_f2_s',
        'peak_load_factor',
        'velocity_at_peak_mps',
        'altitude_loss_opening_m',
        'path_angle_full_open_deg',
        'final_speed_mps',
        'final_path_angle_deg',
    ):
        assert key in summary


def test_options_reach_the_model(venv_bin):
    slow = json.loads(run(venv_bin, '--json', '--deploy-speed-mps', '30').stdout)
    fast = json.loads(run(venv_bin, '--json', '--deploy-speed-mps', '60').stdout)
    assert fast['peak_force_n'] > slow['peak_force_n']
    assert fast['inputs']['deploy_speed_mps'] == 60.0


def test_csv_and_plot(venv_bin, tmp_path):
    done = run(venv_bin, '--csv', str(tmp_path / 'drop.csv'), '--plot', str(tmp_path / 'd.png'))
    assert done.returncode == 0, done.stderr
    rows = list(csv.DictReader((tmp_path / 'drop.csv').open()))
    assert float(rows[0]['time_s']) == 0.0 and float(rows[0]['velocity_mps']) == 40.0
    peak = VALIDATION_SUMMARY['peak_force_n']  # the peak time is a row of the series
    assert max(float(r['opening_force_n']) for r in rows) == pytest.approx(peak, rel=1e-7)
    assert (tmp_path / 'd.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_paper_conditions_table(venv_bin, tmp_path):
    done = run(
        venv_bin,
        '--conditions',
        'config/paper_conditions.yaml',
        '--json',
        '--plot',
        str(tmp_path / 't3.png'),
    )
    assert done.returncode == 0, done.stderr
    rows = json.loads(done.stdout)
    assert [r['id'] for r in rows] == list(range(1, 21))
    groups = sorted(p.name for p in tmp_path.glob('t3_*.png'))
    assert groups == [
        't3_canopy_area.png',
        't3_deploy_altitude.png',
        't3_deploy_angle.png',
        't3_deploy_speed.png',
        't3_load_mass.png',
    ]


@pytest.mark.parametrize(
    'args,name',
    [
        (['--load-mass-kg', '0'], 'load_mass_kg'),
        (['--deploy-speed-mps', 'nan'], 'deploy_speed_mps'),
        (['--deploy-altitude-m', 'inf'], 'deploy_altitude_m'),
        (['--deploy-angle-deg', '91'], 'deploy_angle_deg'),
        (['--inflation-exponent', 'two'], 'inflation_exponent'),
        (['--glide-duration-s', '-1'], 'glide_duration_s'),
    ],
)
def test_bad_input_exit_2_and_no_file(venv_bin, tmp_path, args, name):
    out = tmp_path / 'out.csv'
    done = run(venv_bin, *args, '--csv', str(out), '--plot', str(tmp_path / 'p.png'))
    assert done.returncode == 2
    assert name in done.stderr
    assert list(tmp_path.iterdir()) == []


def test_bad_conditions_file_names_the_row(venv_bin, tmp_path):
    table = tmp_path / 'c.yaml'
    table.write_text('conditions:\n  - {id: 7, canopy_area_m2: -5}\n')
    done = run(venv_bin, '--conditions', str(table), '--csv', str(tmp_path / 'o.csv'))
    assert done.returncode == 2
    assert 'condition 7' in done.stderr and 'canopy_area_m2' in done.stderr
    assert not (tmp_path / 'o.csv').exists()


def test_json_has_pflanz_beside_the_model(venv_bin):
    summary = json.loads(run(venv_bin, '--json').stdout)
    assert summary['pflanz_peak_force_n'] == pytest.approx(
        summary['pflanz_x1']
        * 0.5
        * summary_density(summary['inputs']['deploy_altitude_m'])
        * 40.0**2
        * 48.0,
        rel=1e-9,
    )
    assert 0.0 < summary['pflanz_x1'] < 1.0 and summary['ballistic_parameter'] > 0.0
    text = run(venv_bin).stdout
    assert 'pflanz_peak_force_n' in text and 'model peak / Pflanz peak' in text


def summary_density(altitude_m):
    from parafoil_sim.model.atmosphere import density_kgpm3

    return float(density_kgpm3(altitude_m))


def test_csv_is_never_overwritten(venv_bin, tmp_path):
    out = tmp_path / 'drop.csv'
    out.write_text('keep me\n')
    done = run(venv_bin, '--csv', str(out))
    assert done.returncode == 2 and str(out) in done.stderr
    assert out.read_text() == 'keep me\n'
    plot = tmp_path / 't3_load_mass.png'
    plot.write_bytes(b'keep')
    done = run(
        venv_bin,
        '--conditions',
        'config/paper_conditions.yaml',
        '--plot',
        str(tmp_path / 't3.png'),
    )
    assert done.returncode == 2 and 't3_load_mass.png' in done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ['drop.csv', 't3_load_mass.png']


def test_touchdown_row_of_table3(venv_bin, tmp_path):
    """Condition 13 lands 0.17 s after line stretch, before t_f1: the rows say so."""
    done = run(
        venv_bin, '--conditions', 'config/paper_conditions.yaml', '--csv', str(tmp_path / 't.csv')
    )
    assert done.returncode == 0, done.stderr
    row13 = next(line for line in done.stdout.splitlines() if line.split()[0] == '13')
    assert 'True' in row13.split()
    rows = {int(r['id']): r for r in csv.DictReader((tmp_path / 't.csv').open())}
    assert rows[13]['landed'] == 'True' and rows[13]['t_f1_s'] == '' and rows[13]['t_f2_s'] == ''
    assert rows[14]['landed'] == 'False' and float(rows[14]['t_f1_s']) > 0.0
    records = {
        r['id']: r
        for r in json.loads(
            run(venv_bin, '--conditions', 'config/paper_conditions.yaml', '--json').stdout
        )
    }
    assert records[13]['landed'] is True
    assert records[13]['t_f1_s'] is None and records[13]['t_f2_s'] is None
    assert records[13]['peak_time_s'] < 0.2
    assert all(records[i]['landed'] is False for i in records if i != 13)
    assert all(records[i]['pflanz_peak_force_n'] > 0.0 for i in records)
