"""What the second outside attack broke in the offline tools (issue 28, items 5 to 8, and
issue 25's sobol_study checks), run as users run them: a user's controller that fails, sample
counts and files of rows that never end, a wind of 1e6 m/s, a cell of 200 000 characters,
plots that failed after half the results were written, a target of NaN blamed on the deploy
point, a brake command printed as its bound. Each refusal: one line, exit 2, nothing written.
"""

import csv
import json
import os
from pathlib import Path
import subprocess
import time

import pytest
import yaml

from parafoil_sim.dispersion import landing_dispersion
from parafoil_sim.dispersion.config import MAX_SAMPLES
from parafoil_sim.envelope import deploy_envelope
from parafoil_sim.guided_files import (
    MAX_BRAKE_ROWS,
    MAX_WIND_PROFILE_ROWS,
    read_brakes,
    read_wind_profile,
)
from parafoil_sim.model.geodesy import LocalTangentPlane
from parafoil_sim.model.guided import GuidedInputs, WindProfile
from parafoil_sim.model.input_specs import InputError, WIND_LIMIT_MPS
from parafoil_sim.node.brake_commands import check_command
from parafoil_sim.study import sobol_study

RELEASE = (47.397742, 8.545594)
TARGET = LocalTangentPlane(*RELEASE).geodetic_deg(150.0, 100.0, 0.0)
#: csv's default field size limit, characters.
CSV_FIELD_LIMIT = 131_072


def study(**changes) -> dict:
    """Two draws released 300 m up: a few seconds of flight each."""
    document = {
        'samples': 2,
        'seed': 0,
        'sensor_noise': False,
        'telemetry': {
            'deploy_latitude_deg': RELEASE[0],
            'deploy_longitude_deg': RELEASE[1],
            'target_latitude_deg': TARGET[0],
            'target_longitude_deg': TARGET[1],
        },
        'scatter': {'wind_scale': {'uniform': [0.5, 1.5]}},
        'fixed': {'deploy_altitude_m': 300.0},
    }
    document.update(changes)
    return document


def write_study(tmp_path: Path, document: dict) -> Path:
    path = tmp_path / 'study.yaml'
    path.write_text(yaml.safe_dump(document), encoding='utf-8')
    return path


def run(venv_bin: str, program: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    """The installed executable, with ``cwd`` on the import path (a user's controllers)."""
    env = dict(
        os.environ, PYTHONPATH=os.pathsep.join([str(cwd), os.environ.get('PYTHONPATH', '')])
    )
    return subprocess.run(
        [os.path.join(venv_bin, program), *args],
        capture_output=True,
        text=True,
        timeout=180,
        cwd=cwd,
        env=env,
    )


def refused_in_one_line(result: subprocess.CompletedProcess) -> bool:
    return (
        result.returncode == 2
        and len(result.stderr.splitlines()) == 1
        and 'Traceback' not in result.stderr
    )


def files_in(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name != '__pycache__')


def write_csv(path: Path, header: list[str], rows) -> Path:
    with path.open('w', newline='') as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows(rows)
    return path


# ----------------------------------------------------------- item 5: a user's controller
CONTROLLERS = {
    'ctl_import.py': "raise RuntimeError('broken at import')\n",
    'ctl_syntax.py': 'def update(:\n',
    'ctl_laws.py': """
from parafoil_sim.guidance.homing import BrakeCommand


class InitRaises:
    def __init__(self, settings):
        raise RuntimeError('no settings for me')

    def update(self, readings):
        return BrakeCommand(0.0, 0.0)


class UpdateRaises:
    def __init__(self, settings):
        pass

    def update(self, readings):
        raise ZeroDivisionError('my law divided by zero')


class ReturnsNone:
    def __init__(self, settings):
        pass

    def update(self, readings):
        return None


class OutOfRange:
    def __init__(self, settings):
        pass

    def update(self, readings):
        return BrakeCommand(1.5, 0.0)
""",
}


@pytest.mark.parametrize(
    ('controller', 'jobs', 'problem'),
    [
        ('ctl_import:Law', '1', 'importing ctl_import raised RuntimeError: broken at import'),
        ('ctl_syntax:Law', '1', 'importing ctl_syntax raised SyntaxError'),
        ('ctl_laws:InitRaises', '1', 'InitRaises(settings) raised RuntimeError: no settings'),
        ('ctl_laws:InitRaises', '2', 'InitRaises(settings) raised RuntimeError: no settings'),
        ('ctl_laws:UpdateRaises', '1', 'update() raised ZeroDivisionError: my law divided'),
        ('ctl_laws:UpdateRaises', '2', 'update() raised ZeroDivisionError: my law divided'),
        ('ctl_laws:ReturnsNone', '1', 'update() returned None, not brakes'),
        ('ctl_laws:ReturnsNone', '2', 'update() returned None, not brakes'),
        ('ctl_laws:OutOfRange', '1', 'its command was refused: left brake = 1.5 is outside'),
    ],
)
def test_a_failing_controller_is_named_in_one_line_and_nothing_is_written(
    venv_bin, tmp_path, controller, jobs, problem
):
    """On main: seven kinds of traceback (and the out-of-range one did not name the law)."""
    for name, text in CONTROLLERS.items():
        (tmp_path / name).write_text(text)
    config = write_study(tmp_path, study(controller=controller))
    before = files_in(tmp_path)
    args = ('--config', str(config), '--out', str(tmp_path / 'out'), '--jobs', jobs)
    result = run(venv_bin, 'landing_dispersion', *args, '--no-progress', cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert f'controller {controller}' in result.stderr or repr(controller) in result.stderr
    assert problem in result.stderr, result.stderr
    assert files_in(tmp_path) == before  # no results folder, whole or half


# ------------------------------------------------------------------ item 6: the bounds
@pytest.mark.parametrize('samples', ['1000000000000', str(10**20), '10**20', '9' * 5000])
def test_a_sample_count_past_the_bound_is_refused_naming_it(venv_bin, tmp_path, samples):
    """On main: MemoryError (1e12 drops, 43.7 TiB) and ValueError tracebacks."""
    args = ('--samples', samples, '--out', str(tmp_path / 'out'))
    result = run(venv_bin, 'landing_dispersion', *args, cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert '--samples' in result.stderr and len(result.stderr) < 300
    if samples.isdigit() and len(samples) < 100:
        assert f'at most {MAX_SAMPLES}' in result.stderr
    assert files_in(tmp_path) == []


@pytest.mark.parametrize('text', ['1000000000000', '1.0e+30', '1e30', str(10**40)])
def test_a_configured_sample_count_past_the_bound_is_refused(venv_bin, tmp_path, text):
    path = write_study(tmp_path, study())
    path.write_text(path.read_text().replace('samples: 2', f'samples: {text}'))
    result = run(venv_bin, 'landing_dispersion', '--config', str(path), cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert 'samples = ' in result.stderr and len(result.stderr) < 300
    if text.isdigit():
        assert f'at most {MAX_SAMPLES}' in result.stderr
    assert files_in(tmp_path) == ['study.yaml']


def test_the_sample_bound_itself_is_accepted():
    assert landing_dispersion.build_parser().parse_args(['--samples', str(MAX_SAMPLES)])
    from parafoil_sim.dispersion.config import config_from_mapping

    assert config_from_mapping(study(samples=MAX_SAMPLES)).samples == MAX_SAMPLES


def a_million_rows(path: Path, header: list[str], row) -> Path:
    with path.open('w') as stream:
        stream.write(','.join(header) + '\n')
        for k in range(10**6):
            stream.write(row(k))
    return path


@pytest.mark.parametrize('what', ['brakes', 'wind'])
def test_a_file_of_a_million_rows_is_refused_at_once_naming_the_limit(venv_bin, tmp_path, what):
    """On main: a brake schedule or a wind profile of 10^6 rows ran past 180 s (killed)."""
    if what == 'brakes':
        path = a_million_rows(
            tmp_path / 'brakes.csv', ['time_s', 'left', 'right'], lambda k: f'{k * 0.01},0.1,0.2\n'
        )
        option, limit = '--brakes', MAX_BRAKE_ROWS
    else:
        path = a_million_rows(
            tmp_path / 'wind.csv', ['altitude_m', 'east_mps', 'north_mps'], lambda k: f'{k},2,1\n'
        )
        option, limit = '--wind-profile', MAX_WIND_PROFILE_ROWS
    started = time.monotonic()
    result = run(venv_bin, 'simulate_opening', option, str(path), '--csv', 'series.csv',
                 cwd=tmp_path)  # fmt: skip
    assert time.monotonic() - started < 60.0
    assert refused_in_one_line(result), result.stderr
    assert f'more than {limit} rows' in result.stderr and str(path) in result.stderr
    assert not (tmp_path / 'series.csv').exists()


def test_the_row_limits_themselves_are_read(tmp_path):
    brakes = write_csv(
        tmp_path / 'b.csv',
        ['time_s', 'left', 'right'],
        [(k * 0.1, 0.1, 0.2) for k in range(MAX_BRAKE_ROWS)],
    )
    assert len(read_brakes(brakes).time_s) == MAX_BRAKE_ROWS
    wind = write_csv(
        tmp_path / 'w.csv',
        ['altitude_m', 'east_mps', 'north_mps'],
        [(k, 2.0, 1.0) for k in range(MAX_WIND_PROFILE_ROWS)],
    )
    assert len(read_wind_profile(wind)) == MAX_WIND_PROFILE_ROWS
    write_csv(wind, ['altitude_m', 'east_mps', 'north_mps'],
              [(k, 2.0, 1.0) for k in range(MAX_WIND_PROFILE_ROWS + 1)])  # fmt: skip
    with pytest.raises(InputError, match=f'more than {MAX_WIND_PROFILE_ROWS} rows'):
        read_wind_profile(wind)


@pytest.mark.parametrize('option', ['--brakes', '--wind-profile'])
def test_a_cell_past_the_csv_field_limit_is_refused_in_one_line(venv_bin, tmp_path, option):
    """On main: a ``_csv.Error: field larger than field limit (131072)`` traceback."""
    header = ['time_s', 'left', 'right'] if option == '--brakes' else ['altitude_m', 'east_mps',
                                                                         'north_mps']  # fmt: skip
    path = tmp_path / 'huge.csv'
    path.write_text(','.join(header) + '\n' + '0,0,' + '"' + '1' * (CSV_FIELD_LIMIT + 10) + '"\n')
    result = run(venv_bin, 'simulate_opening', option, str(path), cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert 'field larger than field limit' in result.stderr and str(path) in result.stderr
    assert len(result.stderr) < 400


@pytest.mark.parametrize(
    ('option', 'value'),
    [('--wind-east-mps', '1e6'), ('--wind-north-mps', '-121'), ('--wind-east-mps', '120.0001')],
)
def test_a_wind_past_its_bound_is_refused_naming_it(venv_bin, tmp_path, option, value):
    """On main ``--wind-east-mps 1e6`` was flown, 11 486 km."""
    result = run(venv_bin, 'simulate_opening', option, value, '--json', cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    name = option[2:].replace('-', '_')
    assert f'{name} = ' in result.stderr and '[-120, 120] m/s' in result.stderr
    assert result.stdout == ''


def test_the_wind_bound_is_in_the_help_and_is_accepted(venv_bin, tmp_path):
    shown = run(venv_bin, 'simulate_opening', '--help', cwd=tmp_path)
    assert '[-120, 120]' in ' '.join(shown.stdout.split())
    assert GuidedInputs(wind_east_mps=WIND_LIMIT_MPS, wind_north_mps=-WIND_LIMIT_MPS)
    with pytest.raises(InputError, match='wind profile row 1: wind_north_mps = 130 m/s'):
        WindProfile((0.0, 100.0), (1.0, 2.0), (0.0, 130.0))


def test_a_configured_wind_past_its_bound_is_refused(venv_bin, tmp_path):
    document = study()
    document['telemetry']['wind_east_mps'] = 1e6
    path = write_study(tmp_path, document)
    result = run(venv_bin, 'landing_dispersion', '--config', str(path), cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert 'telemetry: wind_east_mps = ' in result.stderr and '[-120, 120] m/s' in result.stderr
    write_csv(tmp_path / 'winds.csv', ['altitude_m', 'east_mps', 'north_mps'],
              [(0, 1, 1), (500, 300, 1)])  # fmt: skip
    path = write_study(tmp_path, study(wind_profile='winds.csv'))
    result = run(venv_bin, 'landing_dispersion', '--config', str(path), cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert 'wind profile row 1: wind_east_mps = 300 m/s' in result.stderr
    assert files_in(tmp_path) == ['study.yaml', 'winds.csv']


def test_the_node_refuses_the_same_wind():
    """The node's drop settings build the same GuidedInputs: one bound for every tool."""
    from parafoil_sim.node.drop_settings import DropSettings

    with pytest.raises(InputError, match=r'wind_north_mps = -1000 m/s is outside \[-120, 120\]'):
        DropSettings.from_values({'wind_north_mps': -1000.0})
    assert DropSettings.from_values({'wind_east_mps': 120.0}).guided.wind_east_mps == 120.0


# ------------------------------------------------------------------- item 7: the plots
def test_a_study_where_no_draw_lands_writes_its_results_and_a_figure(venv_bin, tmp_path):
    """On main: an IndexError in dispersion/plots.py after landings.json and .csv were
    written, and the half-written folder refused the rerun."""
    path = write_study(tmp_path, study(glide_duration_s=0.1))
    args = ('--config', str(path), '--out', str(tmp_path / 'out'), '--json')
    result = run(venv_bin, 'landing_dispersion', *args, cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    record = json.loads(result.stdout)
    assert record['guided']['not_landed'] == record['unguided']['not_landed'] == 2
    assert files_in(tmp_path / 'out') == ['landings.csv', 'landings.json', 'landings.png']
    assert (tmp_path / 'out' / 'landings.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def failing_figure(*args, **kwargs):
    raise RuntimeError('the figure could not be drawn')


@pytest.mark.parametrize('existing', [False, True])
def test_results_appear_whole_or_not_at_all(tmp_path, monkeypatch, existing):
    """A figure that fails after the JSON and CSV are written leaves no result behind, in a
    new folder or in one that holds other files, and the rerun is not refused."""
    from parafoil_sim.dispersion import plots

    out = tmp_path / 'out'
    if existing:
        out.mkdir()
        (out / 'notes.txt').write_text('mine')
    argv = ['--config', str(write_study(tmp_path, study())), '--out', str(out), '--no-progress']
    monkeypatch.setattr(plots, 'landings_figure', failing_figure)
    with pytest.raises(RuntimeError, match='could not be drawn'):
        landing_dispersion.main(argv)
    assert files_in(tmp_path) == (['out', 'study.yaml'] if existing else ['study.yaml'])
    if existing:
        assert sorted(p.name for p in out.iterdir()) == ['notes.txt']
    monkeypatch.undo()
    assert landing_dispersion.main(argv) == 0
    expected = ['landings.csv', 'landings.json', 'landings.png'] + (['notes.txt'] * existing)
    assert sorted(p.name for p in out.iterdir()) == expected


ONE_CELL = ('--deploy-speeds-mps', '40', '--deploy-angles-deg', '0,15')


@pytest.mark.parametrize('margin', ['1e308', '20000.5', 'inf', 'nan'])
def test_an_envelope_margin_past_its_bound_is_refused(venv_bin, tmp_path, margin):
    """On main ``--margin-m 1e308`` wrote envelope.json and .csv, then the contour levels
    failed (ValueError), and the rerun was refused."""
    result = run(venv_bin, 'deploy_envelope', *ONE_CELL, '--margin-m', margin, '--out',
                 str(tmp_path / 'out'), cwd=tmp_path)  # fmt: skip
    assert refused_in_one_line(result), result.stderr
    assert 'margin_m = ' in result.stderr
    assert files_in(tmp_path) == []


def test_an_envelope_whose_figure_fails_writes_nothing(tmp_path, monkeypatch):
    from parafoil_sim.envelope import plots

    out = tmp_path / 'out'
    argv = [*ONE_CELL, '--margin-m', '20000', '--out', str(out), '--no-progress']
    monkeypatch.setattr(plots, 'envelope_figure', failing_figure)
    with pytest.raises(RuntimeError, match='could not be drawn'):
        deploy_envelope.main(argv)
    assert files_in(tmp_path) == []
    monkeypatch.undo()
    assert deploy_envelope.main(argv) == 0  # the margin's bound itself is drawn
    assert files_in(out) == ['envelope.csv', 'envelope.json', 'envelope.png']


def test_a_sobol_study_whose_figure_fails_writes_nothing(tmp_path, monkeypatch):
    from parafoil_sim.study import plots

    out = tmp_path / 'out'
    argv = ['--samples', '16', '--out', str(out), '--no-progress', '--convergence', '8,16']
    monkeypatch.setattr(plots, 'convergence_chart', failing_figure)
    with pytest.raises(RuntimeError, match='could not be drawn'):
        sobol_study.main(argv)
    assert files_in(tmp_path) == []


# ----------------------------------------------------------------- item 8: the messages
def test_a_target_of_nan_is_refused_naming_the_target(venv_bin, tmp_path):
    """On main the refusal named deploy_latitude_deg, an option that was not given."""
    for option, other in (('--target-latitude-deg', '--target-longitude-deg'),
                          ('--target-longitude-deg', '--target-latitude-deg')):  # fmt: skip
        result = run(venv_bin, 'simulate_opening', option, 'nan', other, '8.5', cwd=tmp_path)
        assert refused_in_one_line(result), result.stderr
        name = option[2:].replace('-', '_')
        assert f'{name} = nan' in result.stderr and 'deploy_' not in result.stderr


def test_a_brake_command_just_over_one_shows_every_digit():
    """On main: ``brake_command left = 1 is outside [0, 1]``."""
    value = 1.0 + 2**-52
    command, why = check_command([value, 0.5])
    assert command is None
    assert why == f'brake_command left = {value!r} is outside [0, 1]'
    assert repr(value) == '1.0000000000000002'


# ---------------------------------------------------- issue 25: sobol_study's own checks
def test_sobol_study_refuses_a_missing_parent_like_the_other_tools(venv_bin, tmp_path):
    """On main sobol_study created ``missing/deeper/out`` (after its whole run); the other
    tools refuse a folder whose parent does not exist."""
    out = tmp_path / 'missing' / 'deeper' / 'out'
    for program, samples in (('sobol_study', 8), ('landing_dispersion', 8), ('design_loads', 64)):
        result = run(venv_bin, program, '--samples', str(samples), '--out', str(out), cwd=tmp_path)
        assert refused_in_one_line(result), (program, result.stderr)
        assert 'does not exist' in result.stderr
    assert files_in(tmp_path) == []


@pytest.mark.parametrize(
    ('args', 'message'),
    [
        (['--samples', 'many'], "--samples 'many' is not an integer"),
        (['--seed', '1.5'], "--seed '1.5' is not an integer"),
        (['--seed', '-1'], '--seed -1 must be >= 0'),
    ],
)
def test_sobol_study_reads_its_integers_like_the_other_tools(venv_bin, tmp_path, args, message):
    result = run(venv_bin, 'sobol_study', *args, '--out', str(tmp_path / 'out'), cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert message in result.stderr
    assert files_in(tmp_path) == []
