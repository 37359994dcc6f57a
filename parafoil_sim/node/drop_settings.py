"""The snapshot a drop of the node is flown from, and the phases the drop goes through.

:class:`DropSettings` (the model inputs and the node's settings of one drop, checked),
the node's own settings' specs and defaults, and the names of the phases. Nothing here
solves or steps the model, so the ``deploy`` client and the parameter declarations import it
without the solvers and their start-up (scipy.integrate): the drop itself is
:mod:`parafoil_sim.node.drop_session`.
"""

from dataclasses import dataclass, field
from typing import Any, Mapping

from parafoil_sim.model.guided import GuidedInputs, WindProfile
from parafoil_sim.model.input_specs import check_descent_model, DESCENT_MODEL_DEFAULT
from parafoil_sim.model.parameters import (
    GLIDE_DURATION_SPEC,
    InputError,
    InputSpec,
    OpeningInputs,
    SPECS_BY_NAME,
)
from parafoil_sim.model.stepper import Phase
from parafoil_sim.sensors.settings import TelemetrySettings

IDLE = Phase.IDLE
INITIAL_INFLATION = Phase.INITIAL_INFLATION
REEFED = Phase.REEFED
DISREEF = Phase.DISREEF
FILLING = Phase.FILLING
GLIDING = Phase.GLIDING
LANDED = Phase.LANDED
ABORTED = Phase.ABORTED
ACTIVE_PHASES = (INITIAL_INFLATION, FILLING, GLIDING)
#: The phases of a drop in flight, in flight order: :data:`OPENING_PHASES` without a reefed
#: stage, :data:`REEFED_OPENING_PHASES` with one (:attr:`DropSettings.opening_phases`).
OPENING_PHASES = ACTIVE_PHASES
REEFED_OPENING_PHASES = (INITIAL_INFLATION, REEFED, DISREEF, FILLING, GLIDING)
FINAL_PHASES = (IDLE, LANDED, ABORTED)

#: Numeric settings of the node, checked like the model inputs. With the model's bounds (the
#: opening lasts at most 250 s + 250 s) a drop lasts at most 500 s + 600 s simulated, so at
#: most 1100 / 0.01 s = 31 h of wall time, and never less than one tick.
SETTING_SPECS: tuple[InputSpec, ...] = (
    # 1 Hz: slower is no longer a stream; 1000 Hz: the fastest a Python node ticks steadily.
    InputSpec('update_rate_hz', 100.0, 1.0, 1000.0, 'Hz', 'publishing rate while a drop runs'),
    # 0.01: a slow motion of 100 that keeps the wall duration of a drop bounded (5e-324 never
    # advanced); 100: faster than that the ticks at 1000 Hz skip the opening.
    InputSpec('real_time_factor', 1.0, 0.01, 100.0, '1', 'simulated seconds per wall second'),
    GLIDE_DURATION_SPEC,  # the model's entry, shared with the offline tools
)
SETTINGS_BY_NAME: dict[str, InputSpec] = {spec.name: spec for spec in SETTING_SPECS}
PUBLISH_CLOCK_DEFAULT = False
#: The node's ``descent_model`` parameter: the plant after full opening, one of
#: :data:`~parafoil_sim.model.input_specs.DESCENT_MODELS` (the model's setting, one name).
DESCENT_MODEL = 'descent_model'
FRAME_ID_DEFAULT = 'map'
CHILD_FRAME_ID = 'parafoil'
#: The node parameters of the wind profile (double arrays, empty by default: the constant
#: wind), in the order of :class:`WindProfile`'s columns.
WIND_PROFILE_NAMES = (
    'wind_profile_altitudes_m',
    'wind_profile_east_mps',
    'wind_profile_north_mps',
)


def wind_profile_of(values: Mapping[str, Any]) -> WindProfile:
    """The wind profile of the node parameters in ``values`` (missing ones empty).

    Raises
    ------
    InputError
        The model's refusal (:class:`WindProfile`): lengths differ, an altitude does not
        increase strictly, a value is not finite.
    """
    columns = [tuple(values.get(name) or ()) for name in WIND_PROFILE_NAMES]
    return WindProfile(*columns)


@dataclass(frozen=True)
class DropSettings:
    """The snapshot taken at deploy: model inputs and the node settings of one drop."""

    inputs: OpeningInputs = field(default_factory=OpeningInputs)
    update_rate_hz: float = SETTINGS_BY_NAME['update_rate_hz'].default
    real_time_factor: float = SETTINGS_BY_NAME['real_time_factor'].default
    glide_duration_s: float = SETTINGS_BY_NAME['glide_duration_s'].default
    publish_clock: bool = PUBLISH_CLOCK_DEFAULT
    frame_id: str = FRAME_ID_DEFAULT
    telemetry: TelemetrySettings = field(default_factory=TelemetrySettings)
    #: The wind profile of the guided descent (empty: the constant wind); heading and
    #: constant wind are the telemetry settings' (one parameter each), brakes and ground
    #: model inputs.
    wind_profile: WindProfile = field(default_factory=WindProfile)
    #: The plant after full opening (:func:`parafoil_sim.model.plant.make_plant`):
    #: ``point_mass`` or ``rigid_body``.
    descent_model: str = DESCENT_MODEL_DEFAULT
    #: The heading and air of the drop, built from the above (``TelemetrySettings``'s one
    #: builder).
    guided: GuidedInputs = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, 'guided', self.telemetry.guided_inputs(self.wind_profile))
        for spec in SETTING_SPECS:
            object.__setattr__(self, spec.name, spec.check(getattr(self, spec.name)))
        if not isinstance(self.publish_clock, bool):
            raise InputError(f'publish_clock = {self.publish_clock!r} is not a bool')
        if not isinstance(self.frame_id, str) or not self.frame_id.strip():
            raise InputError(f'frame_id = {self.frame_id!r} must be a non-empty string')
        check_descent_model(self.descent_model)

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> 'DropSettings':
        """Build from ``{parameter name: value}``; unknown names are ignored.

        Raises
        ------
        InputError
            Naming the first input or setting that is NaN, infinite or out of its bound.
        """
        model = {name: values[name] for name in SPECS_BY_NAME if name in values}
        own = {
            name: values[name]
            for name in (*SETTINGS_BY_NAME, 'publish_clock', 'frame_id', DESCENT_MODEL)
            if name in values
        }
        return cls(
            inputs=OpeningInputs.from_mapping(model),
            telemetry=TelemetrySettings.from_values(values),
            wind_profile=wind_profile_of(values),
            **own,
        )

    @property
    def reefed(self) -> bool:
        """True for a drop with a reefed stage (``reefing_drag_area_ratio`` > 0)."""
        return self.inputs.reefing_drag_area_ratio > 0.0

    @property
    def opening_phases(self) -> tuple[Phase, ...]:
        """The phases of this drop in flight, in order (``reefed``, ``disreef`` if reefed)."""
        return REEFED_OPENING_PHASES if self.reefed else OPENING_PHASES

    @property
    def end_time_s(self) -> float:
        """Simulated time at which the drop ends unless it lands first, s.

        ``t_f2 + glide_duration_s``: infinite for a reefed drop, whose t_f2 is known only at
        disreef (the session's :attr:`~.drop_session.DropSession.end_time_s` is the flown one).
        """
        return self.inputs.t_f2_s + self.glide_duration_s

    @property
    def period_s(self) -> float:
        """Wall time between two ticks, s."""
        return 1.0 / self.update_rate_hz
