"""The package's shape: no batch column read by a hand-written position.

Read from the sources (``ast``), not by importing them; the checker is shown to fail on a
snippet that breaks the rule, so that a pass means something.
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'parafoil_sim'
MODEL = PACKAGE / 'model'


# --- batch columns -----------------------------------------------------------------------------

#: The names the batch and the definition give a drop's row of inputs or the sample array.
SAMPLE_ARRAYS = {'samples', 'values', 'rows', 'x'}
#: Where the batch reads them: its Python side, its kernel and the definition it calls.
BATCH_SOURCES = ('batch.py', 'kernels.py', 'dynamics.py')


def literal_column_reads(source: str) -> list[str]:
    """Subscripts of a sample array whose index holds an integer literal (``x[3, i]``)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name):
            if node.value.id in SAMPLE_ARRAYS:
                literals = [
                    n
                    for n in ast.walk(node.slice)
                    if isinstance(n, ast.Constant) and isinstance(n.value, int)
                ]
                if literals:
                    found.append(f'line {node.lineno}: {ast.unparse(node)}')
    return found


def _sample_reads(source: str) -> int:
    return sum(
        isinstance(node, ast.Subscript)
        and isinstance(node.value, ast.Name)
        and node.value.id in SAMPLE_ARRAYS
        for node in ast.walk(ast.parse(source))
    )


@pytest.mark.parametrize('name', BATCH_SOURCES)
def test_batch_reads_no_column_by_a_literal_index(name):
    """Every read of a drop's inputs goes through COLUMN (derived from INPUT_SPECS)."""
    source = (MODEL / name).read_text(encoding='utf-8')
    assert _sample_reads(source) > 0  # the names above are the ones the file uses
    assert literal_column_reads(source) == []


def test_the_column_check_finds_a_literal_index():
    snippet = (
        'def batch_peaks(samples, out):\n'
        '    for i in range(samples.shape[0]):\n'
        '        speed = samples[i, 3]\n'
        '        values = samples[i]\n'
        '        angle = values[COLUMN.deploy_angle_deg]\n'
        '        altitude = values[11]\n'
    )
    assert literal_column_reads(snippet) == ['line 3: samples[i, 3]', 'line 6: values[11]']


def test_columns_follow_the_spec_list():
    from parafoil_sim.model.input_specs import COLUMN, INPUT_ORDER, INPUT_SPECS
    from parafoil_sim.model.parameters import OpeningInputs

    assert INPUT_ORDER == tuple(spec.name for spec in INPUT_SPECS)
    assert tuple(COLUMN) == tuple(range(len(INPUT_SPECS)))
    assert COLUMN._fields == INPUT_ORDER
    inputs = OpeningInputs()
    assert inputs.row() == tuple(spec.default for spec in INPUT_SPECS)
    assert [field for field in OpeningInputs.__dataclass_fields__] == list(INPUT_ORDER)
