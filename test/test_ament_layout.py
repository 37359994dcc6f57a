"""A real colcon build leaves the layout that `ros2 run parafoil_sim <exe>` relies on."""

import json
import os
from pathlib import Path
import re
import shutil
import subprocess
import sys
from xml.etree import ElementTree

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
            '.venv',
            '.venv-kilted',
            '.git',
            'build',
            'install',
            'log',
            'logs',
            'out',
            '__pycache__',
            '*.egg-info',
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


#: The arguments of the launch file and their defaults (interfaces.md, "deploy").
LAUNCH_ARGUMENTS = {
    'namespace': '/parafoil',
    'params_file': '$(find-pkg-share parafoil_sim)/config/opening_node.yaml',
    'record': 'true',
    'live': 'false',
    'guidance': 'false',
    'target_latitude_deg': '47.397742',
    'target_longitude_deg': '8.545594',
}
SUBSTITUTION = re.compile(r'\$\((\S+) ([^)]*)\)')


def launch_tree(colcon_install) -> ElementTree.Element:
    path = colcon_install / 'parafoil_sim' / 'share' / 'parafoil_sim' / 'launch'
    return ElementTree.parse(path / 'parafoil.launch.xml').getroot()  # well-formed or raises


def resolve(text: str, share: Path, arguments: dict[str, str]) -> str:
    """Expand $(find-pkg-share parafoil_sim) and $(var NAME) as ros2launch would."""

    def one(match: re.Match) -> str:
        kind, value = match.group(1), match.group(2).strip()
        if kind == 'find-pkg-share':
            assert value == 'parafoil_sim', f'a launch file names package {value!r}'
            return str(share)
        assert kind == 'var', f'unexpected substitution $({kind} ...)'
        assert value in arguments, f'$(var {value}) is not a declared argument'
        return resolve(arguments[value], share, arguments)

    return SUBSTITUTION.sub(one, text)


def test_launch_file_is_installed_and_declares_its_arguments(colcon_install):
    root = launch_tree(colcon_install)
    assert root.tag == 'launch'
    declared = {arg.get('name'): arg.get('default') for arg in root.iter('arg')}
    assert declared == LAUNCH_ARGUMENTS
    assert all(arg.get('description') for arg in root.iter('arg'))


def test_everything_the_launch_file_names_exists_in_the_install(colcon_install):
    prefix = colcon_install / 'parafoil_sim'
    share = prefix / 'share' / 'parafoil_sim'
    root = launch_tree(colcon_install)
    arguments = {arg.get('name'): arg.get('default') for arg in root.iter('arg')}
    nodes = list(root.iter('node'))
    names = [node.get('exec') for node in nodes]
    assert names == ['opening_node', 'recorder', 'live_view', 'homing_guidance']
    for node in nodes:
        assert node.get('pkg') == 'parafoil_sim'
        exe = prefix / 'lib' / 'parafoil_sim' / node.get('exec')
        assert exe.is_file() and os.access(exe, os.X_OK), exe
        assert resolve(node.get('namespace'), share, arguments) == '/parafoil'
        for param in node.iter('param'):
            if 'from' in param.attrib:
                assert Path(resolve(param.get('from'), share, arguments)).is_file(), param.attrib
            else:  # a number the node's parameter of that name takes
                float(resolve(param.get('value'), share, arguments))
    recorder, live_view, guidance = nodes[1], nodes[2], nodes[3]
    assert recorder.get('if') == '$(var record)' and nodes[0].get('if') is None
    assert live_view.get('if') == '$(var live)'
    assert guidance.get('if') == '$(var guidance)'
    assert {p.get('name') for p in guidance.iter('param')} == {
        'target_latitude_deg',
        'target_longitude_deg',
    }
    for element in root.iter():  # no other substitution hides a name that is not installed
        for value in element.attrib.values():
            resolve(value, share, arguments)
