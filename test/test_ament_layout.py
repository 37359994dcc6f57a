"""A real colcon build leaves the layout that `ros2 run parafoil_sim <exe>` relies on."""

import json
import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest

REPO = Path(__file__).resolve().parents[1]
EXECUTABLES = ('opening_node', 'recorder', 'deploy', 'simulate_opening', 'sobol_study')


@pytest.fixture(scope='module')
def colcon_install(tmp_path_factory):
    work = tmp_path_factory.mktemp('ws')
    src = work / 'src' / 'parafoil_sim'
    shutil.copytree(
        REPO,
        src,
        ignore=shutil.ignore_patterns(
            '.venv', '.git', 'build', 'install', 'log', 'logs', 'out', '__pycache__', '*.egg-info'
        ),
    )
    colcon = os.path.join(os.path.dirname(sys.executable), 'colcon')
    done = subprocess.run(
        [colcon, 'build', '--base-paths', 'src'],
        cwd=work,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    return work / 'install'


def test_every_console_script_is_under_lib_package(colcon_install):
    lib = colcon_install / 'parafoil_sim' / 'lib' / 'parafoil_sim'
    for name in EXECUTABLES:
        assert (lib / name).is_file() and os.access(lib / name, os.X_OK), name


def test_package_is_in_the_ament_index(colcon_install):
    prefix = colcon_install / 'parafoil_sim'
    assert (
        prefix / 'share' / 'ament_index' / 'resource_index' / 'packages' / 'parafoil_sim'
    ).is_file()
    assert (prefix / 'share' / 'parafoil_sim' / 'package.xml').is_file()
    assert (prefix / 'share' / 'parafoil_sim' / 'config' / 'paper_conditions.yaml').is_file()


def test_ros2_run_lookup_finds_and_runs_simulate_opening(colcon_install):
    """The lookup of `ros2 run`: ament index prefix, then lib/<package>/<executable>."""
    env = dict(os.environ)
    env['AMENT_PREFIX_PATH'] = f'{colcon_install / "parafoil_sim"}:{sys.prefix}'
    find = (
        'from ament_index_python.packages import get_package_prefix; '
        'print(get_package_prefix("parafoil_sim"))'
    )
    prefix = subprocess.run(
        [sys.executable, '-c', find],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        check=True,
    ).stdout.strip()
    assert Path(prefix) == colcon_install / 'parafoil_sim'
    exe = Path(prefix) / 'lib' / 'parafoil_sim' / 'simulate_opening'
    env['PYTHONPATH'] = str(next((Path(prefix) / 'lib').glob('python3*/site-packages')))
    done = subprocess.run(
        [str(exe), '--json'],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=colcon_install,
    )
    assert done.returncode == 0, done.stderr
    assert json.loads(done.stdout)['peak_force_n'] == pytest.approx(8655.0, abs=0.5)
