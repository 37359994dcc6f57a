"""Every input bound, NaN and infinity is refused with a message that names the input."""

import ast
import math
import subprocess
import sys

import numpy as np
from paths import REPO
import pytest

from parafoil_sim.model import INPUT_SPECS, InputError, OpeningInputs
from parafoil_sim.model.batch import peak_forces, validate_columns
from parafoil_sim.model.parameters import WING_LOADING_BOUNDS_KGPM2


def _bad_values(spec):
    values = [math.nan, math.inf, -math.inf]
    if spec.lower is not None:
        values.append(
            spec.lower if spec.lower_open else spec.lower - 1e-9 * max(1, abs(spec.lower))
        )
        values.append(spec.lower - 1.0)
    if spec.upper is not None:
        values.append(spec.upper if spec.upper_open else spec.upper * (1 + 1e-9) + 1e-9)
        values.append(spec.upper + 1.0)
    return values


CASES = [(spec, value) for spec in INPUT_SPECS for value in _bad_values(spec)]


@pytest.mark.parametrize('spec,value', CASES, ids=[f'{s.name}={v}' for s, v in CASES])
def test_bad_value_is_refused_with_its_name(spec, value):
    with pytest.raises(InputError, match=spec.name):
        OpeningInputs(**{spec.name: value})


@pytest.mark.parametrize('spec', INPUT_SPECS, ids=lambda s: s.name)
def test_closed_bounds_are_allowed(spec):
    for bound, is_open in ((spec.lower, spec.lower_open), (spec.upper, spec.upper_open)):
        if bound is not None and not is_open:
            values = {spec.name: bound, **_wing_loading_companion(spec.name, bound)}
            assert getattr(OpeningInputs(**values), spec.name) == bound


def _wing_loading_companion(name, value):
    # A mass or area at its bound, with the other for a wing loading near 10 kg/m^2, in range.
    if name == 'load_mass_kg':
        return {'canopy_area_m2': min(max(value / 10.0, 0.5), 2000.0)}
    if name == 'canopy_area_m2':
        return {'load_mass_kg': min(max(value * 10.0, 1.0), 20000.0)}
    if name == 'ground_altitude_m':  # a ground at its bound, deployed 500 m above it
        return {'deploy_altitude_m': value + 500.0}
    if name == 'snatch_speed_mps' and value > 0.0:  # a snatch needs a canopy mass
        return {'parafoil_mass_kg': 10.0}
    if name == 'reefing_duration_s' and value > 0.0:  # a reefed stage needs both
        return {'reefing_drag_area_ratio': 0.1}
    return {}


def test_a_ground_above_the_deploy_altitude_is_refused_naming_both():
    assert OpeningInputs(ground_altitude_m=530.0).ground_altitude_m == 530.0  # on the ground
    with pytest.raises(InputError, match='ground_altitude_m = 531 m is above deploy_altitude_m'):
        OpeningInputs(ground_altitude_m=531.0)


def test_wing_loading_is_refused_naming_the_inputs():
    lower, upper = WING_LOADING_BOUNDS_KGPM2
    for load_kg in (0.99 * lower * 60.0, 1.01 * upper * 60.0):
        with pytest.raises(InputError, match=r'load_mass_kg \+ parafoil_mass_kg\) / canopy_'):
            OpeningInputs(load_mass_kg=load_kg, canopy_area_m2=60.0)
    for load_kg in (lower * 60.0, upper * 60.0):
        assert OpeningInputs(load_mass_kg=load_kg, canopy_area_m2=60.0).load_mass_kg == load_kg


def test_message_names_value_and_bound():
    with pytest.raises(InputError) as info:
        OpeningInputs(deploy_speed_mps=301.0)
    assert str(info.value) == 'deploy_speed_mps = 301 m/s is outside [10, 300] m/s'


def test_non_number_and_unknown_name_are_refused():
    with pytest.raises(InputError, match='load_mass_kg'):
        OpeningInputs(load_mass_kg='heavy')
    with pytest.raises(InputError, match='wing_span_m'):
        OpeningInputs.from_mapping({'wing_span_m': 3.0})


def test_inputs_are_frozen():
    inputs = OpeningInputs()
    with pytest.raises(AttributeError):
        inputs.load_mass_kg = 1.0


def test_batch_refuses_a_bad_row_naming_input_and_row():
    x = np.tile([200.0, 60.0, 40.0, 530.0, 3.0], (5, 1))
    x[3, 2] = np.nan
    with pytest.raises(InputError, match=r'row 3: deploy_speed_mps'):
        peak_forces(x)
    with pytest.raises(InputError, match='N x 5'):
        validate_columns(np.zeros((3, 4)), ('a',) * 5)


MODEL_DIR = REPO / 'parafoil_sim' / 'model'


def test_model_modules_import_no_rclpy():
    for path in MODEL_DIR.glob('*.py'):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            assert not any(n.split('.')[0] in ('rclpy', 'rosidl_runtime_py') for n in names), path
    code = (
        'import sys, parafoil_sim.model.batch, parafoil_sim.model.stepper, '
        'parafoil_sim.offline.simulate_opening; '
        'assert not any(m.startswith("rclpy") for m in sys.modules), "rclpy imported"'
    )
    subprocess.run([sys.executable, '-c', code], check=True, timeout=60)
