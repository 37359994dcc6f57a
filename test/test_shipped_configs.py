"""Every file shipped under config/ loads with the loader of the tool that reads it, in the
source tree and as installed (what `sobol_study`, `design_loads` and `simulate_opening
--conditions` find without a --config). A new file under config/ needs a row here."""

import json
from pathlib import Path
import sys

import pytest
import yaml

from parafoil_sim.dispersion import config as dispersion_config
from parafoil_sim.distributions import InputDistribution, Kind
from parafoil_sim.loads import config as loads_config
from parafoil_sim.offline.conditions import load_conditions
from parafoil_sim.study import study_config

REPO = Path(__file__).resolve().parents[1]
SHIPPED = sorted(p.name for p in (REPO / 'config').iterdir() if p.is_file())
INSTALLED = Path(sys.prefix) / 'share' / 'parafoil_sim' / 'config'


def _ros_params_file(path: Path) -> None:
    """A ROS 2 params file: node patterns to {ros__parameters: {name: value}}; the node's and
    the recorder's own tests check the names and values against their declarations."""
    document = yaml.safe_load(path.read_text(encoding='utf-8'))
    assert isinstance(document, dict) and document
    for node, entry in document.items():
        assert set(entry) == {'ros__parameters'}, node
        assert isinstance(entry['ros__parameters'], dict) and entry['ros__parameters'], node


def _foxglove_layout(path: Path) -> None:
    layout = json.loads(path.read_text(encoding='utf-8'))
    assert isinstance(layout, dict) and layout


def _study(path: Path) -> None:
    config = study_config.load_config(path)
    assert config.inputs and all(isinstance(i, InputDistribution) for i in config.inputs)


def _loads(path: Path) -> None:
    config = loads_config.load_config(path)
    assert config.inputs and all(isinstance(i, InputDistribution) for i in config.inputs)


def _dispersion(path: Path) -> None:
    config = dispersion_config.load_config(path)
    assert config.scatter and config.target is not None


def _conditions(path: Path) -> None:
    assert len(load_conditions(path)) > 0


LOADERS = {
    'design_loads.yaml': _loads,
    'design_loads_reefed.yaml': _loads,
    'foxglove_layout.json': _foxglove_layout,
    'landing_dispersion.yaml': _dispersion,
    'opening_node.yaml': _ros_params_file,
    'paper_conditions.yaml': _conditions,
    'reefed_conditions.yaml': _conditions,
    'recorder.yaml': _ros_params_file,
    'sobol.yaml': _study,
    'sobol_altitude_loss.yaml': _study,
}


def test_every_shipped_config_has_a_loader_here():
    assert SHIPPED == sorted(LOADERS)


@pytest.mark.parametrize('name', SHIPPED)
def test_shipped_config_loads(name):
    LOADERS[name](REPO / 'config' / name)


@pytest.mark.parametrize('name', SHIPPED)
def test_installed_config_is_the_shipped_one_and_loads(name):
    installed = INSTALLED / name
    if not installed.is_file():
        pytest.fail(f'{installed} is not installed; run make venv')
    assert installed.read_bytes() == (REPO / 'config' / name).read_bytes()
    LOADERS[name](installed)


def test_both_studies_read_the_one_schema():
    """The same `inputs` entry means the same distribution to both tools."""
    entry = {'inputs': {'deploy_speed_mps': {'truncnorm': [60.0, 5.0, 50.0, 80.0]}}}
    study = study_config.config_from_mapping(entry).inputs[0]
    loads = loads_config.config_from_mapping(entry).inputs[0]
    assert (
        study == loads == InputDistribution('deploy_speed_mps', Kind.TRUNCNORM, study.parameters)
    )
    assert study_config.default_config_path().name == 'sobol.yaml'
    assert loads_config.default_config_path().name == 'design_loads.yaml'
