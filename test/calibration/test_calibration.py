"""calibrate_opening: known inputs recovered from model-made traces, peak targets reached,
bad input refused (in process and as the installed executable)."""

import csv
import json
import os
import subprocess

import numpy as np
from paths import REPO
import pytest

from parafoil_sim.calibration.fit import fit_peak, fit_trace, UnreachableTarget
from parafoil_sim.calibration.trace import Trace
from parafoil_sim.model import OpeningInputs, simulate_drop

TRUTH = {'inflation_exponent': 2.0, 'lambda_initial': 4.0}
PAPER_PEAK = (11061.26, 0.74)  # flight test of the paper's Ref. 17


def model_trace(values=TRUTH, step_s=1e-3, end_s=2.0):
    """The model's force at 1 kHz from the solver's dense output, point by point."""
    drop = simulate_drop(OpeningInputs(**values), glide_duration_s=1.0)
    t = np.arange(0.0, end_s + 0.5 * step_s, step_s)
    return t, np.array([drop.force_at(ti) for ti in t])


@pytest.fixture(scope='module')
def clean_trace():
    return model_trace()


def test_noise_free_trace_gives_the_inputs_back(clean_trace):
    t, f = clean_trace
    result = fit_trace(Trace(t, f, 'model'))
    assert result.converged
    for name, value in TRUTH.items():
        assert result.fitted[name] == pytest.approx(value, rel=1e-6)
        assert result.standard_errors[name] < 1e-6 * value
    assert result.residual_rms_n < 1e-3  # N, on a 9.5 kN peak
    assert result.peak_force_n == pytest.approx(np.max(f), rel=1e-4)


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_trace_with_two_percent_noise_within_standard_errors(clean_trace, seed):
    t, f = clean_trace
    sigma = 0.02 * np.max(f)
    noisy = f + sigma * np.random.default_rng(seed).standard_normal(len(t))
    result = fit_trace(Trace(t, noisy, 'noisy'))
    assert result.converged
    for name, value in TRUTH.items():
        error = result.standard_errors[name]
        assert 0.0 < error < 0.05 * value
        assert abs(result.fitted[name] - value) < 3.0 * error, (name, result.fitted, error)
    # the residual is the noise that was added
    assert result.residual_rms_n == pytest.approx(sigma, rel=0.1)


def test_standard_errors_match_the_scatter_of_repeated_fits(clean_trace):
    """Over 12 noise draws, the spread of the estimates is the quoted standard error."""
    t, f = clean_trace
    sigma = 0.02 * np.max(f)
    rng = np.random.default_rng(10)
    estimates, errors = [], []
    for _ in range(12):
        result = fit_trace(Trace(t, f + sigma * rng.standard_normal(len(t)), 'noisy'))
        estimates.append([result.fitted[n] for n in TRUTH])
        errors.append([result.standard_errors[n] for n in TRUTH])
    spread = np.std(estimates, axis=0, ddof=1)
    quoted = np.mean(errors, axis=0)
    # a sample std of 12 draws is within a factor 1.6 of the truth with >99 % probability
    assert np.all(spread < 1.6 * quoted) and np.all(spread > quoted / 1.6), (spread, quoted)


@pytest.mark.parametrize('target', [PAPER_PEAK, (9500.0, 0.5), (7000.0, 0.3)])
def test_two_target_fit_reproduces_the_targets(target):
    result = fit_peak(*target)
    assert result.converged and result.standard_errors is None
    # peak_force_n and peak_time_s are the solver's, not the batch's that was fitted
    assert result.peak_force_n == pytest.approx(target[0], rel=1e-3)
    assert result.peak_time_s == pytest.approx(target[1], rel=1e-3)
    check = simulate_drop(result.inputs).summary
    assert check.peak_force_n == pytest.approx(target[0], rel=1e-3)


def test_peak_of_known_inputs_gives_them_back():
    summary = simulate_drop(OpeningInputs(**TRUTH)).summary
    result = fit_peak(summary.peak_force_n, summary.peak_time_s)
    for name, value in TRUTH.items():
        assert result.fitted[name] == pytest.approx(value, rel=2e-3)


def test_unreachable_target_is_refused():
    # q_k (CA)_D,2 = 44.7 kN bounds what the validation case can give; 100 kN is beyond it
    with pytest.raises(UnreachableTarget, match='reaches it'):
        fit_peak(100_000.0, 0.5)


# --- the installed executable -------------------------------------------------------------


def run(venv_bin, *args, cwd=REPO):
    return subprocess.run(
        [os.path.join(venv_bin, 'calibrate_opening'), *args],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=cwd,
    )


def write_trace(path, t, f, header=('time_s', 'force_n')):
    with path.open('w', newline='') as stream:
        writer = csv.writer(stream)
        writer.writerow(header)
        writer.writerows(zip(t, f, strict=True))
    return path


def test_cli_trace_fit_json_and_plot(venv_bin, tmp_path, clean_trace):
    t, f = clean_trace
    trace = write_trace(tmp_path / 'trace.csv', t[::5], f[::5], header=('t', 'F'))
    done = run(
        venv_bin,
        '--trace',
        str(trace),
        '--time-column',
        't',
        '--force-column',
        'F',
        '--json',
        '--plot',
        str(tmp_path / 'fit.png'),
    )
    assert done.returncode == 0, done.stderr
    record = json.loads(done.stdout)
    assert set(record) == {
        'fitted',
        'standard_errors',
        'residual_rms_n',
        'peak_force_n',
        'peak_time_s',
        'measured_peak_force_n',
        'measured_peak_time_s',
        'converged',
        'evaluations',
    }
    assert record['converged'] is True and record['evaluations'] > 0
    assert record['fitted']['inflation_exponent'] == pytest.approx(2.0, rel=1e-5)
    assert set(record['standard_errors']) == {'inflation_exponent', 'lambda_initial'}
    assert (tmp_path / 'fit.png').read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_cli_peak_fit_with_a_held_input(venv_bin, tmp_path):
    done = run(
        venv_bin,
        '--target-peak-force-n',
        '11061.26',
        '--target-peak-time-s',
        '0.74',
        '--deploy-altitude-m',
        '530',
        '--json',
    )
    assert done.returncode == 0, done.stderr
    record = json.loads(done.stdout)
    assert record['standard_errors'] is None and record['residual_rms_n'] is None
    assert record['peak_force_n'] == pytest.approx(11061.26, rel=1e-3)
    assert record['measured_peak_time_s'] == 0.74


def bad_traces(tmp_path):
    t = np.arange(0.0, 0.1, 0.01)
    f = 1000.0 + t
    yield 'force_n', write_trace(tmp_path / 'c.csv', t, f, header=('time_s', 'load'))
    yield 'row 4', write_trace(tmp_path / 'm.csv', np.r_[t[:3], t[1], t[4:]], f)
    yield 'not finite', write_trace(tmp_path / 'n.csv', t, np.r_[f[:5], np.nan, f[6:]])
    yield 'fitted inputs', write_trace(tmp_path / 'o.csv', t[:2], f[:2])
    yield 'not a number', write_trace(tmp_path / 'x.csv', t, ['a'] * len(t))


def test_cli_bad_traces_exit_2_and_nothing_written(venv_bin, tmp_path):
    for needle, trace in list(bad_traces(tmp_path)):
        plot = tmp_path / 'out.png'
        done = run(venv_bin, '--trace', str(trace), '--plot', str(plot))
        assert done.returncode == 2, (needle, done.stderr)
        assert needle in done.stderr and 'Traceback' not in done.stderr
        assert not plot.exists()


@pytest.mark.parametrize(
    'args,needle',
    [
        (['--fit', 'inflation_exponent,wing_span_m'], 'wing_span_m'),
        (['--fit', 'inflation_exponent', '--inflation-exponent', '2'], 'inflation_exponent'),
        (['--fit', 'lambda_initial,lambda_initial'], 'twice'),
        (['--lambda-filling', '-1'], 'lambda_filling'),
        (['--target-peak-time-s', '0.5', '--target-peak-force-n', '1e5'], 'reaches it'),
        (['--target-peak-force-n', '9000'], '--target-peak-time-s'),
        (['--target-peak-force-n', 'nan', '--target-peak-time-s', '0.5'], 'force'),
        (['--fit', 'inflation_exponent,lambda_initial,lambda_filling'], 'at most two'),
    ],
)
def test_cli_bad_options_exit_2_and_nothing_written(venv_bin, tmp_path, args, needle):
    if '--target-peak-force-n' not in args:
        args = [*args, '--target-peak-force-n', '11061.26', '--target-peak-time-s', '0.74']
    done = run(venv_bin, *args, '--plot', str(tmp_path / 'p.png'))
    assert done.returncode == 2, done.stderr
    assert needle in done.stderr and 'Traceback' not in done.stderr
    assert list(tmp_path.iterdir()) == []


def test_cli_existing_plot_is_not_overwritten(venv_bin, tmp_path):
    plot = tmp_path / 'p.png'
    plot.write_bytes(b'keep')
    done = run(
        venv_bin,
        '--target-peak-force-n',
        '9000',
        '--target-peak-time-s',
        '0.5',
        '--plot',
        str(plot),
    )
    assert done.returncode == 2 and 'exists' in done.stderr
    assert plot.read_bytes() == b'keep'


def test_cli_non_convergence_exit_1_with_best_point(venv_bin, tmp_path):
    done = run(
        venv_bin,
        '--target-peak-force-n',
        '11061.26',
        '--target-peak-time-s',
        '0.74',
        '--max-evaluations',
        '2',
        '--plot',
        str(tmp_path / 'p.png'),
    )
    assert done.returncode == 1, done.stderr
    assert 'did not converge' in done.stderr and 'inflation_exponent = ' in done.stderr
    assert list(tmp_path.iterdir()) == []
