"""The configuration of a design-load study: the input distributions and the run settings.

The ``inputs`` and ``fixed`` sections are the one schema of every study over the inputs,
read and checked by :mod:`parafoil_sim.distributions`::

    inputs:
      load_mass_kg: {normal: [200.0, 10.0]}
      deploy_speed_mps: {truncnorm: [40.0, 2.0, 34.0, 46.0]}
    fixed:
      deploy_altitude_m: 530.0

A distribution that puts more than 1e-6 of its probability outside the input's allowed range
is refused, naming the input and that probability; within that tolerance, the rare draw
outside the range is drawn again. Besides them, the file may give ``samples``, ``seed``,
``limit_load_n`` and ``glide_duration_s``.
"""

from dataclasses import dataclass
import math
from pathlib import Path
from typing import Any, Mapping, Optional

import numpy as np

from ..cli import (
    config_integer,
    ConfigError,
    installed_config_path,
    read_yaml_file,
    refuse_unknown_keys,
)
from ..distributions import parse_scatter, Scatter, ScatterStudy
from ..model.parameters import GLIDE_DURATION_SPEC, InputError

_TOP_LEVEL_KEYS = {'inputs', 'fixed', 'samples', 'seed', 'limit_load_n', 'glide_duration_s'}


@dataclass(frozen=True)
class LoadsConfig(ScatterStudy):
    """A checked design-load study: varied and held inputs, optional run settings."""

    scatter: Scatter
    samples: Optional[int] = None
    seed: Optional[int] = None
    limit_load_n: Optional[float] = None
    glide_duration_s: float = 10.0
    source: str = ''

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``(size, D)`` draws in the inputs' units; a draw outside a bound is drawn again."""
        return self.scatter.sample(rng, size)


def default_config_path(name: str = 'design_loads.yaml') -> Path:
    """The installed ``config/<name>`` (ament index, install prefix) or the source copy."""
    return installed_config_path(name)


def load_config(path: Path) -> LoadsConfig:
    """Read and check a design-load configuration, or raise :class:`ConfigError`."""
    document = read_yaml_file(Path(path), 'design-load configuration')
    try:
        return config_from_mapping(document, source=str(path))
    except ConfigError as error:
        raise ConfigError(f'{path}: {error}') from None


def config_from_mapping(document: Any, source: str = '') -> LoadsConfig:
    """Check a parsed configuration and build a :class:`LoadsConfig`."""
    if not isinstance(document, Mapping):
        raise ConfigError('expected a mapping with "inputs" (and optionally "fixed")')
    refuse_unknown_keys(document, _TOP_LEVEL_KEYS)
    scatter = parse_scatter(document)
    samples = config_integer(document, 'samples', minimum=1)
    seed = config_integer(document, 'seed', minimum=0)
    limit = document.get('limit_load_n')
    if limit is not None:
        limit = _positive(limit, 'limit_load_n')
    glide = document.get('glide_duration_s', GLIDE_DURATION_SPEC.default)
    if isinstance(glide, bool) or not isinstance(glide, (int, float)):
        raise ConfigError(f'glide_duration_s = {glide!r} is not a number')
    try:
        glide = GLIDE_DURATION_SPEC.check(glide)  # the node's bound, one spec entry
    except InputError as error:
        raise ConfigError(str(error)) from None
    return LoadsConfig(scatter, samples, seed, limit, glide, source)


def _positive(value: Any, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f'{name} = {value!r} is not a number') from None
    if not (math.isfinite(number) and number > 0.0):
        raise ConfigError(f'{name} = {number} must be finite and > 0 N')
    return number
