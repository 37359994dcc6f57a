"""The study's inputs: which model inputs vary, with what distribution, and the study settings.

A study configuration is read from YAML (``config/sobol.yaml`` ships the paper's Table 4) in
the one schema of every study over the inputs (:mod:`parafoil_sim.distributions`): ``inputs``
gives each varied input one distribution (``{uniform: [low, high]}`` for the paper's bounds),
``fixed`` holds others. Each is checked against the model's own input specifications; an
unknown name, an empty bound or a distribution outside an input's allowed range is refused
with a :class:`ConfigError` that says which input and why. Nothing is clipped.

Samples are drawn in the unit hypercube (by SALib's Sobol' sequence or by Latin hypercube
sampling) and mapped to the inputs' units by :meth:`StudyConfig.to_physical`, the inverse
cumulative distribution of each input, so both estimators see the same mapping.
"""

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from ..cli import (
    config_integer,
    ConfigError,
    installed_config_path,
    load_config_file,
    refuse_unknown_keys,
)
from ..distributions import parse_scatter, Scatter, ScatterStudy
from ..model.parameters import (
    DEFAULT_GLIDE_DURATION_S,
    GLIDE_DURATION_SPEC,
    InputError,
)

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
class StudyConfig(ScatterStudy):
    """A validated study: the varied and held inputs and the sampling settings."""

    scatter: Scatter
    samples: int = 4096
    seed: int = 1
    num_resamples: int = 100
    conf_level: float = 0.95
    glide_duration_s: float = DEFAULT_GLIDE_DURATION_S
    source: str = ''

    def to_physical(self, unit_samples: np.ndarray) -> np.ndarray:
        """Map an ``(N, D)`` array of unit-hypercube samples to the inputs' units."""
        return self.scatter.to_physical(unit_samples)


def load_config(path: str | Path) -> StudyConfig:
    """Read and validate a study configuration from a YAML file.

    Raises
    ------
    ConfigError
        If the file cannot be read or parsed, or any entry is invalid.
    """
    path = Path(path)
    return load_config_file(
        path, 'study configuration', lambda data: config_from_mapping(data, source=str(path))
    )


def config_from_mapping(data: Any, source: str = '') -> StudyConfig:
    """Validate a study configuration given as a mapping (the parsed YAML)."""
    if not isinstance(data, Mapping):
        raise ConfigError('the configuration must be a mapping with an `inputs` entry')
    refuse_unknown_keys(data, _TOP_LEVEL_KEYS)
    return StudyConfig(
        scatter=parse_scatter(data),
        samples=config_integer(data, 'samples', 1, 4096),
        seed=config_integer(data, 'seed', 0, 1),
        num_resamples=config_integer(data, 'num_resamples', 2, 100),
        conf_level=_conf_level(data.get('conf_level', 0.95)),
        glide_duration_s=_glide(data.get('glide_duration_s', DEFAULT_GLIDE_DURATION_S)),
        source=source,
    )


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
