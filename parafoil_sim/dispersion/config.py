"""The configuration of a landing-dispersion study: what scatters, around what, flown how.

One YAML file, in the distribution schema of every study (:mod:`parafoil_sim.distributions`)::

    samples: 100
    seed: 0
    controller: parafoil_sim.guidance.controller:HomingController   # or your module:Class
    control_rate_hz: 10.0
    glide_duration_s: 600.0
    sensor_noise: true
    descent_model: point_mass    # or rigid_body (docs/rigid_body.md); --descent-model overrides
    telemetry:                   # the nominal drop: release point, heading, wind, target
      track_heading_deg: 0.0
      wind_east_mps: 2.0
      wind_north_mps: 2.0
      target_latitude_deg: 47.3938
      target_longitude_deg: 8.5511
    wind_profile: winds.csv      # optional; relative to this file's folder
    scatter:                     # the draws of the study's own variables (SCATTER_SPECS)
      wind_scale: {uniform: [0.5, 1.5]}
      wind_rotation_deg: {normal: [0.0, 20.0]}
      release_east_error_m: {normal: [0.0, 100.0]}
    inputs:                      # model inputs, as in design_loads (optional here)
      load_mass_kg: {normal: [200.0, 10.0]}
    fixed:
      deploy_altitude_m: 1000.0

``telemetry`` takes the node's telemetry settings by their parameter names (the deploy point,
the heading, the constant wind, the sensor noise levels, the magnetic field) and the target;
each is checked by its specification. A drop's wind is the nominal one (the constant wind,
or the profile when given) scaled by ``wind_scale`` and turned clockwise by
``wind_rotation_deg``; its release point is the nominal one moved by the release errors; its
heading the nominal plus ``heading_error_deg``. Every key is checked before anything is flown:
an unknown key, a bad value or a distribution outside its variable's bounds is refused
naming it (exit 2).
"""

from dataclasses import dataclass, field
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
from ..distributions import InputDistribution, parse_inputs, parse_scatter, Scatter
from ..guidance.controller import CONTROL_RATE_SPEC, load_controller_class
from ..guided_files import read_wind_profile
from ..model.guided import GuidedInputs, WindProfile
from ..model.input_specs import check_descent_model, DESCENT_MODEL_DEFAULT, InputSpec
from ..model.parameters import GLIDE_DURATION_SPEC, InputError
from ..sensors.settings import TELEMETRY_SPECS_BY_NAME, TelemetrySettings

#: The reference guidance law (docs/guidance.md), the default controller.
REFERENCE_CONTROLLER = 'parafoil_sim.guidance.controller:HomingController'
DEFAULT_SAMPLES = 100
#: The most draws of a study (``samples``, ``--samples``): each draw flies twice, about 0.3 s
#: on one core (docs/dispersion.md), so a million is three days of one core, and estimates
#: the CEPs to about 0.1 %; more is a typing error, not a study (1e12 wanted 43.7 TiB).
MAX_SAMPLES = 1_000_000
#: What the refusal of more draws than :data:`MAX_SAMPLES` says.
MAX_SAMPLES_WHY = ' (a million draws fly for about three days on one core)'
DEFAULT_SEED = 0
DEFAULT_GLIDE_DURATION_S = 600.0

#: The study's own scattered variables (not model inputs): their units, bounds and the value
#: of a drop that does not vary them.
SCATTER_SPECS: tuple[InputSpec, ...] = (
    InputSpec('wind_scale', 1.0, 0.0, 10.0, '1', 'factor on the nominal wind (and profile)'),
    InputSpec(
        'wind_rotation_deg', 0.0, -180.0, 180.0, 'deg', 'nominal wind turned clockwise by this'
    ),
    InputSpec(
        'release_east_error_m', 0.0, -20000.0, 20000.0, 'm', 'release point east of nominal'
    ),
    InputSpec(
        'release_north_error_m', 0.0, -20000.0, 20000.0, 'm', 'release point north of nominal'
    ),
    InputSpec(
        'heading_error_deg', 0.0, -180.0, 180.0, 'deg', 'track heading at release minus nominal'
    ),
)
SCATTER_SPECS_BY_NAME: dict[str, InputSpec] = {s.name: s for s in SCATTER_SPECS}

_TOP_LEVEL_KEYS = {
    'samples',
    'seed',
    'controller',
    'control_rate_hz',
    'glide_duration_s',
    'sensor_noise',
    'descent_model',
    'telemetry',
    'wind_profile',
    'scatter',
    'inputs',
    'fixed',
}
#: Telemetry settings the file may not give: the noise seed is each draw's own.
_NOT_IN_TELEMETRY = {'noise_seed', 'sensor_noise'}


@dataclass(frozen=True)
class DispersionConfig:
    """A checked landing-dispersion study."""

    scatter: tuple[InputDistribution, ...]
    model: Scatter
    telemetry: TelemetrySettings
    wind_profile: WindProfile = field(default_factory=WindProfile)
    controller: str = REFERENCE_CONTROLLER
    control_rate_hz: float = CONTROL_RATE_SPEC.default
    glide_duration_s: float = DEFAULT_GLIDE_DURATION_S
    sensor_noise: bool = True
    #: The plant both flights of a draw fly (:data:`.model.input_specs.DESCENT_MODELS`).
    descent_model: str = DESCENT_MODEL_DEFAULT
    samples: Optional[int] = None
    seed: Optional[int] = None
    source: str = ''

    @property
    def names(self) -> tuple[str, ...]:
        """The columns of a draw: the scattered variables, then the varied model inputs."""
        return self.draws.names

    @property
    def draws(self) -> Scatter:
        """Every varied variable, the study's then the model's, as one scatter to sample."""
        return Scatter((*self.scatter, *self.model.inputs), self.model.base)

    @property
    def target(self) -> tuple[float, float]:
        """``(latitude, longitude)`` of the target, deg."""
        assert self.telemetry.target is not None  # checked on reading
        return self.telemetry.target

    def sample(self, rng: np.random.Generator, size: int) -> np.ndarray:
        """``(size, D)`` draws in the variables' units, column by column from ``rng``."""
        return self.draws.sample(rng, size)


def default_config_path() -> Path:
    """The installed ``config/landing_dispersion.yaml`` (or the source copy)."""
    return installed_config_path('landing_dispersion.yaml')


def load_config(path: Path) -> DispersionConfig:
    """Read and check a configuration, or raise :class:`ConfigError` naming the entry."""
    document = read_yaml_file(Path(path), 'landing-dispersion configuration')
    try:
        return config_from_mapping(document, source=str(path), folder=Path(path).parent)
    except ConfigError as error:
        raise ConfigError(f'{path}: {error}') from None


def config_from_mapping(
    document: Any, source: str = '', folder: Path = Path('.')
) -> DispersionConfig:
    """Check a parsed configuration; ``folder`` is where a relative ``wind_profile`` is."""
    if not isinstance(document, Mapping):
        raise ConfigError('expected a mapping with "telemetry" (the target) and "scatter"')
    refuse_unknown_keys(document, _TOP_LEVEL_KEYS)
    scatter = parse_inputs(document.get('scatter'), SCATTER_SPECS_BY_NAME, 'scatter')
    model = parse_scatter(document, inputs_required=False)
    sensor_noise = document.get('sensor_noise', True)
    if not isinstance(sensor_noise, bool):
        raise ConfigError(f'sensor_noise = {sensor_noise!r} must be true or false')
    telemetry = _telemetry(document.get('telemetry'), sensor_noise)
    controller = document.get('controller', REFERENCE_CONTROLLER)
    if not isinstance(controller, str):
        raise ConfigError(f'controller = {controller!r} must be module:Class')
    try:
        load_controller_class(controller)
    except ValueError as error:
        raise ConfigError(str(error)) from None
    profile = WindProfile()
    if document.get('wind_profile') is not None:
        where = folder / str(document['wind_profile'])
        try:
            profile = read_wind_profile(where)
        except InputError as error:
            raise ConfigError(f'wind_profile: {error}') from None
    return DispersionConfig(
        scatter=scatter,
        model=model,
        telemetry=telemetry,
        wind_profile=profile,
        controller=controller,
        control_rate_hz=_checked(document, CONTROL_RATE_SPEC, CONTROL_RATE_SPEC.default),
        glide_duration_s=_checked(document, GLIDE_DURATION_SPEC, DEFAULT_GLIDE_DURATION_S),
        sensor_noise=sensor_noise,
        descent_model=descent_model_of(document.get('descent_model', DESCENT_MODEL_DEFAULT)),
        samples=config_integer(
            document, 'samples', minimum=1, maximum=MAX_SAMPLES, why=MAX_SAMPLES_WHY
        ),
        seed=config_integer(document, 'seed', minimum=0),
        source=source,
    )


def descent_model_of(value: Any) -> str:
    """``value`` if it is a descent model, else :class:`ConfigError` naming the setting."""
    try:
        return check_descent_model(value)
    except InputError as error:
        raise ConfigError(str(error)) from None


def _telemetry(raw: Any, sensor_noise: bool) -> TelemetrySettings:
    """The ``telemetry`` section: settings by name, the target required."""
    if not isinstance(raw, Mapping):
        raise ConfigError(
            '`telemetry` must give at least target_latitude_deg and target_longitude_deg'
        )
    known = [n for n in TELEMETRY_SPECS_BY_NAME if n not in _NOT_IN_TELEMETRY]
    known += ['target_latitude_deg', 'target_longitude_deg']
    for name, value in raw.items():
        if name not in known:
            raise ConfigError(f'telemetry: unknown setting {name!r}; known: {", ".join(known)}')
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f'telemetry.{name} = {value!r} is not a number')
    missing = [n for n in ('target_latitude_deg', 'target_longitude_deg') if n not in raw]
    if missing:
        raise ConfigError(f'telemetry: no {missing[0]} (the study measures misses from it)')
    try:
        settings = TelemetrySettings(
            **{k: float(v) for k, v in raw.items()}, sensor_noise=sensor_noise
        )
        GuidedInputs(wind_east_mps=settings.wind_east_mps, wind_north_mps=settings.wind_north_mps)
    except InputError as error:  # the wind's bound is the guided descent's (GuidedInputs)
        raise ConfigError(f'telemetry: {error}') from None
    return settings


def _checked(document: Mapping, spec: InputSpec, default: float) -> float:
    value = document.get(spec.name, default)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f'{spec.name} = {value!r} is not a number')
    try:
        return spec.check(value)
    except InputError as error:
        raise ConfigError(str(error)) from None


def rotated(east: float, north: float, scale: float, clockwise_deg: float) -> tuple[float, float]:
    """The vector ``(east, north)`` times ``scale``, turned clockwise by ``clockwise_deg``."""
    c, s = math.cos(math.radians(clockwise_deg)), math.sin(math.radians(clockwise_deg))
    return scale * (east * c + north * s), scale * (north * c - east * s)
