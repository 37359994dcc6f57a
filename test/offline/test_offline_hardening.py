"""What an outside attack broke in the offline tools (issue 22), run as users run them: binary
files, sample counts that cannot fit in memory, glide durations outside the node's bound,
YAML and argparse errors of many lines, a wing loading printed as its bound."""

import os
from pathlib import Path
import subprocess

from paths import REPO
import pytest
import yaml

from parafoil_sim.cli import memory_bytes
from parafoil_sim.model.parameters import (
    GLIDE_DURATION_SPEC,
    InputError,
    OpeningInputs,
    SPECS_BY_NAME,
)
from parafoil_sim.node.drop_settings import SETTINGS_BY_NAME

#: Bytes no YAML reader can decode: a NUL, invalid UTF-8 lead bytes.
BINARY = bytes([0x00, 0xFF, 0xFE, 0x9C, 0x80, 0xC3, 0x28]) * 64


def run(venv_bin: str, program: str, *args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [os.path.join(venv_bin, program), *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
    )


def refused_in_one_line(result: subprocess.CompletedProcess) -> bool:
    return (
        result.returncode == 2
        and len(result.stderr.splitlines()) == 1
        and 'Traceback' not in result.stderr
    )


@pytest.fixture
def binary_file(tmp_path) -> Path:
    path = tmp_path / 'random.bin'
    path.write_bytes(BINARY)
    return path


@pytest.mark.parametrize(
    ('program', 'option'),
    [
        ('simulate_opening', '--conditions'),
        ('sobol_study', '--config'),
        ('design_loads', '--config'),
    ],
)
def test_a_binary_file_is_refused_in_one_line(venv_bin, tmp_path, binary_file, program, option):
    """On main: a UnicodeDecodeError traceback from simulate_opening and sobol_study."""
    result = run(venv_bin, program, option, str(binary_file), cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert 'not UTF-8 text' in result.stderr and str(binary_file) in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ['random.bin']  # nothing written


@pytest.mark.parametrize(
    ('program', 'option'),
    [
        ('simulate_opening', '--conditions'),
        ('sobol_study', '--config'),
        ('design_loads', '--config'),
    ],
)
def test_bad_yaml_is_one_line_with_its_place(venv_bin, tmp_path, program, option):
    path = tmp_path / 'bad.yaml'
    path.write_text('inputs:\n  load_mass_kg: [1, 2\n  other: {\n')
    result = run(venv_bin, program, option, str(path), cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert 'is not valid YAML' in result.stderr and 'line ' in result.stderr


@pytest.mark.parametrize(
    ('program', 'args'),
    [
        ('simulate_opening', ['--no-such-option']),
        ('simulate_opening', ['--json', 'extra']),
        ('sobol_study', ['--method']),
        ('sobol_study', ['--method', 'guess']),
        ('design_loads', ['--bogus']),
    ],
)
def test_argparse_errors_are_one_line(venv_bin, tmp_path, program, args):
    """On main: argparse's usage first, up to 11 lines."""
    result = run(venv_bin, program, *args, cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert f'see {program} --help' in result.stderr


@pytest.mark.parametrize(
    ('program', 'args'),
    [
        ('design_loads', ['--samples', '1000000000000000']),
        ('sobol_study', ['--samples', str(2**40)]),
        ('sobol_study', ['--samples', '1024', '--convergence', f'512,{2**40}']),
    ],
)
def test_sample_counts_that_cannot_fit_are_refused_before_allocating(
    venv_bin, tmp_path, program, args
):
    """On main: MemoryError tracebacks (1e15 drops; 2^30 base samples)."""
    result = run(venv_bin, program, *args, '--out', str(tmp_path / 'out'), cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert 'at most' in result.stderr and 'GB of memory' in result.stderr
    assert not (tmp_path / 'out').exists()


def test_the_memory_limit_is_half_the_machine(venv_bin, tmp_path):
    """The limit named is the largest count whose arrays fit in half the physical memory."""
    result = run(venv_bin, 'design_loads', '--samples', str(10**15), cwd=tmp_path)
    limit = int(result.stderr.split('at most ')[1].split()[0])
    config = yaml.safe_load((REPO / 'config' / 'design_loads.yaml').read_text())
    dims = len(config['inputs'])
    per_drop = 8 * (dims + 3)
    assert limit == memory_bytes() // 2 // per_drop


def test_the_node_and_the_offline_tools_share_one_glide_bound():
    assert SETTINGS_BY_NAME['glide_duration_s'] is GLIDE_DURATION_SPEC
    assert (GLIDE_DURATION_SPEC.lower, GLIDE_DURATION_SPEC.upper) == (0.1, 3600.0)


@pytest.mark.parametrize('value', ['0', '0.05', '1e9', '-1', 'inf', 'nan'])
def test_simulate_opening_refuses_a_glide_outside_the_node_bound(venv_bin, tmp_path, value):
    """On main ``--glide-duration-s 0`` ran, and 1e9 ran past 120 s and 615 MB."""
    result = run(venv_bin, 'simulate_opening', '--glide-duration-s', value, cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert 'glide_duration_s' in result.stderr
    if value in ('0', '1e9'):
        assert '[0.1, 3600] s' in result.stderr


@pytest.mark.parametrize(
    ('program', 'text'),
    [
        ('sobol_study', 'inputs:\n  load_mass_kg: {uniform: [150.0, 250.0]}\n'),
        ('design_loads', 'inputs:\n  load_mass_kg: {uniform: [150.0, 250.0]}\n'),
    ],
)
@pytest.mark.parametrize('glide', ['0', '1.0e+9'])  # YAML reads 1e9 as a string
def test_study_configs_refuse_a_glide_outside_the_node_bound(
    venv_bin, tmp_path, program, text, glide
):
    path = tmp_path / 'study.yaml'
    path.write_text(text + f'glide_duration_s: {glide}\n')
    result = run(venv_bin, program, '--config', str(path), cwd=tmp_path)
    assert refused_in_one_line(result), result.stderr
    assert 'glide_duration_s' in result.stderr and '[0.1, 3600] s' in result.stderr


def test_the_glide_bounds_themselves_are_accepted(venv_bin, tmp_path):
    for value in ('0.1', '600'):
        result = run(venv_bin, 'simulate_opening', '--glide-duration-s', value, cwd=tmp_path)
        assert result.returncode == 0, result.stderr


def test_a_wing_loading_just_over_its_bound_shows_why():
    """On main: ``= 50 kg/m^2 is outside [2, 50]``, a refusal that reads like a contradiction
    (the lower bound is 1 since issue 26)."""
    area = 60.0
    mass = 50.00000000000001 * area
    assert mass / area > 50.0
    with pytest.raises(InputError, match=r'= 50\.00000000000001 kg/m\^2 is outside \[1, 50\]'):
        OpeningInputs(load_mass_kg=mass, canopy_area_m2=area)


def test_an_input_just_over_its_bound_shows_every_digit():
    upper = SPECS_BY_NAME['deploy_speed_mps'].upper
    value = upper * (1 + 2**-52)
    with pytest.raises(InputError, match=rf'= {value!r} m/s is outside'):
        SPECS_BY_NAME['deploy_speed_mps'].check(value)
    with pytest.raises(InputError, match=r'= 301 m/s is outside'):  # :g where it shows why
        SPECS_BY_NAME['deploy_speed_mps'].check(301.0)
