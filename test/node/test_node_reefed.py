"""A reefed drop through the installed opening_node and deploy executables, at 500 Hz.

The phases in flight order (`reefed` and `disreef` between the initial inflation and the
filling) and the largest published opening force within 1 % of the offline solver's peak
(issue 30); the deploy reply quotes the reefed and disreef peaks (docs/node.md). The same drop
without ROS, tick by tick, is in test/node/test_node_session.py.
"""

import re

from node_helpers import deploy_while_spinning, node_and_graph
import pytest
from suite_groups import ROS_GRAPH

from parafoil_sim.model import OpeningInputs, simulate_drop
from parafoil_sim.model.solver_outputs import solver_outputs

pytestmark = ROS_GRAPH

NS = '/reefed'
NODE = f'{NS}/parafoil_opening'
REEFED = {'reefing_drag_area_ratio': 0.1, 'reefing_duration_s': 3.0}
#: 6.9 s simulated in 0.7 s of wall time: 20 ms of simulated time a tick at 500 Hz, which
#: samples the broad disreef peak to 2e-5 offline (1.6e-3 at a factor of 50).
FAST = ('--update-rate-hz', '500', '--real-time-factor', '10', '--glide-duration-s', '0.1')

node, graph = node_and_graph(NS, 'reefed')


def test_a_reefed_drop_publishes_its_phases_and_its_peak(venv_bin, graph):
    graph.recording.clear()
    result = deploy_while_spinning(
        graph, venv_bin, '--node', NODE, '--reefing-drag-area-ratio', '0.1',
        '--reefing-duration-s', '3', *FAST, '--wait',
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    match = re.search(r'; reefed peak ([\d.]+) N at [\d.]+ s; disreef peak ([\d.]+) N at',
                      result.stdout)  # fmt: skip
    assert match, result.stdout
    rec = graph.recording
    assert graph.spin_until(lambda: rec.phases[-1:] == ['idle'], 10.0), rec.phases
    order = ['initial_inflation', 'reefed', 'disreef', 'filling', 'gliding', 'idle']
    assert rec.phases[-6:] == order, rec.phases
    offline = solver_outputs(simulate_drop(OpeningInputs(**REEFED), glide_duration_s=0.1), 0.1)
    assert float(match.group(1)) == pytest.approx(offline.reefed_peak_force_n, abs=0.05)
    assert float(match.group(2)) == pytest.approx(offline.disreef_peak_force_n, abs=0.05)
    largest = max(rec.floats['opening_force'])
    assert largest == pytest.approx(offline.peak_force_n, rel=1e-2)
