"""The tables of the README and docs/ that restate code are checked against the code.

Every row of a Markdown table whose first cell names a numeric parameter (a model input, a
node setting, a telemetry parameter or a variable that landing_dispersion scatters) must give
that parameter's default, and its bound where the table has an ``allowed`` column, exactly as
the one spec list states them; and every such parameter appears in at least one table, so a
new input cannot go undocumented.
The topic table is checked in ``test_telemetry_contract.py``.
"""

from fractions import Fraction
from pathlib import Path
import re

import pytest

from parafoil_sim.dispersion.config import SCATTER_SPECS_BY_NAME
from parafoil_sim.node.parameters import NUMERIC_BY_NAME, START_BY_NAME

#: Every numeric parameter a table may restate: the node's and landing_dispersion's scatter.
SPECS = {**NUMERIC_BY_NAME, **START_BY_NAME, **SCATTER_SPECS_BY_NAME}

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / 'README.md', *sorted((REPO / 'docs').glob('*.md'))]


def _tables(text: str):
    """Each Markdown table of ``text`` as (header cells, rows of cells)."""
    table = []
    for line in [*text.splitlines(), '']:
        if line.startswith('|'):
            table.append([c.strip() for c in line.strip().strip('|').split('|')])
            continue
        if len(table) >= 2:
            yield [c.lower() for c in table[0]], table[2:]
        table = []


def _names(cell: str) -> list:
    return [name.strip().strip('`') for name in cell.split(',')]


def _number(cell: str) -> float:
    """The leading number of a cell: ``200``, ``0.2 / 60``, ``47.397742``, ``false`` -> 0."""
    text = cell.strip('`* ')
    if text in ('false', 'true'):
        return float(text == 'true')
    match = re.match(r'^(-?[\d.]+)(?:\s*/\s*([\d.]+))?', text)
    assert match, f'no number in {cell!r}'
    value = Fraction(match.group(1))
    if match.group(2):
        value /= Fraction(match.group(2))
    return float(value)


def _rows():
    for page in PAGES:
        for header, rows in _tables(page.read_text(encoding='utf-8')):
            for row in rows:
                names = _names(row[0])
                if all(name in SPECS for name in names):
                    yield page.relative_to(REPO), header, row, names


ROWS = list(_rows())


def test_tables_were_found():
    assert len(ROWS) > 20


@pytest.mark.parametrize('page,header,row,names', ROWS, ids=[f'{r[0]}:{r[2][0]}' for r in ROWS])
def test_row_states_the_spec(page, header, row, names):
    if len(names) > 1:
        return  # a row for several parameters only names them
    spec = SPECS[names[0]]
    if 'default' in header:
        stated = _number(row[header.index('default')])
        assert stated == pytest.approx(spec.default, rel=1e-12, abs=1e-15), (page, row)
    if 'allowed' in header:
        assert row[header.index('allowed')].startswith(spec.bound_text()), (page, row)


def test_every_parameter_is_in_a_table():
    documented = {name for _, header, _, names in ROWS if 'default' in header for name in names}
    missing = sorted(set(SPECS) - documented)
    assert not missing, f'parameters in no docs table with a default column: {missing}'
