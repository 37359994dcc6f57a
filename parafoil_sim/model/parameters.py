"""One drop's inputs as a typed value: :class:`OpeningInputs`, made from the one spec list.

The inputs themselves (names, defaults, bounds, units) are stated once, in
:data:`.input_specs.INPUT_SPECS`; :class:`OpeningInputs` has one float field per entry, in
its order, with its default, and checks each against its bound on construction. This module
re-exports the spec list's names, so ``from parafoil_sim.model.parameters import INPUT_SPECS``
and the like keep working.
"""

from dataclasses import asdict, dataclass, fields
import math
from typing import Any, Mapping

from .dynamics import DropConstants, nominal_diameter_m
from .input_specs import (
    check_apparent_mass,
    check_ground_below_deploy,
    check_reefing,
    check_snatch_mass,
    check_wing_loading,
    COLUMN,
    DEFAULT_GLIDE_DURATION_S,
    DIMENSIONLESS,
    GLIDE_DURATION_SPEC,
    INPUT_ORDER,
    INPUT_SPECS,
    InputColumns,
    InputError,
    InputSpec,
    SPECS_BY_NAME,
    WING_LOADING_BOUNDS_KGPM2,
)

__all__ = [
    'COLUMN',
    'DEFAULT_GLIDE_DURATION_S',
    'DIMENSIONLESS',
    'GLIDE_DURATION_SPEC',
    'INPUT_ORDER',
    'INPUT_SPECS',
    'InputColumns',
    'InputError',
    'InputSpec',
    'OpeningInputs',
    'SPECS_BY_NAME',
    'WING_LOADING_BOUNDS_KGPM2',
    'check_apparent_mass',
    'check_ground_below_deploy',
    'check_reefing',
    'check_snatch_mass',
    'check_wing_loading',
]


def _fields_from_specs(cls):
    """Make ``cls`` a frozen dataclass with one float field per input spec, in their order."""
    cls.__annotations__ = {spec.name: float for spec in INPUT_SPECS}
    for spec in INPUT_SPECS:
        setattr(cls, spec.name, spec.default)
    return dataclass(frozen=True)(cls)


@_fields_from_specs
class OpeningInputs:
    """The inputs of one drop, validated on construction.

    One float field per entry of :data:`INPUT_SPECS`, in its order and with its default (the
    paper's validation case): ``OpeningInputs(load_mass_kg=150.0)``. Areas scale with
    ``canopy_area_m2`` through the ratios; see ``drag_area_*_m2`` and ``lift_area_full_m2``.
    """

    def __post_init__(self) -> None:
        for field in fields(self):
            object.__setattr__(
                self, field.name, SPECS_BY_NAME[field.name].check(getattr(self, field.name))
            )
        check_wing_loading(self.total_mass_kg, self.canopy_area_m2)
        check_ground_below_deploy(self.ground_altitude_m, self.deploy_altitude_m)
        check_snatch_mass(self.snatch_speed_mps, self.parafoil_mass_kg)
        check_apparent_mass(self.apparent_mass)
        check_reefing(
            self.reefing_drag_area_ratio,
            self.reefing_duration_s,
            self.drag_area_initial_ratio,
            self.drag_area_spread_ratio,
        )

    @classmethod
    def from_mapping(cls, values: Mapping[str, Any]) -> 'OpeningInputs':
        """Build from a mapping of input names; an unknown name is refused."""
        unknown = sorted(set(values) - set(SPECS_BY_NAME))
        if unknown:
            raise InputError(
                f'unknown model input {unknown[0]!r}; known: {", ".join(SPECS_BY_NAME)}'
            )
        return cls(**values)

    def replace(self, **changes: float) -> 'OpeningInputs':
        """Return a copy with some inputs changed (validated again)."""
        return self.from_mapping({**asdict(self), **changes})

    def as_dict(self) -> dict[str, float]:
        """Return the inputs as a plain ``{name: value}`` dictionary."""
        return asdict(self)

    def row(self) -> tuple[float, ...]:
        """The values in :data:`INPUT_ORDER`: one row of the batch (read by :data:`COLUMN`)."""
        return tuple(getattr(self, name) for name in INPUT_ORDER)

    @property
    def constants(self) -> DropConstants:
        """The derived constants of this drop (:func:`.dynamics.drop_constants`)."""
        return DropConstants.from_inputs(self)

    @property
    def total_mass_kg(self) -> float:
        """System mass M = m_w + m_s, kg."""
        return self.constants.total_mass_kg

    @property
    def deploy_angle_rad(self) -> float:
        """Path angle at line stretch, rad, positive below the horizon."""
        return math.radians(self.deploy_angle_deg)

    @property
    def nominal_diameter_m(self) -> float:
        """Nominal diameter D_0 = sqrt(4 A / pi), m."""
        return nominal_diameter_m(self.canopy_area_m2)

    @property
    def t_f1_s(self) -> float:
        """End of initial inflation, t_f1 = lambda_1 D_0 / v_k, s."""
        return self.constants.t_f1_s

    @property
    def t_f2_s(self) -> float:
        """End of filling, t_f2 = t_f1 + lambda_2 D_0 / v_k, s."""
        return self.constants.t_f2_s

    @property
    def drag_area_initial_m2(self) -> float:
        """(CA)_D,1, m^2."""
        return self.constants.drag_area_initial_m2

    @property
    def drag_area_spread_m2(self) -> float:
        """(CA)_D,2, m^2."""
        return self.constants.drag_area_spread_m2

    @property
    def drag_area_full_m2(self) -> float:
        """(CA)_D,s, m^2."""
        return self.constants.drag_area_full_m2

    @property
    def lift_area_full_m2(self) -> float:
        """(CA)_L,s, m^2."""
        return self.constants.lift_area_full_m2
