"""The inputs of the opening model: one list of names, defaults, bounds and units.

Everything that takes model inputs (the solver, the real-time node's parameter descriptors,
the command lines, the Sobol study's bounds) reads them from :data:`INPUT_SPECS`, so there is
a single source for what an input is called, what it defaults to and what it may be.
Defaults are the paper's validation case (its Tables 1 and 2).
"""

from dataclasses import asdict, dataclass, fields
import math
from typing import Any, Mapping, Optional

#: Simulated time after full opening (t_f2) before a drop ends, s: every engine's default.
DEFAULT_GLIDE_DURATION_S = 10.0

#: The unit of a ratio or factor; never printed (see :meth:`InputSpec.with_unit`).
DIMENSIONLESS = '1'


class InputError(ValueError):
    """A model input that breaks its bound, or is NaN or infinite."""


@dataclass(frozen=True)
class InputSpec:
    """Name, default, bound and unit of one model input.

    A bound is ``None`` where there is none; ``lower_open`` / ``upper_open`` make it strict.
    """

    name: str
    default: float
    lower: Optional[float]
    upper: Optional[float]
    unit: str
    description: str
    lower_open: bool = False
    upper_open: bool = False

    def bound_text(self) -> str:
        """Return the allowed interval in the usual bracket notation, e.g. ``(0, 300]``."""
        lo = '-inf' if self.lower is None else f'{self.lower:g}'
        hi = 'inf' if self.upper is None else f'{self.upper:g}'
        left = '(' if (self.lower_open or self.lower is None) else '['
        right = ')' if (self.upper_open or self.upper is None) else ']'
        return f'{left}{lo}, {hi}{right}'

    def with_unit(self, text: str) -> str:
        """Return ``text`` followed by the unit; a dimensionless input (unit ``1``) has none."""
        return text if self.unit == DIMENSIONLESS else f'{text} {self.unit}'

    @property
    def unit_label(self) -> str:
        """The unit for a description: ``kg``, or ``dimensionless`` for unit ``1``."""
        return 'dimensionless' if self.unit == DIMENSIONLESS else self.unit

    def check(self, value: float) -> float:
        """Return ``value`` as a float, or raise :class:`InputError` naming the input."""
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise InputError(f'{self.name} = {value!r} is not a number') from None
        if not math.isfinite(number):
            raise InputError(f'{self.name} = {number} is not finite; allowed {self.bound_text()}')
        below = self.lower is not None and (
            number <= self.lower if self.lower_open else number < self.lower
        )
        above = self.upper is not None and (
            number >= self.upper if self.upper_open else number > self.upper
        )
        if below or above:
            raise InputError(
                f'{self.name} = {self.with_unit(f"{number:g}")} is outside'
                f' {self.with_unit(self.bound_text())}'
            )
        return number


def _spec(name, default, lower, upper, unit, description, lower_open=False, upper_open=False):
    return InputSpec(name, default, lower, upper, unit, description, lower_open, upper_open)


#: Every model input, in the order of the paper's tables.
INPUT_SPECS: tuple[InputSpec, ...] = (
    _spec('load_mass_kg', 200.0, 0.0, 20000.0, 'kg', 'mass of the suspended load m_w', True),
    _spec(
        'parafoil_mass_kg', 0.0, 0.0, 2000.0, 'kg', 'mass of the parafoil m_s (not in the paper)'
    ),
    _spec('canopy_area_m2', 60.0, 0.0, 2000.0, 'm^2', 'canopy area A', True),
    _spec(
        'deploy_speed_mps', 40.0, 0.0, 300.0, 'm/s', 'speed along the path at line stretch', True
    ),
    _spec('deploy_altitude_m', 530.0, 0.0, 20000.0, 'm', 'altitude at line stretch'),
    _spec(
        'deploy_angle_deg', 3.0, -90.0, 90.0, 'deg', 'path angle at line stretch, below horizon'
    ),
    _spec(
        'drag_area_initial_ratio',
        0.2 / 60.0,
        0.0,
        None,
        '1',
        'drag area at line stretch over canopy area, (CA)_D,1 / A',
        True,
    ),
    _spec(
        'drag_area_spread_ratio',
        48.0 / 60.0,
        0.0,
        None,
        '1',
        'drag area at the end of initial inflation over canopy area, (CA)_D,2 / A',
        True,
    ),
    _spec(
        'drag_area_full_ratio',
        12.6 / 60.0,
        0.0,
        None,
        '1',
        'drag area of the full canopy over canopy area, (CA)_D,s / A',
        True,
    ),
    _spec(
        'lift_area_full_ratio',
        34.8 / 60.0,
        0.0,
        None,
        '1',
        'lift area of the full canopy over canopy area, (CA)_L,s / A',
    ),
    _spec('lambda_initial', 5.0, 0.0, None, '1', 'initial inflation time factor lambda_1', True),
    _spec('lambda_filling', 1.8, 0.0, None, '1', 'filling time factor lambda_2', True),
    _spec('inflation_exponent', 1.0, 0.25, 8.0, '1', 'exponent n of the initial inflation law'),
)

SPECS_BY_NAME: dict[str, InputSpec] = {spec.name: spec for spec in INPUT_SPECS}


@dataclass(frozen=True)
class OpeningInputs:
    """The inputs of one drop, validated on construction.

    Defaults are the paper's validation case. Areas scale with ``canopy_area_m2`` through the
    ratios; see ``drag_area_*_m2`` and ``lift_area_full_m2``.
    """

    load_mass_kg: float = SPECS_BY_NAME['load_mass_kg'].default
    parafoil_mass_kg: float = SPECS_BY_NAME['parafoil_mass_kg'].default
    canopy_area_m2: float = SPECS_BY_NAME['canopy_area_m2'].default
    deploy_speed_mps: float = SPECS_BY_NAME['deploy_speed_mps'].default
    deploy_altitude_m: float = SPECS_BY_NAME['deploy_altitude_m'].default
    deploy_angle_deg: float = SPECS_BY_NAME['deploy_angle_deg'].default
    drag_area_initial_ratio: float = SPECS_BY_NAME['drag_area_initial_ratio'].default
    drag_area_spread_ratio: float = SPECS_BY_NAME['drag_area_spread_ratio'].default
    drag_area_full_ratio: float = SPECS_BY_NAME['drag_area_full_ratio'].default
    lift_area_full_ratio: float = SPECS_BY_NAME['lift_area_full_ratio'].default
    lambda_initial: float = SPECS_BY_NAME['lambda_initial'].default
    lambda_filling: float = SPECS_BY_NAME['lambda_filling'].default
    inflation_exponent: float = SPECS_BY_NAME['inflation_exponent'].default

    def __post_init__(self) -> None:
        for field in fields(self):
            object.__setattr__(
                self, field.name, SPECS_BY_NAME[field.name].check(getattr(self, field.name))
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

    @property
    def constants(self):
        """The derived constants of this drop (:func:`.dynamics.drop_constants`)."""
        from .dynamics import DropConstants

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
        from .dynamics import nominal_diameter_m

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
