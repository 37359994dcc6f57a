"""The snatch at line stretch through the installed opening_node and deploy executables.

The deploy reply quotes the model's snatch peak and the largest line force (docs/node.md);
held here to the oracle of test/oracle.py (its own RK4 of the line spring) to 0.1 % and 1 ms.
The riser force and /diagnostics are checked without ROS in test/test_snatch.py.
"""

import re

from node_helpers import deploy_while_spinning, node_and_graph
import oracle
import pytest
from suite_groups import ROS_GRAPH

pytestmark = ROS_GRAPH

NS = '/snatch'
NODE = f'{NS}/parafoil_opening'
SNATCH = {'parafoil_mass_kg': 10.0, 'snatch_speed_mps': 8.0}

node, graph = node_and_graph(NS, 'snatch')


def test_the_deploy_reply_gives_the_snatch_peak(venv_bin, graph):
    fast = ('--real-time-factor', '50', '--glide-duration-s', '0.1')
    result = deploy_while_spinning(
        graph, venv_bin, '--node', NODE, '--parafoil-mass-kg', '10', '--snatch-speed-mps', '8',
        *fast, '--wait',
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    match = re.search(
        r'snatch ([\d.]+) N at ([\d.]+) ms; peak line force ([\d.]+) N', result.stdout
    )
    assert match, result.stdout
    t_max, t_peak, _, f_line, _ = oracle.snatch(SNATCH)
    assert float(match.group(1)) == pytest.approx(t_max, rel=1e-3)
    assert abs(float(match.group(2)) / 1000.0 - t_peak) <= 1e-3
    assert float(match.group(3)) == pytest.approx(f_line, rel=1e-3)
    assert graph.recording.phases[-1:] == ['landed'] or 'gliding' in graph.recording.phases
