"""The study's inputs: which model inputs vary, on what bounds, with what distribution.

A study configuration is read from YAML (``config/sobol.yaml`` ships the paper's Table 4) and
validated against the model's own input specifications
(:data:`parafoil_sim.model.parameters.SPECS_BY_NAME`): an unknown name, an empty bound or a
bound outside an input's allowed range is refused with a :class:`ConfigError` that says which
input and why. Nothing is clipped.

Samples are drawn in the unit hypercube (by SALib's Sobol' sequence or by Latin hypercube
sampling) and mapped to the inputs' units by :meth:`StudyConfig.to_physical`, the inverse
cumulative distribution of each input, so both estimators see the same mapping.
"""

from dataclasses import dataclass, field
import math
from pathlib import Path
from typing import Any, Mapping, Optional

import numpy as np

from ..cli import ConfigError, installed_config_path, read_yaml_file
from ..model.parameters import (
    DEFAULT_GLIDE_DURATION_S,
    GLIDE_DURATION_SPEC,
    InputError,
    OpeningInputs,
    SPECS_BY_NAME,
)

#: Distributions a study input may have; both are bounded, so bounds can be checked exactly.
DISTRIBUTIONS = ('uniform', 'triangular')
_TOP_LEVEL_KEYS = {
    'inputs',
    'fixed',
    'samples',
    'seed',
    'num_resamples',
    'conf_level',
    'glide_duration_s',
}


@dataclass(frozen=True)
class StudyInput:
    """One varied model input: its name, distribution and bounds in the input's unit.

    ``mode`` is used by the triangular distribution only.
    """

    name: str
    distribution: str
    lower: float
    upper: float
    mode: Optional[float] = None

    @property
    def unit(self) -> str:
        """Unit of the input, as in the model's specification."""
        return SPECS_BY_NAME[self.name].unit

    def to_physical(self, unit_samples: np.ndarray) -> np.ndarray:
        """Map samples in [0, 1] to the input's unit (inverse cumulative distribution)."""
        u = np.asarray(unit_samples, dtype=float)
        width = self.upper - self.lower
        if self.distribution == 'uniform':
            return self.lower + width * u
        c = (self.mode - self.lower) / width
        left = self.lower + np.sqrt(u * width * (self.mode - self.lower))
        right = self.upper - np.sqrt((1.0 - u) * width * (self.upper - self.mode))
        return np.where(u < c, left, right)

    def as_dict(self) -> dict:
        """Plain mapping for JSON output."""
        out = {'distribution': self.distribution, 'lower': self.lower, 'upper': self.upper}
        if self.mode is not None:
            out['mode'] = self.mode
        out['unit'] = self.unit
        return out


@dataclass(frozen=True)
class StudyConfig:
    """A validated study: varied inputs, held inputs and the sampling settings."""

    inputs: tuple[StudyInput, ...]
    base: OpeningInputs = field(default_factory=OpeningInputs)
    samples: int = 4096
    seed: int = 1
    num_resamples: int = 100
    conf_level: float = 0.95
    glide_duration_s: float = DEFAULT_GLIDE_DURATION_S
    source: str = ''

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the varied inputs, in column order."""
        return tuple(item.name for item in self.inputs)

    def to_physical(self, unit_samples: np.ndarray) -> np.ndarray:
        """Map an ``(N, D)`` array of unit-hypercube samples to the inputs' units."""
        u = np.asarray(unit_samples, dtype=float)
        if u.ndim != 2 or u.shape[1] != len(self.inputs):
            raise ValueError(f'expected an N x {len(self.inputs)} array, got shape {u.shape}')
        return np.column_stack([item.to_physical(u[:, j]) for j, item in enumerate(self.inputs)])


def load_config(path: str | Path) -> StudyConfig:
    """Read and validate a study configuration from a YAML file.

    Raises
    ------
    ConfigError
        If the file cannot be read or parsed, or any entry is invalid.
    """
    path = Path(path)
    data = read_yaml_file(path, 'study configuration')
    try:
        return config_from_mapping(data, source=str(path))
    except ConfigError as error:
        raise ConfigError(f'{path}: {error}') from None


def config_from_mapping(data: Any, source: str = '') -> StudyConfig:
    """Validate a study configuration given as a mapping (the parsed YAML)."""
    if not isinstance(data, Mapping):
        raise ConfigError('the configuration must be a mapping with an `inputs` entry')
    unknown = sorted(set(data) - _TOP_LEVEL_KEYS)
    if unknown:
        raise ConfigError(
            f'unknown entry {unknown[0]!r}; known entries: {", ".join(sorted(_TOP_LEVEL_KEYS))}'
        )
    raw_inputs = data.get('inputs')
    if not isinstance(raw_inputs, Mapping) or not raw_inputs:
        raise ConfigError('`inputs` must map at least one model input name to its bounds')
    inputs = tuple(parse_input(name, spec) for name, spec in raw_inputs.items())
    fixed = data.get('fixed') or {}
    if not isinstance(fixed, Mapping):
        raise ConfigError('`fixed` must map model input names to values')
    for name in fixed:
        _check_name(name, 'fixed')
        if name in raw_inputs:
            raise ConfigError(f'{name} is both varied (under `inputs`) and fixed')
    try:
        base = OpeningInputs.from_mapping(dict(fixed))
    except InputError as error:
        raise ConfigError(f'fixed: {error}') from None
    return StudyConfig(
        inputs=inputs,
        base=base,
        samples=_integer(data, 'samples', 4096, minimum=1),
        seed=_integer(data, 'seed', 1, minimum=0),
        num_resamples=_integer(data, 'num_resamples', 100, minimum=2),
        conf_level=_conf_level(data.get('conf_level', 0.95)),
        glide_duration_s=_glide(data.get('glide_duration_s', DEFAULT_GLIDE_DURATION_S)),
        source=source,
    )


def parse_input(name: Any, spec: Any) -> StudyInput:
    """Validate one entry of `inputs` against the model input's allowed range."""
    _check_name(name, 'inputs')
    model_spec = SPECS_BY_NAME[name]
    if not isinstance(spec, Mapping):
        raise ConfigError(f'{name}: expected a mapping with lower and upper, got {spec!r}')
    distribution = str(spec.get('distribution', 'uniform'))
    if distribution not in DISTRIBUTIONS:
        raise ConfigError(
            f'{name}: unknown distribution {distribution!r}; known: {", ".join(DISTRIBUTIONS)}'
        )
    allowed_keys = {'distribution', 'lower', 'upper'} | (
        {'mode'} if distribution == 'triangular' else set()
    )
    extra = sorted(set(spec) - allowed_keys)
    if extra:
        raise ConfigError(f'{name}: unknown key {extra[0]!r} for a {distribution} distribution')
    lower = _number(spec, 'lower', name)
    upper = _number(spec, 'upper', name)
    if not lower < upper:
        raise ConfigError(
            f'{name}: the bound {model_spec.with_unit(f"[{lower:g}, {upper:g}]")} is empty;'
            ' lower must be below upper (to hold an input at one value, put it under `fixed`)'
        )
    for label, value in (('lower', lower), ('upper', upper)):
        try:
            model_spec.check(value)
        except InputError:
            raise ConfigError(
                f'{name}: {label} bound {model_spec.with_unit(f"{value:g}")} is outside the'
                f' allowed range {model_spec.with_unit(model_spec.bound_text())}'
            ) from None
    mode = None
    if distribution == 'triangular':
        mode = _number(spec, 'mode', name)
        if not lower <= mode <= upper:
            raise ConfigError(f'{name}: mode {mode:g} lies outside [{lower:g}, {upper:g}]')
    return StudyInput(name, distribution, lower, upper, mode)


def _check_name(name: Any, section: str) -> None:
    if name not in SPECS_BY_NAME:
        raise ConfigError(
            f'{section}: unknown model input {name!r}; known: {", ".join(SPECS_BY_NAME)}'
        )


def _number(spec: Mapping, key: str, name: str) -> float:
    if key not in spec:
        raise ConfigError(f'{name}: missing `{key}`')
    value = spec[key]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f'{name}: {key} = {value!r} is not a number')
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f'{name}: {key} = {value} is not finite')
    return value


def _integer(data: Mapping, key: str, default: int, minimum: int) -> int:
    value = data.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f'{key} = {value!r} must be an integer >= {minimum}')
    return value


def _conf_level(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not 0.0 < value < 1.0:
        raise ConfigError(f'conf_level = {value!r} must lie strictly between 0 and 1')
    return float(value)


def _glide(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(f'glide_duration_s = {value!r} is not a number')
    try:
        return GLIDE_DURATION_SPEC.check(value)  # the node's bound, one spec entry
    except InputError as error:
        raise ConfigError(str(error)) from None


def default_config_path() -> Path:
    """The installed ``config/sobol.yaml`` (ament index, install prefix) or the source copy."""
    return installed_config_path('sobol.yaml')
