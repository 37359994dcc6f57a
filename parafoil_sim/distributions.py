"""How model inputs scatter: one YAML schema and one set of distributions for every study.

``sobol_study``, ``design_loads`` (and any later study over the inputs) read the same two
sections of their configuration file::

    inputs:                       # varied inputs, one distribution each, in the input's unit
      load_mass_kg: {normal: [200.0, 10.0]}
      deploy_speed_mps: {truncnorm: [40.0, 2.0, 34.0, 46.0]}
      deploy_altitude_m: {uniform: [430.0, 630.0]}
    fixed:                        # held inputs; any model input left out keeps its default
      canopy_area_m2: 60.0

The distributions (:class:`Kind`) are scipy.stats' ``uniform``, ``norm``, ``truncnorm``,
``lognorm`` and ``triang``, and ``bernoulli`` (1 with a probability, else 0: an event, such
as ``design_loads``' failures). Each varied input is checked against its own specification
(:data:`parafoil_sim.model.parameters.SPECS_BY_NAME`): a distribution that puts more than
:data:`MAX_OUTSIDE_PROBABILITY` of its probability outside the input's allowed range is
refused, naming the input and that probability. Within that tolerance the input's
distribution is the stated one truncated to the allowed range (a change of at most 1e-6 in
probability), both when drawn at random (:meth:`InputDistribution.sample`, a draw outside is
drawn again) and when a design in the unit hypercube is mapped to the input's unit
(:meth:`InputDistribution.ppf`, the inverse cumulative distribution).

The form of the first Sobol study, ``{distribution: uniform, lower: L, upper: U}``, is no
longer read: it is refused with a message that gives the entry in this schema.
"""

from dataclasses import dataclass
import enum
import math
from typing import Any, Mapping, Optional

import numpy as np
from scipy import stats

from .cli import ConfigError
from .model.parameters import InputError, InputSpec, OpeningInputs, SPECS_BY_NAME

#: Largest probability a distribution may put outside its input's allowed range.
MAX_OUTSIDE_PROBABILITY = 1e-6
#: Draws again of the few draws outside the allowed range before giving up.
_MAX_REDRAWS = 100


class Kind(enum.Enum):
    """The distributions an input may have: YAML key and parameter names, in list order."""

    UNIFORM = ('uniform', ('low', 'high'))
    NORMAL = ('normal', ('mean', 'std'))
    TRUNCNORM = ('truncnorm', ('mean', 'std', 'low', 'high'))
    LOGNORMAL = ('lognormal', ('mu', 'sigma'))
    TRIANGULAR = ('triangular', ('low', 'mode', 'high'))
    BERNOULLI = ('bernoulli', ('probability',))

    @property
    def key(self) -> str:
        """Name of the distribution in the YAML file."""
        return self.value[0]

    @property
    def parameters(self) -> tuple[str, ...]:
        """Names of its parameters, in the order of the YAML list."""
        return self.value[1]

    @classmethod
    def from_key(cls, key: str) -> 'Kind':
        """The distribution called ``key`` in YAML, or :class:`ConfigError`."""
        for member in cls:
            if member.key == key:
                return member
        known = ', '.join(member.key for member in cls)
        raise ConfigError(f'unknown distribution {key!r}; known: {known}')


#: The YAML keys of the distributions, in the order of :class:`Kind`.
KNOWN_KEYS: tuple[str, ...] = tuple(member.key for member in Kind)


@dataclass(frozen=True)
class InputDistribution:
    """One varied model input and its distribution, in the input's unit.

    Built only with parameters that make a distribution (:class:`ConfigError` otherwise);
    :func:`parse_inputs` also refuses one with too much probability outside the bounds.
    """

    name: str
    kind: Kind
    parameters: tuple[float, ...]
    #: The specification of the variable (bounds, unit): by default the model input's of
    #: that name; a study's own variables (``landing_dispersion``'s ``scatter``) give theirs.
    spec: Optional[InputSpec] = None
    #: The section of the configuration file it is written in, for messages.
    section: str = 'inputs'

    def __post_init__(self) -> None:
        if self.spec is None:
            if self.name not in SPECS_BY_NAME:
                raise ConfigError(f'inputs: unknown model input {self.name!r}; known: {_known()}')
            object.__setattr__(self, 'spec', SPECS_BY_NAME[self.name])
        self.frozen()  # checks the parameters

    @property
    def unit(self) -> str:
        """Unit of the input, as in the model's specification."""
        return self.spec.unit

    def frozen(self):
        """The scipy.stats frozen distribution, or :class:`ConfigError` on bad parameters."""
        kind, p = self.kind, self.parameters
        where = f'{self.section}.{self.name}: {kind.key} {list(p)}'
        if len(p) != len(kind.parameters) or not all(math.isfinite(v) for v in p):
            raise ConfigError(
                f'{where}: expected {len(kind.parameters)} finite numbers'
                f' [{", ".join(kind.parameters)}]'
            )
        if kind is Kind.UNIFORM:
            low, high = p
            _require(low < high, where, 'low must be below high (to hold it, put it under fixed)')
            return stats.uniform(loc=low, scale=high - low)
        if kind is Kind.NORMAL:
            mean, std = p
            _require(std > 0.0, where, 'std must be > 0')
            return stats.norm(loc=mean, scale=std)
        if kind is Kind.TRUNCNORM:
            mean, std, low, high = p
            _require(std > 0.0, where, 'std must be > 0')
            _require(low < high, where, 'low must be below high')
            return stats.truncnorm((low - mean) / std, (high - mean) / std, loc=mean, scale=std)
        if kind is Kind.LOGNORMAL:
            mu, sigma = p
            _require(sigma > 0.0, where, 'sigma (of the log) must be > 0')
            return stats.lognorm(s=sigma, scale=math.exp(mu))
        if kind is Kind.BERNOULLI:
            (probability,) = p
            _require(0.0 <= probability <= 1.0, where, 'the probability must be within [0, 1]')
            return stats.bernoulli(probability)
        low, mode, high = p
        _require(low < high and low <= mode <= high, where, 'need low <= mode <= high, low < high')
        return stats.triang(c=(mode - low) / (high - low), loc=low, scale=high - low)

    def outside_probability(self) -> float:
        """Probability the distribution puts outside the input's allowed range."""
        low, high = self._cdf_at_bounds()
        return low + (1.0 - high)

    def _cdf_at_bounds(self) -> tuple[float, float]:
        """The distribution's CDF at the input's lower and upper bound (0 and 1 for none)."""
        spec, frozen = self.spec, self.frozen()
        below = 0.0 if spec.lower is None else float(frozen.cdf(spec.lower))
        # sf is accurate where the CDF is close to 1; 1 - sf(upper) is exactly 1 when it is 0.
        above = 0.0 if spec.upper is None else float(frozen.sf(spec.upper))
        if self.kind is Kind.BERNOULLI:  # integers: a value at a bound has a probability
            if spec.lower is not None and not spec.lower_open:
                below = float(frozen.cdf(math.ceil(spec.lower) - 1))  # P(X < lower)
            if spec.upper is not None and spec.upper_open:
                above = float(frozen.sf(math.ceil(spec.upper) - 1))  # P(X >= upper)
        return below, 1.0 - above

    def ppf(self, unit_samples: np.ndarray) -> np.ndarray:
        """Map samples in [0, 1] to the input's unit: the inverse CDF, truncated to the bounds.

        The distribution is truncated to the input's allowed range. For one inside the range
        (a uniform on bounds inside it) that is the identity: ``ppf(u)`` is scipy's
        ``ppf(u)``, bit for bit.
        """
        u = np.asarray(unit_samples, dtype=float)
        low, high = self._cdf_at_bounds()
        if (low, high) == (0.0, 1.0):
            return self.frozen().ppf(u)
        # ppf(cdf(bound)) may round to just outside the bound: the truncated range is closed
        x = self.frozen().ppf(low + (high - low) * u)
        return np.clip(x, self.spec.lower, self.spec.upper)

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``size`` random draws in the input's unit; a draw outside the range is drawn again."""
        frozen = self.frozen()
        column = frozen.rvs(size=size, random_state=rng)
        for _ in range(_MAX_REDRAWS):
            bad = outside(self.spec, column)
            if not bad.any():
                return column
            column[bad] = frozen.rvs(size=int(bad.sum()), random_state=rng)
        # reached only with far more than 1e-6 outside the range, which parse_input refuses
        raise ConfigError(f'{self.section}.{self.name}: draws keep falling outside the bounds')

    def describe(self) -> str:
        """``normal(mean=200, std=10) kg``."""
        args = ', '.join(
            f'{n}={v:g}' for n, v in zip(self.kind.parameters, self.parameters, strict=True)
        )
        return self.spec.with_unit(f'{self.kind.key}({args})')

    def yaml_text(self) -> str:
        """The entry as written in the YAML file: ``{uniform: [1000, 4000]}``."""
        return f'{{{self.kind.key}: [{", ".join(f"{v:g}" for v in self.parameters)}]}}'

    def as_dict(self) -> dict[str, Any]:
        """Plain mapping for JSON output: the distribution, its parameters by name, the unit."""
        return {
            'distribution': self.kind.key,
            **dict(zip(self.kind.parameters, self.parameters, strict=True)),
            'unit': self.unit,
        }


@dataclass(frozen=True)
class Scatter:
    """The ``inputs`` and ``fixed`` sections: the varied inputs and the held base."""

    inputs: tuple[InputDistribution, ...]
    base: OpeningInputs

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the varied inputs, in column order."""
        return tuple(item.name for item in self.inputs)

    def to_physical(self, unit_samples: np.ndarray) -> np.ndarray:
        """Map an ``(N, D)`` design in the unit hypercube to the inputs' units.

        Column by column, by :meth:`InputDistribution.ppf`.
        """
        u = np.asarray(unit_samples, dtype=float)
        if u.ndim != 2 or u.shape[1] != len(self.inputs):
            raise ValueError(f'expected an N x {len(self.inputs)} array, got shape {u.shape}')
        return np.column_stack([item.ppf(u[:, j]) for j, item in enumerate(self.inputs)])

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``(size, D)`` random draws in the inputs' units, input by input from ``rng``."""
        out = np.empty((size, len(self.inputs)))
        for j, item in enumerate(self.inputs):
            out[:, j] = item.sample(rng, size)
        return out


class ScatterStudy:
    """A study configuration whose varied and held inputs are one :class:`Scatter`.

    Mixed into the frozen configuration dataclasses (``LoadsConfig``, ``StudyConfig``), which
    declare the field ``scatter``; these are its views, written once.
    """

    scatter: Scatter

    @property
    def inputs(self) -> tuple[InputDistribution, ...]:
        """The varied inputs and their distributions, in column order."""
        return self.scatter.inputs

    @property
    def base(self) -> OpeningInputs:
        """The held inputs (every input not varied)."""
        return self.scatter.base

    @property
    def names(self) -> tuple[str, ...]:
        """Names of the varied inputs, in column order."""
        return self.scatter.names


def outside(spec: InputSpec, values: np.ndarray) -> np.ndarray:
    """Which ``values`` the input's specification refuses (NaN, infinite, out of bounds)."""
    bad = ~np.isfinite(values)
    if spec.lower is not None:
        bad |= (values <= spec.lower) if spec.lower_open else (values < spec.lower)
    if spec.upper is not None:
        bad |= (values >= spec.upper) if spec.upper_open else (values > spec.upper)
    return bad


def parse_scatter(document: Mapping, inputs_required: bool = True) -> Scatter:
    """Check the ``inputs`` and ``fixed`` sections of a parsed configuration.

    ``inputs_required``: a study whose draws are of other variables (``landing_dispersion``)
    may vary no model input.
    """
    fixed = document.get('fixed') or {}
    if not isinstance(fixed, Mapping):
        raise ConfigError('`fixed` must map model input names to values')
    raw = document.get('inputs')
    inputs = parse_inputs(raw) if inputs_required or raw is not None else ()
    for name in fixed:
        if name not in SPECS_BY_NAME:
            raise ConfigError(f'fixed: unknown model input {name!r}; known: {_known()}')
        if name in (raw or {}):
            raise ConfigError(f'{name} is both varied (under `inputs`) and held (under `fixed`)')
    try:
        base = OpeningInputs.from_mapping({k: _fixed_value(k, v) for k, v in fixed.items()})
    except InputError as error:
        raise ConfigError(f'fixed: {error}') from None
    return Scatter(inputs, base)


def parse_inputs(
    raw: Any, specs: Mapping[str, InputSpec] = SPECS_BY_NAME, section: str = 'inputs'
) -> tuple[InputDistribution, ...]:
    """Check the ``inputs`` section: each model input name to one distribution.

    ``specs`` and ``section``: the variables a section may vary (the model inputs by default)
    and its name in the file.
    """
    if not isinstance(raw, Mapping) or not raw:
        example = next(iter(specs))
        raise ConfigError(
            f'`{section}` must map at least one of its variables to a distribution,'
            f' e.g. {{{example}: {{normal: [mean, std]}}}}'
        )
    return tuple(parse_input(name, entry, specs, section) for name, entry in raw.items())


def parse_input(
    name: Any, entry: Any, specs: Mapping[str, InputSpec] = SPECS_BY_NAME, section: str = 'inputs'
) -> InputDistribution:
    """Check one entry of ``inputs``: ``{kind: [parameters]}``, inside the input's bounds."""
    if name not in specs:
        what = 'model input' if specs is SPECS_BY_NAME else 'variable'
        raise ConfigError(f'{section}: unknown {what} {name!r}; known: {", ".join(specs)}')
    _refuse_old_form(name, entry)
    if not isinstance(entry, Mapping) or len(entry) != 1:
        raise ConfigError(
            f'{section}.{name}: expected one distribution, e.g. {{uniform: [low, high]}}'
            f' or {{normal: [mean, std]}}; known: {", ".join(KNOWN_KEYS)}'
        )
    ((key, params),) = entry.items()
    try:
        kind = Kind.from_key(str(key))
    except ConfigError as error:
        raise ConfigError(f'{section}.{name}: {error}') from None
    if not isinstance(params, (list, tuple)) or not all(_is_number(v) for v in params):
        raise ConfigError(
            f'{section}.{name}: {key} {params!r} is not a list of numbers'
            f' [{", ".join(kind.parameters)}]'
        )
    item = InputDistribution(name, kind, tuple(float(v) for v in params), specs[name], section)
    probability = item.outside_probability()
    if probability > MAX_OUTSIDE_PROBABILITY:
        spec = item.spec
        raise ConfigError(
            f'{section}.{name}: {item.describe()} puts {probability:.3g} of its probability'
            ' outside'
            f' the allowed {spec.with_unit(spec.bound_text())} (at most'
            f' {MAX_OUTSIDE_PROBABILITY:g}); truncate it (truncnorm) or narrow it'
        )
    return item


_OLD_KEYS = {'distribution', 'lower', 'upper', 'mode'}


def _refuse_old_form(name: str, entry: Any) -> None:
    """Refuse ``{distribution: uniform, lower: L, upper: U}`` with its entry in this schema."""
    if not isinstance(entry, Mapping) or not entry or not set(entry) <= _OLD_KEYS:
        return
    old = entry.get('distribution', 'uniform')
    values = {key: entry.get(key, key) for key in ('lower', 'mode', 'upper')}
    order = ('lower', 'mode', 'upper') if old == 'triangular' else ('lower', 'upper')
    written = ', '.join(f'{values[key]:g}' if _is_number(values[key]) else key for key in order)
    raise ConfigError(
        f'inputs.{name}: the form {{distribution, lower, upper}} is no longer read; write'
        f' {name}: {{{old}: [{written}]}} (one schema for every study, docs/sobol.md)'
    )


def _is_number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, float))


def _fixed_value(name: str, value: Any) -> float:
    if not _is_number(value):
        raise InputError(f'{name} = {value!r} is not a number')
    return float(value)


def _require(condition: bool, where: str, why: str) -> None:
    if not condition:
        raise ConfigError(f'{where}: {why}')


def _known() -> str:
    return ', '.join(SPECS_BY_NAME)
