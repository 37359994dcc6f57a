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
``limit_load_n``, ``glide_duration_s`` and ``failures``.

``failures`` are the study's own scattered variables (as ``landing_dispersion``'s
``scatter``, read by the same :func:`~parafoil_sim.distributions.parse_inputs` against their own
specifications, :data:`FAILURES`): each one 1 for a drop that flies the failure, drawn with
a probability::

    failures:
      reefing_skipped: {bernoulli: [0.01]}   # a reefing cutter firing at line stretch

A drop that draws a failure flies the inputs of its :class:`Failure` (``reefing_skipped``:
``reefing_drag_area_ratio`` and ``reefing_duration_s`` at 0, the canopy opening unreefed).
A failure the study's inputs cannot fly (a reefed stage skipped where none is held or
varied) is refused.
"""

from dataclasses import dataclass
import math
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping, Optional

import numpy as np

from ..cli import (
    config_integer,
    ConfigError,
    installed_config_path,
    load_config_file,
    refuse_unknown_keys,
)
from ..distributions import (
    InputDistribution,
    Kind,
    parse_inputs,
    parse_scatter,
    Scatter,
    ScatterStudy,
)
from ..model.parameters import GLIDE_DURATION_SPEC, InputError, InputSpec

_TOP_LEVEL_KEYS = {
    'inputs',
    'fixed',
    'samples',
    'seed',
    'limit_load_n',
    'glide_duration_s',
    'failures',
}


@dataclass(frozen=True)
class Failure:
    """A failure a drop may fly: its variable (1: flown, 0: not) and what a drop flies then."""

    #: The variable: name, bounds [0, 1], unit 1, what it is.
    spec: InputSpec
    #: The model inputs a drop that flies the failure is flown with, whatever was drawn.
    flies: Mapping[str, float]
    #: What a study needs for the failure to change a drop, for the refusal.
    needs: str

    @property
    def name(self) -> str:
        """The failure's name, its key under ``failures`` and its column in loads.csv."""
        return self.spec.name


#: The failures a study may draw, in the order of their columns.
FAILURES: tuple[Failure, ...] = (
    Failure(
        InputSpec(
            'reefing_skipped',
            0.0,
            0.0,
            1.0,
            '1',
            'the reefed stage skipped (a reefing cutter firing at line stretch): the canopy'
            ' opens unreefed',
        ),
        MappingProxyType({'reefing_drag_area_ratio': 0.0, 'reefing_duration_s': 0.0}),
        'a reefed stage (reefing_drag_area_ratio and reefing_duration_s under fixed or inputs)',
    ),
)
FAILURES_BY_NAME: dict[str, Failure] = {failure.name: failure for failure in FAILURES}
FAILURE_SPECS_BY_NAME: dict[str, InputSpec] = {f.name: f.spec for f in FAILURES}


@dataclass(frozen=True)
class LoadsConfig(ScatterStudy):
    """A checked design-load study: varied and held inputs, optional run settings."""

    scatter: Scatter
    samples: Optional[int] = None
    seed: Optional[int] = None
    limit_load_n: Optional[float] = None
    glide_duration_s: float = 10.0
    source: str = ''
    #: The failures drawn (``{bernoulli: [probability]}`` each), in the order of FAILURES.
    failures: tuple[InputDistribution, ...] = ()

    @property
    def failure_names(self) -> tuple[str, ...]:
        """Names of the failures drawn, in column order."""
        return tuple(item.name for item in self.failures)

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``(size, D)`` draws in the inputs' units; a draw outside a bound is drawn again."""
        return self.scatter.sample(rng, size)

    def sample_failures(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``(size, F)`` draws of the failures, 1.0 where a drop flies one, from ``rng``."""
        out = np.empty((size, len(self.failures)))
        for j, item in enumerate(self.failures):
            out[:, j] = item.sample(rng, size)
        return out

    def flown(self, x: np.ndarray, failed: np.ndarray) -> tuple[tuple[str, ...], np.ndarray]:
        """The columns and rows the batch flies: the drawn inputs ``x``, with the failures.

        Without failures, ``(names, x)`` itself. With them, the inputs a failure sets that are
        not varied are added as columns at their held values, and a drop that flies a failure
        (``failed`` 1 in its column) has them at the failure's values.
        """
        if not self.failures:
            return self.names, x
        extra = tuple(
            name
            for item in self.failures
            for name in FAILURES_BY_NAME[item.name].flies
            if name not in self.names
        )
        names = (*self.names, *dict.fromkeys(extra))
        rows = np.column_stack(
            [x, *(np.full(len(x), getattr(self.base, n)) for n in names[x.shape[1] :])]
        )
        for j, item in enumerate(self.failures):
            hit = failed[:, j] == 1.0
            for name, value in FAILURES_BY_NAME[item.name].flies.items():
                rows[hit, names.index(name)] = value
        return names, rows


def default_config_path(name: str = 'design_loads.yaml') -> Path:
    """The installed ``config/<name>`` (ament index, install prefix) or the source copy."""
    return installed_config_path(name)


def load_config(path: Path) -> LoadsConfig:
    """Read and check a design-load configuration, or raise :class:`ConfigError`."""
    return load_config_file(
        path,
        'design-load configuration',
        lambda document: config_from_mapping(document, source=str(path)),
    )


def config_from_mapping(document: Any, source: str = '') -> LoadsConfig:
    """Check a parsed configuration and build a :class:`LoadsConfig`."""
    if not isinstance(document, Mapping):
        raise ConfigError('expected a mapping with "inputs" (and optionally "fixed")')
    refuse_unknown_keys(document, _TOP_LEVEL_KEYS)
    scatter = parse_scatter(document)
    failures = _failures(document.get('failures'), scatter)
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
    return LoadsConfig(scatter, samples, seed, limit, glide, source, failures)


def _failures(raw: Any, scatter: Scatter) -> tuple[InputDistribution, ...]:
    """The ``failures`` section: each a failure of :data:`FAILURES`, ``{bernoulli: [p]}``."""
    if raw is None:
        return ()
    items = parse_inputs(raw, FAILURE_SPECS_BY_NAME, 'failures')
    for item in items:
        if item.kind is not Kind.BERNOULLI:
            raise ConfigError(
                f'failures.{item.name}: {item.yaml_text()} is not a probability; a failure is'
                ' drawn {bernoulli: [probability]}'
            )
        failure = FAILURES_BY_NAME[item.name]
        if all(
            name not in scatter.names and getattr(scatter.base, name) == value
            for name, value in failure.flies.items()
        ):
            held = ', '.join(f'{name} = {value:g}' for name, value in failure.flies.items())
            raise ConfigError(
                f'failures.{item.name}: every drop flies it already ({held}, held and not'
                f' varied): the study needs {failure.needs}'
            )
    # in the order of FAILURES, whatever the file's order
    return tuple(sorted(items, key=lambda item: list(FAILURES_BY_NAME).index(item.name)))


def _positive(value: Any, name: str) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f'{name} = {value!r} is not a number') from None
    if not (math.isfinite(number) and number > 0.0):
        raise ConfigError(f'{name} = {number} must be finite and > 0 N')
    return number
