"""The check of a refused ``design_loads`` config, shared by its tests.

A bad config is refused with exit status 2, one line on stderr naming the problem, and
nothing written.
"""

import json

from parafoil_sim.loads import design_loads


def assert_config_refused(tmp_path, capsys, document: dict, needle: str) -> None:
    """``design_loads`` on ``document`` (written as JSON, which is YAML) exits 2, names it."""
    config = tmp_path / 'bad.yaml'
    config.write_text(json.dumps(document))
    out = tmp_path / 'out'
    code = design_loads.main(['--config', str(config), '--out', str(out), '--samples', '100'])
    assert code == 2
    error = capsys.readouterr().err
    assert needle in error and error.count('\n') == 1, error
    assert not out.exists()
