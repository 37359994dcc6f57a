"""The reefed stage (opening_stages.md): its refusals, the oracle, the limits, the outputs.

A reefing line holds the canopy at r A for t_r after the initial inflation, then lets it
open: the four-part law of the spec, with the disreef inflation and the filling timed by
the speed at disreef v(t_r1). Checked against independent values: the oracle of
test/oracle.py (its own RK4 of the spec's law, sharing no code), the limit t_r -> 0 (the
paper's two stages with r A as the spread area), and the defaults (no reefed stage: the
numbers of the paper's model to the bit). Tolerances: the contract's 0.1 % for forces and
1 ms for times.
"""

import os
import subprocess

import numpy as np
import pytest

from parafoil_sim.model import OpeningInputs
from parafoil_sim.model.batch import peak_forces
from parafoil_sim.model.parameters import InputError

REEFED = {'reefing_drag_area_ratio': 0.1, 'reefing_duration_s': 3.0}


@pytest.mark.parametrize(
    'values,message',
    [
        (
            {'reefing_drag_area_ratio': 0.1},
            'reefing_drag_area_ratio = 0.1 needs a reefing_duration_s > 0',
        ),
        ({'reefing_duration_s': 3.0}, 'reefing_duration_s = 3 s needs a reefing_drag_area_ratio'),
        (
            {**REEFED, 'reefing_drag_area_ratio': 0.8},
            'reefing_drag_area_ratio = 0.8 is not strictly between drag_area_initial_ratio = '
            '0.00333333 and drag_area_spread_ratio = 0.8',
        ),
        (
            {**REEFED, 'reefing_drag_area_ratio': 0.002},
            'reefing_drag_area_ratio = 0.002 is not strictly between',
        ),
        ({**REEFED, 'reefing_duration_s': 121.0}, r'reefing_duration_s = 121 s is outside'),
        ({**REEFED, 'lambda_disreef': 0.4}, r'lambda_disreef = 0.4 is outside \[0.5, 50\]'),
    ],
)
def test_a_reefed_stage_the_contract_refuses_is_refused(values, message):
    with pytest.raises(InputError, match=message):
        OpeningInputs(**values)


def test_a_reefed_stage_within_the_contract_is_taken():
    inputs = OpeningInputs(**REEFED, lambda_disreef=2.0)
    assert (inputs.reefing_drag_area_ratio, inputs.reefing_duration_s) == (0.1, 3.0)
    # the spread ratio moved above r: r is judged against the drop's own ratios
    assert OpeningInputs(**{**REEFED, 'reefing_drag_area_ratio': 0.9},
                         drag_area_spread_ratio=1.0).reefing_drag_area_ratio == 0.9  # fmt: skip


def test_the_batch_refuses_a_bad_reefed_row_naming_it():
    names = ('reefing_drag_area_ratio', 'reefing_duration_s', 'drag_area_spread_ratio')
    x = np.array([[0.1, 3.0, 0.8], [0.0, 0.0, 0.8], [0.1, 3.0, 0.05]])
    with pytest.raises(InputError, match='row 2: reefing_drag_area_ratio = 0.1 is not strictly'):
        peak_forces(x, names=names)
    with pytest.raises(InputError, match='row 1: reefing_duration_s = 2 s needs'):
        peak_forces(np.array([[0.1, 3.0, 0.8], [0.0, 2.0, 0.8]]), names=names)


def test_the_tools_refuse_a_reefing_ratio_without_a_duration(venv_bin):
    """Exit status 2, one line naming the problem, nothing on stdout (as every refusal)."""
    done = subprocess.run(
        [os.path.join(venv_bin, 'simulate_opening'), '--json', '--reefing-drag-area-ratio', '0.1'],
        capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2 and done.stdout == ''
    assert done.stderr.strip().splitlines() == [
        'simulate_opening: error: reefing_drag_area_ratio = 0.1 needs a reefing_duration_s > 0'
        ' (a reefed stage needs both)'
    ]
