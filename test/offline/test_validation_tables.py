"""The model tables of docs/validation.md come out of the code to the printed digit."""

import re

import numpy as np
from paths import REPO
import pytest

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.offline.conditions import load_conditions, run_conditions
from parafoil_sim.study.estimators import sobol_indices
from parafoil_sim.study.sobol_study import make_model
from parafoil_sim.study.study_config import default_config_path, load_config

VALIDATION = (REPO / 'docs' / 'validation.md').read_text(encoding='utf-8')


def _table(heading_pattern: str) -> list:
    """The rows (lists of cell strings) of the first table after a line matching the pattern."""
    lines = VALIDATION.splitlines()
    start = next(i for i, line in enumerate(lines) if re.search(heading_pattern, line))
    rows = []
    first = start if lines[start].startswith('|') else start + 1
    for line in lines[first:]:
        if line.startswith('|'):
            cells = [c.strip() for c in line.strip().strip('|').split('|')]
            if not set(''.join(cells)) <= set('-: '):
                rows.append(cells)
        elif rows:
            break
    return rows[1:]  # without the header


def test_validation_row():
    row = next(r for r in _table(r'^Validation case \(Tables 1 and 2\)') if 'parafoil_sim' in r[0])
    s = simulate_drop(OpeningInputs()).summary
    assert row[1] == f'**{s.peak_force_n:.1f} N**'
    assert row[2] == f'**{s.peak_time_s:.3f} s**'


def test_table3_rows():
    rows = _table(r'^\| # \| group')
    conditions = load_conditions(REPO / 'config' / 'paper_conditions.yaml')
    results = run_conditions(conditions)
    assert len(rows) == len(results) == 20
    for row, result in zip(rows, results, strict=True):
        s = result.summary
        assert row[7].split()[0] == f'{s.peak_force_n / 1000:.1f}', row
        assert row[8] == f'{s.peak_time_s:.3f}', row


@pytest.mark.parametrize('method,columns', [('saltelli', (1, 2)), ('paper', (3, 4))])
def test_sobol_table(method, columns):
    rows = _table(r'^N = 4096, seed 1, with the 95 % bootstrap half-width')
    config = load_config(default_config_path())
    result = sobol_indices(
        make_model(config),
        config.names,
        config.to_physical,
        samples=4096,
        seed=1,
        method=method,
        num_resamples=config.num_resamples,
        conf_level=config.conf_level,
    )
    for row in rows:
        j = result.names.index(row[0])
        for column, value, conf in (
            (columns[0], result.S1[j], result.S1_conf[j]),
            (columns[1], result.ST[j], result.ST_conf[j]),
        ):
            assert row[column] == f'{value:.3f} ± {conf:.3f}', (row[0], method)
    assert np.isfinite(result.S1).all()
