"""The Sobol study: estimators on a function with known indices, the study's own indices,
configuration checks and the command line (in process and as the installed executable)."""

import json
import os
from pathlib import Path
import subprocess

import numpy as np
from paths import REPO
import pytest
from SALib.test_functions import Ishigami
from scipy import stats

from parafoil_sim.study import sobol_study
from parafoil_sim.study.estimators import paper_design, sobol_indices
from parafoil_sim.study.study_config import (
    config_from_mapping,
    ConfigError,
    default_config_path,
    load_config,
)

# Analytic indices of the Ishigami function, a = 7, b = 0.1 (Saltelli et al. 2008).
ISHIGAMI_S1 = np.array([0.3139, 0.4424, 0.0])
ISHIGAMI_ST = np.array([0.5576, 0.4424, 0.2437])
ISHIGAMI_S13 = 0.2437


def ishigami_to_physical(unit):
    return -np.pi + 2.0 * np.pi * unit


def table4():
    return load_config(REPO / 'config' / 'sobol.yaml')


# --- estimators on a test function with known indices -------------------------------------


def test_salib_path_recovers_ishigami_indices():
    result = sobol_indices(
        Ishigami.evaluate, ['x1', 'x2', 'x3'], ishigami_to_physical, samples=4096, seed=3
    )
    assert result.evaluations == 4096 * 5
    np.testing.assert_allclose(result.S1, ISHIGAMI_S1, atol=0.03)
    np.testing.assert_allclose(result.ST, ISHIGAMI_ST, atol=0.03)
    # The intervals are honest: they are not zero and they cover the truth here.
    assert np.all(result.S1_conf > 0.0) and np.all(result.ST_conf > 0.0)
    assert np.all(np.abs(result.ST - ISHIGAMI_ST) < 2.0 * result.ST_conf + 0.01)


def test_salib_second_order_finds_the_x1_x3_interaction():
    result = sobol_indices(
        Ishigami.evaluate,
        ['x1', 'x2', 'x3'],
        ishigami_to_physical,
        samples=2048,
        seed=5,
        second_order=True,
    )
    assert result.evaluations == 2048 * 8
    assert result.S2[0, 2] == pytest.approx(ISHIGAMI_S13, abs=0.06)
    assert abs(result.S2[0, 1]) < 0.06 and abs(result.S2[1, 2]) < 0.06


def test_paper_estimators_recover_ishigami_indices():
    result = sobol_indices(
        Ishigami.evaluate,
        ['x1', 'x2', 'x3'],
        ishigami_to_physical,
        samples=8192,
        seed=11,
        method='paper',
    )
    assert result.evaluations == 8192 * 7
    np.testing.assert_allclose(result.S1, ISHIGAMI_S1, atol=0.06)
    np.testing.assert_allclose(result.ST, ISHIGAMI_ST, atol=0.06)


def test_paper_design_is_two_latin_hypercubes_crossed_column_by_column():
    n, d = 50, 3
    design = paper_design(n, d, seed=2)
    assert design.shape == (n * (2 * d + 1), d)
    a = design[:n]
    b_a = design[n : (d + 1) * n].reshape(d, n, d)
    a_b = design[(d + 1) * n :].reshape(d, n, d)
    b = b_a[0].copy()
    b[:, 0] = a_b[0][:, 0]
    for col in (a, b):  # Latin: each of the n strata of every column holds one point
        for j in range(d):
            assert sorted(np.floor(col[:, j] * n).astype(int)) == list(range(n))
    for i in range(d):
        expected_ba = b.copy()
        expected_ba[:, i] = a[:, i]
        expected_ab = a.copy()
        expected_ab[:, i] = b[:, i]
        np.testing.assert_array_equal(b_a[i], expected_ba)
        np.testing.assert_array_equal(a_b[i], expected_ab)


# --- the study itself ------------------------------------------------------------------------


def run_study(config, samples, seed, method='saltelli'):
    return sobol_indices(
        sobol_study.make_model(config),
        config.names,
        config.to_physical,
        samples=samples,
        seed=seed,
        method=method,
        num_resamples=config.num_resamples,
        conf_level=config.conf_level,
    )


def test_study_indices_are_reproducible_and_sum_sensibly():
    config = table4()
    first = run_study(config, 256, seed=7)
    again = run_study(config, 256, seed=7)
    other = run_study(config, 256, seed=8)
    for key in ('S1', 'S1_conf', 'ST', 'ST_conf'):
        np.testing.assert_array_equal(getattr(first, key), getattr(again, key))
    assert not np.allclose(first.S1, other.S1)
    assert first.names == list(config.names)
    # Nearly additive: the first-order indices carry most of the variance, none exceeds its
    # total index beyond the sampling error, and the totals do not sum far above one.
    assert 0.8 < np.sum(first.S1) < 1.1
    assert 0.9 < np.sum(first.ST) < 1.3
    assert np.all(first.S1 <= first.ST + first.S1_conf + first.ST_conf)
    # Speed and mass lead, the angle is negligible (the paper's ranking of those three).
    order = np.argsort(first.ST)[::-1]
    assert {config.names[order[0]], config.names[order[1]]} == {
        'deploy_speed_mps',
        'load_mass_kg',
    }
    assert first.ST[config.names.index('deploy_angle_deg')] < 0.02


def test_a_single_varied_input_carries_all_the_variance():
    config = config_from_mapping(
        {'inputs': {'deploy_speed_mps': {'uniform': [50.0, 80.0]}}, 'num_resamples': 20}
    )
    result = run_study(config, 128, seed=1)
    assert result.S1[0] == pytest.approx(1.0, abs=0.02)
    assert result.ST[0] == pytest.approx(1.0, abs=0.02)


def test_held_inputs_come_from_fixed_and_defaults():
    config = config_from_mapping(
        {
            'inputs': {'load_mass_kg': {'uniform': [1000.0, 2000.0]}},
            'fixed': {'canopy_area_m2': 80.0},
        }
    )
    assert config.names == ('load_mass_kg',)
    assert config.base.canopy_area_m2 == 80.0
    assert config.base.deploy_speed_mps == 40.0  # the default


# --- configuration checks --------------------------------------------------------------------


def test_table4_config_holds_the_paper_bounds():
    config = table4()
    bounds = {item.name: (item.kind.key, item.parameters) for item in config.inputs}
    assert bounds == {
        'load_mass_kg': ('uniform', (1000.0, 4000.0)),
        'canopy_area_m2': ('uniform', (100.0, 400.0)),
        'deploy_speed_mps': ('uniform', (50.0, 80.0)),
        'deploy_altitude_m': ('uniform', (100.0, 7000.0)),
        'deploy_angle_deg': ('uniform', (30.0, 90.0)),
    }
    assert default_config_path().is_file()


def test_uniform_inputs_map_by_the_affine_formula_bit_for_bit():
    """The one schema keeps the first study's map lower + (upper - lower) u, to the bit, so
    its indices (README, docs/sobol.md) are unchanged."""
    config = table4()
    u = np.random.default_rng(2).random((1000, 5))
    lower = np.array([1000.0, 100.0, 50.0, 100.0, 30.0])
    upper = np.array([4000.0, 400.0, 80.0, 7000.0, 90.0])
    np.testing.assert_array_equal(config.to_physical(u), lower + (upper - lower) * u)


@pytest.mark.parametrize(
    'inputs, message',
    [
        ({'wing_span_m': {'uniform': [1.0, 2.0]}}, 'unknown model input'),
        ({'load_mass_kg': {'uniform': [3000.0, 3000.0]}}, 'low must be below high'),
        ({'load_mass_kg': {'uniform': [4000.0, 1000.0]}}, 'low must be below high'),
        ({'load_mass_kg': {'uniform': [0.0, 100.0]}}, r'0\.01 of its probability outside'),
        ({'load_mass_kg': {'uniform': [0.0, 100.0]}}, r'the allowed \[1, 20000\] kg'),
        ({'deploy_angle_deg': {'uniform': [30.0, 120.0]}}, r'high=120\) deg puts 0\.333'),
        ({'deploy_speed_mps': {'uniform': [50.0]}}, r'expected 2 finite numbers \[low, high\]'),
        ({'deploy_speed_mps': {'uniform': [50, 'fast']}}, 'not a list of numbers'),
        ({'deploy_speed_mps': {'beta': [50, 80]}}, "unknown distribution 'beta'"),
        ({'deploy_speed_mps': {'triangular': [50, 80]}}, r'\[low, mode, high\]'),
    ],
)
def test_bad_bounds_are_refused_with_the_input_named(inputs, message):
    with pytest.raises(ConfigError, match=message):
        config_from_mapping({'inputs': inputs})


@pytest.mark.parametrize(
    'entry, written',
    [
        ({'distribution': 'uniform', 'lower': 50.0, 'upper': 80.0}, '{uniform: [50, 80]}'),
        ({'lower': 50, 'upper': 80}, '{uniform: [50, 80]}'),
        (
            {'distribution': 'triangular', 'lower': 50, 'mode': 60, 'upper': 80},
            '{triangular: [50, 60, 80]}',
        ),
    ],
)
def test_the_old_form_is_refused_with_how_to_write_it_now(tmp_path, capsys, entry, written):
    config = tmp_path / 'old.yaml'
    config.write_text(json.dumps({'inputs': {'deploy_speed_mps': entry}}))  # JSON is YAML
    assert sobol_study.main(['--config', str(config), '--out', str(tmp_path / 'o')]) == 2
    err = capsys.readouterr().err
    assert err.count('\n') == 1, err
    assert f'write deploy_speed_mps: {written}' in err, err
    assert not (tmp_path / 'o').exists()


def test_triangular_inputs_map_inside_their_bounds():
    config = config_from_mapping({'inputs': {'deploy_speed_mps': {'triangular': [50, 60, 80]}}})
    x = config.to_physical(np.linspace(0.0, 1.0, 100001)[:, None])[:, 0]
    assert x.min() == 50.0 and x.max() == 80.0
    assert np.mean(x) == pytest.approx((50.0 + 60.0 + 80.0) / 3.0, abs=0.01)
    # the inverse of the triangular CDF, written out: F(x) = (x - a)^2 / ((b - a)(c - a)) below
    # the mode c, 1 - (b - x)^2 / ((b - a)(b - c)) above it
    u = np.array([0.1, 1.0 / 3.0, 0.5, 0.9])
    left = 50.0 + np.sqrt(u * 30.0 * 10.0)
    right = 80.0 - np.sqrt((1.0 - u) * 30.0 * 20.0)
    expected = np.where(u < 10.0 / 30.0, left, right)
    np.testing.assert_allclose(config.to_physical(u[:, None])[:, 0], expected, rtol=1e-14)


def test_a_normal_input_is_its_inverse_cdf_truncated_to_the_bounds():
    """A normal input of a Sobol study maps the unit design through the normal's inverse CDF;
    one with a little probability outside the bound (under 1e-6) is truncated there."""
    config = config_from_mapping({'inputs': {'deploy_speed_mps': {'normal': [60.0, 5.0]}}})
    u = np.array([0.025, 0.5, 0.975])
    np.testing.assert_allclose(
        config.to_physical(u[:, None])[:, 0], [60.0 - 1.959964 * 5, 60.0, 60 + 1.959964 * 5]
    )
    # speed >= 10 m/s: normal(15, 1) puts Phi(-5) = 2.87e-7 below it, so it is accepted
    near = config_from_mapping({'inputs': {'deploy_speed_mps': {'normal': [15.0, 1.0]}}})
    x = near.to_physical(np.array([[0.0], [1e-12], [0.5]]))[:, 0]
    assert x[0] == 10.0 and 10.0 < x[1] < 10.1
    # the median of the truncated normal: Phi^-1(1/2 + Phi(-5) / 2), to first order
    assert x[2] == pytest.approx(
        15.0 + stats.norm.cdf(-5.0) / 2.0 / stats.norm.pdf(0.0), abs=1e-12
    )


# --- the command line, in process ------------------------------------------------------------


def test_cli_writes_the_contracted_outputs(tmp_path, capsys):
    out = tmp_path / 'run'
    status = sobol_study.main(
        ['--samples', '64', '--seed', '4', '--out', str(out), '--convergence', '16,32,64']
    )
    assert status == 0
    for name in sobol_study.RESULT_FILES + sobol_study.CONVERGENCE_FILES:
        assert (out / name).stat().st_size > 0
    record = json.loads((out / 'indices.json').read_text())
    for key in ('names', 'S1', 'S1_conf', 'ST', 'ST_conf', 'samples', 'evaluations', 'seconds'):
        assert key in record
    assert record['samples'] == 64 and record['evaluations'] == 64 * 7
    assert record['names'][0] == 'load_mass_kg'
    assert (out / 'indices.csv').read_text().splitlines()[0] == 'name,S1,S1_conf,ST,ST_conf'
    series = json.loads((out / 'convergence.json').read_text())
    assert series['samples'] == [16, 32, 64]
    assert np.array(series['ST']).shape == (3, 5)
    assert (out / 'indices.png').read_bytes()[:4] == b'\x89PNG'
    printed = capsys.readouterr().out
    assert 'deploy_speed_mps' in printed and 'sum S1' in printed


def test_cli_paper_method_and_second_order(tmp_path):
    assert (
        sobol_study.main(['--method', 'paper', '--samples', '40', '--out', str(tmp_path / 'p')])
        == 0
    )
    record = json.loads((tmp_path / 'p' / 'indices.json').read_text())
    assert record['method'] == 'paper' and record['evaluations'] == 40 * 11
    assert (
        sobol_study.main(['--second-order', '--samples', '32', '--out', str(tmp_path / 's')]) == 0
    )
    record = json.loads((tmp_path / 's' / 'indices.json').read_text())
    assert record['evaluations'] == 32 * 12 and len(record['S2']) == 5


@pytest.mark.parametrize(
    'argv, message',
    [
        (['--samples', '100'], 'not a power of two'),
        (['--samples', '0'], '--samples 0 must be >= 1'),
        (['--samples', '-8'], '--samples -8 must be >= 1'),
        (['--method', 'paper', '--samples', '3'], 'needs N >= 4'),
        (['--convergence', '16,48'], 'N = 48 is not a power of two'),
        (['--convergence', '16,x'], 'expected integers'),
        (['--method', 'paper', '--second-order'], 'needs --method saltelli'),
        (['--seed', '-1'], '--seed -1 must be >= 0'),
    ],
)
def test_cli_bad_options_exit_2_and_write_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / 'never'
    assert sobol_study.main(argv + ['--out', str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_cli_bad_config_exit_2(tmp_path, capsys):
    config = tmp_path / 'bad.yaml'
    config.write_text('inputs:\n  deploy_altitude_m: {uniform: [100, 25000]}\n')
    assert sobol_study.main(['--config', str(config), '--out', str(tmp_path / 'o')]) == 2
    err = capsys.readouterr().err
    assert 'deploy_altitude_m' in err and '25000' in err and '[0, 20000]' in err
    assert not (tmp_path / 'o').exists()


# --- the installed executable, as users start it ---------------------------------------------


def installed(venv_bin):
    exe = Path(venv_bin) / 'sobol_study'
    if not exe.exists():
        pytest.fail(f'{exe} is not installed; run make venv')
    return str(exe)


def test_installed_executable_runs_and_refuses_to_overwrite(venv_bin, tmp_path):
    exe = installed(venv_bin)
    out = tmp_path / 'study'
    env = dict(os.environ, MPLBACKEND='Agg')
    done = subprocess.run(
        [exe, '--samples', '32', '--out', str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        cwd=tmp_path,  # the installed config/sobol.yaml is found without the source tree
    )
    assert done.returncode == 0, done.stderr
    assert 'load_mass_kg' in done.stdout
    assert '%|' not in done.stderr  # no progress bar when stderr is not a terminal
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    assert set(before) == set(sobol_study.RESULT_FILES)

    again = subprocess.run(
        [exe, '--samples', '64', '--out', str(out)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        cwd=tmp_path,
    )
    assert again.returncode == 2
    assert 'already holds results' in again.stderr
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_installed_executable_bad_input_exits_2_and_writes_nothing(venv_bin, tmp_path):
    done = subprocess.run(
        [installed(venv_bin), '--samples', '1000', '--out', str(tmp_path / 'x')],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert done.returncode == 2
    assert 'N = 1000 is not a power of two' in done.stderr
    assert 'Traceback' not in done.stderr
    assert list(tmp_path.iterdir()) == []


def test_progress_bar_goes_to_a_terminal_stderr_only(tmp_path):
    import fcntl
    import pty
    import struct
    import sys
    import termios

    code = (
        'import sys; from parafoil_sim import cli; '
        'from parafoil_sim.study import sobol_study as s; '
        'cli.PROGRESS_DELAY_S = 0.0; '
        f'sys.exit(s.main(["--samples", "64", "--out", {str(tmp_path / "t")!r}]))'
    )
    leader, follower = pty.openpty()
    fcntl.ioctl(follower, termios.TIOCSWINSZ, struct.pack('HHHH', 24, 100, 0, 0))
    child = subprocess.Popen(
        [sys.executable, '-c', code], stdout=subprocess.PIPE, stderr=follower, cwd=tmp_path
    )
    os.close(follower)
    terminal = b''
    while True:
        try:
            data = os.read(leader, 4096)
        except OSError:
            break
        if not data:
            break
        terminal += data
    stdout = child.communicate(timeout=120)[0].decode()
    os.close(leader)
    assert child.returncode == 0
    assert b'sobol_study:' in terminal and b'/448' in terminal  # a bar over 64 x 7 drops
    assert 'sum S1' in stdout and '%|' not in stdout


def _computing(pid):
    """True once process ``pid`` has loaded numba's LLVM (its first batch call; Linux /proc)."""
    try:
        return 'llvmlite' in Path(f'/proc/{pid}/maps').read_text()
    except OSError:
        return False


def test_installed_executable_interrupted_exits_130_with_nothing_written(venv_bin, tmp_path):
    import signal
    import time

    out = tmp_path / 'big'
    child = subprocess.Popen(
        [installed(venv_bin), '--samples', '262144', '--out', str(out), '--no-progress'],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        start_new_session=True,  # its own process group, as a shell's foreground job
        # and Ctrl-C as a terminal delivers it: a test run started in the background (`make
        # test &`) passes SIGINT ignored to its children, and Python then never raises
        # KeyboardInterrupt
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 60.0
    while not _computing(child.pid) and child.poll() is None and time.monotonic() < deadline:
        time.sleep(0.01)  # polling for the condition: the drops are being computed
    assert _computing(child.pid), 'the command did not start computing'
    os.killpg(child.pid, signal.SIGINT)  # Ctrl-C reaches the whole foreground group
    _, err = child.communicate(timeout=60)
    assert child.returncode == 130, err
    assert 'interrupted; nothing written' in err and 'Traceback' not in err
    assert not out.exists() or not any(out.iterdir())
