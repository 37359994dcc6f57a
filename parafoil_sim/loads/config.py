"""The input distributions of a design-load study, read from YAML and checked.

The file gives each varied model input one distribution and may hold others fixed::

    inputs:
      load_mass_kg: {normal: [200.0, 10.0]}
      deploy_speed_mps: {truncnorm: [40.0, 2.0, 34.0, 46.0]}
    fixed:
      deploy_altitude_m: 530.0

A distribution that puts more than :data:`MAX_OUTSIDE_PROBABILITY` of its probability outside
the input's allowed range (:data:`parafoil_sim.model.parameters.SPECS_BY_NAME`) is refused,
naming the input and that probability. Within that tolerance, the rare draw outside the range
is drawn again (the distribution is then truncated at the bound, a change of at most 1e-6 in
probability).
"""

from dataclasses import dataclass
import enum
import math
from pathlib import Path
from typing import Any, Mapping, Optional

import numpy as np
from scipy import stats

from ..cli import ConfigError, installed_config_path, read_yaml_file
from ..model.parameters import GLIDE_DURATION_SPEC, InputError, OpeningInputs, SPECS_BY_NAME

#: Largest probability a distribution may put outside its input's allowed range.
MAX_OUTSIDE_PROBABILITY = 1e-6
_TOP_LEVEL_KEYS = {'inputs', 'fixed', 'samples', 'seed', 'limit_load_n', 'glide_duration_s'}


class Distribution(enum.Enum):
    """The distributions an input may have, with the parameters each takes."""

    UNIFORM = ('uniform', ('low', 'high'))
    NORMAL = ('normal', ('mean', 'std'))
    TRUNCNORM = ('truncnorm', ('mean', 'std', 'low', 'high'))
    LOGNORMAL = ('lognormal', ('mu', 'sigma'))
    TRIANGULAR = ('triangular', ('low', 'mode', 'high'))

    @property
    def key(self) -> str:
        """Name of the distribution in the YAML file."""
        return self.value[0]

    @property
    def parameters(self) -> tuple[str, ...]:
        """Names of its parameters, in the order of the YAML list."""
        return self.value[1]

    @classmethod
    def from_key(cls, key: str) -> 'Distribution':
        """The distribution called ``key`` in YAML, or :class:`ConfigError`."""
        for member in cls:
            if member.key == key:
                return member
        known = ', '.join(m.key for m in cls)
        raise ConfigError(f'unknown distribution {key!r}; known: {known}')


@dataclass(frozen=True)
class InputDistribution:
    """One varied model input and its distribution, in the input's unit."""

    name: str
    distribution: Distribution
    parameters: tuple[float, ...]

    def __post_init__(self) -> None:
        self.frozen()  # checks the parameters

    def frozen(self):
        """The scipy.stats frozen distribution, or :class:`ConfigError` on bad parameters."""
        d, p = self.distribution, self.parameters
        where = f'inputs.{self.name}: {d.key} {list(p)}'
        if len(p) != len(d.parameters) or not all(math.isfinite(v) for v in p):
            raise ConfigError(
                f'{where}: expected {len(d.parameters)} finite numbers [{", ".join(d.parameters)}]'
            )
        if d is Distribution.UNIFORM:
            low, high = p
            _require(low < high, where, 'low must be below high')
            return stats.uniform(loc=low, scale=high - low)
        if d is Distribution.NORMAL:
            mean, std = p
            _require(std > 0.0, where, 'std must be > 0')
            return stats.norm(loc=mean, scale=std)
        if d is Distribution.TRUNCNORM:
            mean, std, low, high = p
            _require(std > 0.0, where, 'std must be > 0')
            _require(low < high, where, 'low must be below high')
            return stats.truncnorm((low - mean) / std, (high - mean) / std, loc=mean, scale=std)
        if d is Distribution.LOGNORMAL:
            mu, sigma = p
            _require(sigma > 0.0, where, 'sigma (of the log) must be > 0')
            return stats.lognorm(s=sigma, scale=math.exp(mu))
        low, mode, high = p
        _require(low < high and low <= mode <= high, where, 'need low <= mode <= high, low < high')
        return stats.triang(c=(mode - low) / (high - low), loc=low, scale=high - low)

    def outside_probability(self) -> float:
        """Probability the distribution puts outside the input's allowed range."""
        spec = SPECS_BY_NAME[self.name]
        frozen = self.frozen()
        below = 0.0 if spec.lower is None else float(frozen.cdf(spec.lower))
        above = 0.0 if spec.upper is None else float(frozen.sf(spec.upper))
        return below + above

    def describe(self) -> str:
        """``normal(mean=200, std=10) kg``."""
        args = ', '.join(
            f'{n}={v:g}'
            for n, v in zip(self.distribution.parameters, self.parameters, strict=True)
        )
        return SPECS_BY_NAME[self.name].with_unit(f'{self.distribution.key}({args})')

    def as_dict(self) -> dict[str, Any]:
        """Plain mapping for JSON output."""
        return {
            'distribution': self.distribution.key,
            **dict(zip(self.distribution.parameters, self.parameters, strict=True)),
            'unit': SPECS_BY_NAME[self.name].unit,
        }


def _require(condition: bool, where: str, why: str) -> None:
    if not condition:
        raise ConfigError(f'{where}: {why}')


@dataclass(frozen=True)
class LoadsConfig:
    """A checked design-load study: varied inputs, the held base, optional run settings."""

    inputs: tuple[InputDistribution, ...]
    base: OpeningInputs
    samples: Optional[int] = None
    seed: Optional[int] = None
    limit_load_n: Optional[float] = None
    glide_duration_s: float = 10.0
    source: str = ''

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the varied inputs, the columns of the samples."""
        return tuple(item.name for item in self.inputs)

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``(size, D)`` draws in the inputs' units; a draw outside a bound is drawn again."""
        out = np.empty((size, len(self.inputs)))
        for j, item in enumerate(self.inputs):
            spec = SPECS_BY_NAME[item.name]
            frozen = item.frozen()
            column = frozen.rvs(size=size, random_state=rng)
            for _ in range(100):
                bad = _outside(spec, column)
                if not bad.any():
                    break
                column[bad] = frozen.rvs(size=int(bad.sum()), random_state=rng)
            else:  # pragma: no cover - needs a probability outside far above the refusal
                raise ConfigError(f'inputs.{item.name}: draws keep falling outside the bounds')
            out[:, j] = column
        return out


def _outside(spec, column: np.ndarray) -> np.ndarray:
    bad = ~np.isfinite(column)
    if spec.lower is not None:
        bad |= (column <= spec.lower) if spec.lower_open else (column < spec.lower)
    if spec.upper is not None:
        bad |= (column >= spec.upper) if spec.upper_open else (column > spec.upper)
    return bad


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
    unknown = sorted(set(document) - _TOP_LEVEL_KEYS)
    if unknown:
        raise ConfigError(
            f'unknown key {unknown[0]!r}; known: {", ".join(sorted(_TOP_LEVEL_KEYS))}'
        )
    raw_inputs = document.get('inputs')
    if not isinstance(raw_inputs, Mapping) or not raw_inputs:
        raise ConfigError('"inputs" must map at least one model input to a distribution')
    fixed = document.get('fixed') or {}
    if not isinstance(fixed, Mapping):
        raise ConfigError('"fixed" must map model inputs to values')
    inputs = []
    for name, entry in raw_inputs.items():
        if name not in SPECS_BY_NAME:
            raise ConfigError(f'inputs: unknown model input {name!r}')
        if name in fixed:
            raise ConfigError(f'{name} is both varied (inputs) and held (fixed)')
        if not isinstance(entry, Mapping) or len(entry) != 1:
            raise ConfigError(f'inputs.{name}: expected one distribution, e.g. {{normal: [m, s]}}')
        ((key, params),) = entry.items()
        if not isinstance(params, (list, tuple)):
            raise ConfigError(f'inputs.{name}: {key} needs a list of numbers')
        try:
            numbers = tuple(float(v) for v in params)
        except (TypeError, ValueError):
            raise ConfigError(
                f'inputs.{name}: {key} {params!r} is not a list of numbers'
            ) from None
        item = InputDistribution(name, Distribution.from_key(str(key)), numbers)
        outside = item.outside_probability()
        if outside > MAX_OUTSIDE_PROBABILITY:
            spec = SPECS_BY_NAME[name]
            raise ConfigError(
                f'inputs.{name}: {item.describe()} puts {outside:.3g} of its probability outside '
                f'the allowed {spec.with_unit(spec.bound_text())} (at most '
                f'{MAX_OUTSIDE_PROBABILITY:g}); truncate it (truncnorm) or narrow it'
            )
        inputs.append(item)
    try:
        base = OpeningInputs.from_mapping({k: _fixed_value(k, v) for k, v in fixed.items()})
    except InputError as error:
        raise ConfigError(f'fixed: {error}') from None
    samples = _optional_int(document, 'samples', minimum=1)
    seed = _optional_int(document, 'seed', minimum=0)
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
    return LoadsConfig(tuple(inputs), base, samples, seed, limit, glide, source)


def _fixed_value(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InputError(f'{name} = {value!r} is not a number')
    return float(value)


def _optional_int(document: Mapping, key: str, minimum: int) -> Optional[int]:
    value = document.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ConfigError(f'{key} = {value!r} must be an integer >= {minimum}')
    return value


def _positive(value: Any, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f'{name} = {value!r} is not a number') from None
    if not (math.isfinite(number) and number > 0.0):
        raise ConfigError(f'{name} = {number} must be finite and > 0 N')
    return number
