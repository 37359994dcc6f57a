"""sobol_study --output: any drop output, several on one design, refused when undefined."""

import json

import numpy as np
from paths import REPO
import pytest

from parafoil_sim.model.solver import simulate_drop
from parafoil_sim.study import sobol_study
from parafoil_sim.study.estimators import METHODS, sobol_indices
from parafoil_sim.study.study_config import load_config

TABLE4 = REPO / 'config' / 'sobol.yaml'
KEYS = ('S1', 'S1_conf', 'ST', 'ST_conf', 'output_mean', 'output_std')


@pytest.fixture(scope='module')
def raised(tmp_path_factory):
    """Table 4 with the altitudes raised to 500-7000 m: every drop opens in the air."""
    text = TABLE4.read_text().replace('{uniform: [100.0, 7000.0]}', '{uniform: [500.0, 7000.0]}')
    assert text != TABLE4.read_text()
    path = tmp_path_factory.mktemp('config') / 'raised.yaml'
    path.write_text(text)
    return path


def study(out, *args):
    return sobol_study.main(['--samples', '64', '--seed', '4', '--out', str(out), *args])


def test_peak_force_gives_todays_indices_to_the_bit(tmp_path):
    """The default output through the new path equals the peak_forces path, bit for bit."""
    config = load_config(TABLE4)
    today = sobol_indices(
        sobol_study.make_model(config),  # peak_forces, as before the outputs
        config.names,
        config.to_physical,
        samples=64,
        seed=4,
        num_resamples=config.num_resamples,
        conf_level=config.conf_level,
    )
    for args in ((), ('--output', 'peak_force_n')):
        out = tmp_path / f'run{len(args)}'
        assert study(out, *args) == 0
        record = json.loads((out / 'indices.json').read_text())
        assert record['output'] == 'peak_force_n'
        for key in KEYS:
            assert np.array_equal(record[key], getattr(today, key)), key


def test_several_outputs_one_design(tmp_path, raised, capsys):
    names = ['peak_force_n', 'altitude_loss_opening_m', 'peak_riser_force_n']
    out = tmp_path / 'three'
    assert study(out, '--config', str(raised), '--output', ','.join(names)) == 0
    record = json.loads((out / 'indices.json').read_text())
    assert list(record) == names
    printed = capsys.readouterr().out
    for name in names:
        assert record[name]['output'] == name and record[name]['evaluations'] == 64 * 7
        assert (out / f'indices_{name}.png').read_bytes()[:4] == b'\x89PNG'
        header = (out / f'indices_{name}.csv').read_text().splitlines()[0]
        assert header == 'name,S1,S1_conf,ST,ST_conf'
        assert name in printed
    assert not (out / 'indices.csv').exists()
    # each output's indices are those of a study of it alone (same design, same seeds)
    alone = tmp_path / 'alone'
    assert study(alone, '--config', str(raised), '--output', 'altitude_loss_opening_m') == 0
    single = json.loads((alone / 'indices.json').read_text())
    for key in KEYS:
        assert single[key] == record['altitude_loss_opening_m'][key]
    assert study(out, '--config', str(raised), '--output', 'peak_force_n') == 2  # no overwrite


def test_altitude_loss_indices_match_salib_on_the_solver(raised, tmp_path):
    """SALib's own sampling and analysis on the adaptive solver's altitude loss (N = 32)."""
    from SALib.analyze import sobol as salib_analyze
    from SALib.sample import sobol as salib_sample

    config = load_config(raised)
    n, dims, seed = 32, len(config.names), 4
    problem = {'num_vars': dims, 'names': list(config.names), 'bounds': [[0.0, 1.0]] * dims}
    x = config.to_physical(salib_sample.sample(problem, n, calc_second_order=False, seed=seed))
    loss = np.array(
        [
            simulate_drop(
                config.base.replace(**dict(zip(config.names, row, strict=True)))
            ).summary.altitude_loss_opening_m
            for row in x
        ]
    )
    expected = salib_analyze.analyze(
        problem, loss, calc_second_order=False, num_resamples=100, seed=seed + 1
    )
    out = tmp_path / 'loss'
    assert (
        sobol_study.main(
            [
                '--config',
                str(raised),
                '--samples',
                str(n),
                '--seed',
                str(seed),
                '--out',
                str(out),
                '--output',
                'altitude_loss_opening_m',
            ]
        )  # fmt: skip
        == 0
    )
    record = json.loads((out / 'indices.json').read_text())
    for key in ('S1', 'ST'):
        np.testing.assert_allclose(record[key], expected[key], atol=1e-4)
    assert record['ST'][config.names.index('load_mass_kg')] > 0.1


def test_undefined_drops_stop_the_study_with_the_bound_to_raise(tmp_path, capsys):
    """Table 4 (100-7000 m, 10 s of glide): many drops have no glide time."""
    out = tmp_path / 'glide'
    assert study(out, '--output', 'peak_force_n,time_to_glide_s') == 2
    error = capsys.readouterr().err
    assert '--output time_to_glide_s: no value for' in error and 'of 448 drops' in error
    assert 'raise glide_duration_s, now 10 s' in error and 'nothing written' in error
    assert not out.exists()
    low = tmp_path / 'low.yaml'
    low.write_text(TABLE4.read_text().replace('[100.0, 7000.0]', '[5.0, 60.0]'))
    assert study(out, '--config', str(low), '--output', 'altitude_loss_opening_m') == 2
    error = capsys.readouterr().err
    assert 'land before it is defined (raise deploy_altitude_m, the lowest drawn' in error
    assert not out.exists()


@pytest.mark.parametrize(
    ('args', 'message'),
    [
        (('--output', 'peak_force'), "unknown output 'peak_force'"),
        (('--output', 'peak_force_n,peak_force_n'), 'named twice'),
        (('--output', 'peak_force_n,peak_time_s', '--convergence', '16,32'), 'one --output'),
    ],
)
def test_bad_outputs_are_refused(tmp_path, capsys, args, message):
    assert study(tmp_path / 'x', *args) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / 'x').exists()


def test_estimator_methods_take_several_outputs():
    """The paper's method too: one design, each output analysed alone."""
    from parafoil_sim.study.estimators import sobol_indices_by_output

    def model(x):
        return np.column_stack([x[:, 0] + 2 * x[:, 1], x[:, 0] * 0 + x[:, 1] ** 2])

    results = sobol_indices_by_output(
        model, ('a', 'b'), ['x0', 'x1'], lambda u: u, samples=256, seed=1, method=METHODS['paper']
    )
    assert results['a'].ST[1] > results['a'].ST[0] > 0.1
    assert results['b'].ST[0] < 0.01 < results['b'].ST[1]
