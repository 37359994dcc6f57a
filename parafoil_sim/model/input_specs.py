"""The inputs of the opening model, stated once: names, defaults, bounds, units, columns.

:data:`INPUT_SPECS` is the one list. Everything that takes model inputs reads it:
:class:`~.parameters.OpeningInputs` (its fields, defaults and validation), the batch's
columns (:data:`INPUT_ORDER`, :data:`COLUMN`), the real-time node's parameter descriptors,
the command lines and the Sobol study's bounds. Defaults are the paper's validation case (its
Tables 1 and 2). This module imports no other module of the model, so that the equations
(:mod:`.dynamics`) can read a drop's inputs by :data:`COLUMN`.
"""

from collections import namedtuple
from dataclasses import dataclass
import math
from typing import Any, Callable, Optional

import numpy as np

#: Simulated time after full opening (t_f2) before a drop ends, s: every engine's default.
DEFAULT_GLIDE_DURATION_S = 10.0

#: The unit of a ratio or factor; never printed (see :meth:`InputSpec.with_unit`).
DIMENSIONLESS = '1'


class InputError(ValueError):
    """A model input that breaks its bound, or is NaN or infinite."""


def shown(value: float, *bounds: Optional[float]) -> str:
    """``value`` as ``:g``, or with every digit (repr) where ``:g`` would round it to a bound.

    ``50.00000000000001`` outside ``[2, 50]`` reads ``50.00000000000001``, not ``50``.
    """
    text = f'{value:g}'
    if float(text) != value and float(text) in bounds:
        return repr(float(value))
    return text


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
                f'{self.name} = {self.with_unit(shown(number, self.lower, self.upper))} is outside'
                f' {self.with_unit(self.bound_text())}'
            )
        return number


def _spec(name, default, lower, upper, unit, description, lower_open=False, upper_open=False):
    return InputSpec(name, default, lower, upper, unit, description, lower_open, upper_open)


#: Every model input, in the order of the paper's tables. Each bound has a physical reason
#: (the comment above it) and together they keep every drop finite and computable: with the
#: wing-loading bound below, the fastest rate of the equations, rho_0 v_k (CA)_D / M, stays
#: below 750 /s (300 m/s, CD 2 on 1 kg/m^2) and each stage lasts 0.3 ms to 250 s, so every
#: drop ends (test/model/test_input_domain.py).
INPUT_SPECS: tuple[InputSpec, ...] = (
    # 1 kg: the smallest payloads that ram-air parafoils carry (sondes, small drones); 20 t:
    # the heaviest precision airdrop systems. A load of 1e-8 kg made the equations stiff.
    _spec('load_mass_kg', 200.0, 1.0, 20000.0, 'kg', 'mass of the suspended load m_w'),
    # Up to a tenth of the heaviest load (canopy, lines and slider).
    _spec(
        'parafoil_mass_kg', 0.0, 0.0, 2000.0, 'kg', 'mass of the parafoil m_s (not in the paper)'
    ),
    # 0.5 m^2: the smallest ram-air canopies (drone recovery); 2000 m^2: twice the largest built.
    _spec('canopy_area_m2', 60.0, 0.5, 2000.0, 'm^2', 'canopy area A'),
    # 10 m/s (q = 60 Pa at sea level): below it a ram-air canopy cannot take its shape at line
    # stretch; 300 m/s is Mach 0.9, the limit of an incompressible model.
    _spec('deploy_speed_mps', 40.0, 10.0, 300.0, 'm/s', 'speed along the path at line stretch'),
    # The 1976 Standard Atmosphere of the model ends at 20 km.
    _spec('deploy_altitude_m', 530.0, 0.0, 20000.0, 'm', 'altitude at line stretch'),
    # Level to vertical descent after release or a drogue, and climbs of up to 60 deg; a
    # steeper climb stalls at the apex, where the path form (dtheta/dt ~ 1/v) is singular.
    _spec(
        'deploy_angle_deg', 3.0, -60.0, 90.0, 'deg', 'path angle at line stretch, below horizon'
    ),
    # At line stretch the canopy is a packed bundle: at most a tenth of the canopy area
    # (30 times the paper's 0.2 m^2 on 60 m^2).
    _spec(
        'drag_area_initial_ratio',
        0.2 / 60.0,
        0.0,
        0.1,
        '1',
        'drag area at line stretch over canopy area, (CA)_D,1 / A',
        True,
    ),
    # Drag coefficients on the canopy area: no canopy exceeds CD ~ 1.5 (a hemispherical cup,
    # the draggiest shape); 2 leaves room for over-inflation.
    _spec(
        'drag_area_spread_ratio',
        48.0 / 60.0,
        0.0,
        2.0,
        '1',
        'drag area at the end of initial inflation over canopy area, (CA)_D,2 / A',
        True,
    ),
    # A full ram-air canopy with its lines has CD >= ~0.1 (glide ratio <= ~6); 0.05 with the
    # lift bound allows glide ratios up to 30. Upper bound as the spread ratio.
    _spec(
        'drag_area_full_ratio',
        12.6 / 60.0,
        0.05,
        2.0,
        '1',
        'drag area of the full canopy over canopy area, (CA)_D,s / A',
    ),
    # A ram-air wing stalls below CL ~ 1.2 on its area; 1.5 leaves margin.
    _spec(
        'lift_area_full_ratio',
        34.8 / 60.0,
        0.0,
        1.5,
        '1',
        'lift area of the full canopy over canopy area, (CA)_L,s / A',
    ),
    # The stages last lambda nominal diameters of travel (the paper: 5 and 1.8); measured fill
    # distances lie within about 1 to 30 diameters, so [0.5, 50] and [0.1, 50]: with the speed
    # and area bounds, t_f1 and t_f2 - t_f1 lie between 0.3 ms and 250 s. lambda_1 = 1e308
    # made t_f1 infinite.
    _spec('lambda_initial', 5.0, 0.5, 50.0, '1', 'initial inflation time factor lambda_1'),
    _spec('lambda_filling', 1.8, 0.1, 50.0, '1', 'filling time factor lambda_2'),
    # Shape of the initial inflation law: from a fast start (n = 1/4) to a late one (n = 8).
    _spec('inflation_exponent', 1.0, 0.25, 8.0, '1', 'exponent n of the initial inflation law'),
    # --- the guided descent (docs/steering.md): typical of a cargo ram-air canopy, not of a
    # given one; docs/steering.md says how to fit them from one flight.
    # Cargo ram-air canopies bank 15 to 30 deg at full toggle; past 45 deg a point mass with
    # a lag is no longer a fair model of the spiral.
    _spec('max_bank_deg', 20.0, 0.0, 45.0, 'deg', 'steady bank at full asymmetric brake'),
    # 0.05 s: a small canopy on short lines; 10 s: the largest, with long lines.
    _spec(
        'bank_time_constant_s', 1.0, 0.05, 10.0, 's', 'first-order lag from brake command to bank'
    ),
    # Relative increase of the glide's drag and lift areas at full symmetric brake.
    _spec('brake_drag_gain', 1.0, 0.0, 5.0, '1', 'relative drag area increase at full brake'),
    _spec('brake_lift_gain', 0.4, 0.0, 3.0, '1', 'relative lift area increase at full brake'),
    # The highest airfields are below 4.5 km; 9 km leaves room for a mountain drop zone. Not
    # above deploy_altitude_m (check_ground_below_deploy).
    _spec('ground_altitude_m', 0.0, 0.0, 9000.0, 'm', 'elevation of the ground (touchdown)'),
    # --- the snatch at line stretch (docs/model.md; the contract opening_stages.md): the
    # lines come taut between the load and a canopy pack moving slower. 0: no snatch (the
    # default, the paper's model to the bit); 50 m/s: a pack left behind by more than the
    # slowest deploy speed. Needs a canopy mass (check_snatch_mass).
    _spec(
        'snatch_speed_mps',
        0.0,
        0.0,
        50.0,
        'm/s',
        'speed of the load over the canopy pack when the lines come taut',
    ),
    # E A / L of lines and risers together: 1e4 N/m (a few long elastic lines: the snatch
    # then lasts up to 1.4 s) to 1e8 N/m (short steel risers); 1e6 N/m is a cargo rig's
    # Kevlar or Dyneema lines.
    _spec(
        'line_stiffness_n_per_m',
        1e6,
        1e4,
        1e8,
        'N/m',
        'axial stiffness of lines and risers together, E A / L',
    ),
    # Textile lines damp a few to 30 % of critical; 0.9 keeps the spring underdamped, where
    # the snatch has the closed form of docs/model.md.
    _spec('line_damping_ratio', 0.1, 0.0, 0.9, '1', 'damping ratio zeta of the line spring'),
    # --- the reefed stage (docs/model.md; the contract opening_stages.md): a reefing line or
    # a slider holds the canopy at r A for t_r, then lets it open. r = t_r = 0: no reefed
    # stage (the default, the paper's model to the bit); one without the other is refused,
    # and r lies strictly between drag_area_initial_ratio and drag_area_spread_ratio
    # (check_reefing). Below the spread ratio's upper bound, hence open there.
    _spec(
        'reefing_drag_area_ratio',
        0.0,
        0.0,
        2.0,
        '1',
        'reefed drag area over canopy area, r; 0: no reefed stage',
        upper_open=True,
    ),
    # Reefing cutters fire 2 to 20 s after line stretch (CPAS: about 10 s); 120 s keeps the
    # stage within the 250 s that bound every stage's length (see INPUT_SPECS).
    _spec(
        'reefing_duration_s',
        0.0,
        0.0,
        120.0,
        's',
        'time held reefed, t_r (from t_f1 to disreef); 0: no reefed stage',
    ),
    # The disreef inflation lasts lambda_d D_0 / v(t_r1): bounds as lambda_initial's.
    _spec('lambda_disreef', 5.0, 0.5, 50.0, '1', 'disreef inflation time factor lambda_d'),
    # --- the rigid-body descent (docs/rigid_body.md; the contract rigid_body.md), used by
    # descent_model = rigid_body only. Defaults: Yakimenko's small airdrop system, whose
    # geometry every canopy takes by similarity. Ram-air canopies have aspect ratios of 1.5 to
    # 4 and lines of 0.4 to 1.5 spans; the bounds leave margin both sides.
    _spec('aspect_ratio', 2.35, 1.0, 5.0, '1', 'canopy span over chord'),
    _spec(
        'line_length_ratio',
        0.5319,
        0.2,
        2.0,
        '1',
        'height of the canopy above the centre of mass over the span',
    ),
    # From no load drag to a load as draggy as the canopy's area.
    _spec('payload_drag_area_ratio', 0.128, 0.0, 1.0, '1', 'load drag area over canopy area'),
    # 0 or 1 (check_apparent_mass): the Lissaman-Brown apparent mass off or on.
    _spec('apparent_mass', 1.0, 0.0, 1.0, '1', 'Lissaman-Brown apparent mass on (1) or off (0)'),
    # The coefficients, per rad where they take an angle: wide around the values published
    # for ram-air canopies, with the sign of every damping and restoring term kept (a wrong
    # sign flies a divergent body that may never land), CD0 > 0 and CLa > 0 (a glide).
    _spec('CL0', 0.24, -0.5, 1.0, '1', 'lift coefficient at zero angle of attack'),
    _spec('CLa', 2.14, 0.5, 6.0, '1', 'lift coefficient per rad of angle of attack'),
    _spec('CLds', 0.167, -1.0, 1.0, '1', 'lift coefficient per unit of symmetric brake'),
    _spec('CD0', 0.12, 0.03, 1.0, '1', 'drag coefficient at zero angle of attack'),
    _spec('CDa2', 0.33, 0.0, 5.0, '1', 'drag coefficient per rad^2 of angle of attack'),
    _spec('CDds', 0.043, 0.0, 1.0, '1', 'drag coefficient per unit of symmetric brake'),
    _spec('CYb', -0.23, -2.0, 0.0, '1', 'side force coefficient per rad of sideslip'),
    _spec('Clp', -0.84, -5.0, -0.01, '1', 'roll damping coefficient'),
    _spec('Clda', -0.005, -0.1, 0.1, '1', 'roll moment coefficient per unit of asymmetric brake'),
    _spec('Cm0', 0.1, -0.5, 0.5, '1', 'pitch moment coefficient at zero angle of attack'),
    _spec('Cma', -0.72, -5.0, 0.0, '1', 'pitch moment coefficient per rad of angle of attack'),
    _spec('Cmq', -1.49, -10.0, 0.0, '1', 'pitch damping coefficient'),
    _spec('Cnr', -0.27, -2.0, -0.01, '1', 'yaw damping coefficient'),
    _spec('Cnda', 0.0115, 0.0, 0.1, '1', 'yaw moment coefficient per unit of asymmetric brake'),
)

#: Wing loading (load_mass_kg + parafoil_mass_kg) / canopy_area_m2, kg/m^2: ram-air systems
#: fly between about 1.5 (Yakimenko's small airdrop system, 2.2 kg under 1.5 m^2, whose
#: coefficients the rigid body takes; paragliders 3, the paper's case 3.3) and 25 (heavy
#: cargo); [1, 50] leaves margin both sides. The one bound on a combination of inputs: 1 kg
#: under 2000 m^2 falls at 6 cm/s, where the equations are stiff and the fixed-step engines
#: diverge; at 1 kg/m^2 the glide is still some 4 m/s (test/model/test_input_domain.py).
WING_LOADING_BOUNDS_KGPM2 = (1.0, 50.0)


def _refuse_first(bad: np.ndarray, message: Callable[[int], str]) -> None:
    """Raise :class:`InputError` with ``message(row)`` for the first True row of ``bad``.

    The message is prefixed ``row k: `` where ``bad`` holds more than one drop; nothing is
    raised where no row is bad. The one refusal of every ``check_*`` on floats or arrays.
    """
    if bad.any():
        row = int(np.argmax(bad))
        where = f'row {row}: ' if bad.size > 1 else ''
        raise InputError(where + message(row))


def check_wing_loading(total_mass_kg: Any, canopy_area_m2: Any) -> None:
    """Raise :class:`InputError` naming the inputs if a wing loading is outside its bounds.

    Takes floats or arrays (one element per drop; the message names the first bad row).
    """
    mass = np.atleast_1d(np.asarray(total_mass_kg, dtype=float))
    area = np.atleast_1d(np.asarray(canopy_area_m2, dtype=float))
    loading = mass / area
    lower, upper = WING_LOADING_BOUNDS_KGPM2
    _refuse_first(
        ~((loading >= lower) & (loading <= upper)),
        lambda row: (
            'wing loading (load_mass_kg + parafoil_mass_kg) / canopy_area_m2 = '
            f'{float(np.broadcast_to(mass, loading.shape)[row]):g} kg / '
            f'{float(np.broadcast_to(area, loading.shape)[row]):g} m^2 = '
            f'{shown(float(loading[row]), lower, upper)} '
            f'kg/m^2 is outside [{lower:g}, {upper:g}] kg/m^2'
        ),
    )


def check_ground_below_deploy(ground_altitude_m: Any, deploy_altitude_m: Any) -> None:
    """Raise :class:`InputError` if a ground lies above its deploy altitude.

    Takes floats or arrays (one element per drop; the message names the first bad row).
    """
    ground = np.atleast_1d(np.asarray(ground_altitude_m, dtype=float))
    deploy = np.atleast_1d(np.asarray(deploy_altitude_m, dtype=float))
    bad = ~(ground <= deploy)
    _refuse_first(
        bad,
        lambda row: (
            f'ground_altitude_m = {float(np.broadcast_to(ground, bad.shape)[row]):g} m'
            f' is above deploy_altitude_m = {float(np.broadcast_to(deploy, bad.shape)[row]):g} m'
        ),
    )


def check_snatch_mass(snatch_speed_mps: Any, parafoil_mass_kg: Any) -> None:
    """Raise :class:`InputError` for a snatch without a canopy mass (the pack it snatches).

    Takes floats or arrays (one element per drop; the message names the first bad row).
    """
    speed = np.atleast_1d(np.asarray(snatch_speed_mps, dtype=float))
    mass = np.atleast_1d(np.asarray(parafoil_mass_kg, dtype=float))
    bad = (speed > 0.0) & ~(mass > 0.0)
    _refuse_first(
        bad,
        lambda row: (
            f'snatch_speed_mps = {float(np.broadcast_to(speed, bad.shape)[row]):g} m/s'
            ' needs a canopy mass: parafoil_mass_kg must be > 0'
        ),
    )


def check_apparent_mass(apparent_mass: Any) -> None:
    """Raise :class:`InputError` unless ``apparent_mass`` is 0 or 1 (off or on).

    Takes floats or arrays (one element per drop; the message names the first bad row).
    """
    value = np.atleast_1d(np.asarray(apparent_mass, dtype=float))
    _refuse_first(
        ~((value == 0.0) | (value == 1.0)),
        lambda row: f'apparent_mass = {float(value[row]):g} must be 0 or 1',
    )


#: The descent after full opening (rigid_body.md): the point mass of the guided descent (the
#: default, today's numbers to the bit) or the six-degree-of-freedom rigid body. A setting of
#: the flight, not a model input: the opening, and so the batch, is the same in both.
DESCENT_MODELS: tuple[str, ...] = ('point_mass', 'rigid_body')
DESCENT_MODEL_DEFAULT = 'point_mass'


def check_descent_model(descent_model: Any) -> str:
    """Return ``descent_model`` if it is one of :data:`DESCENT_MODELS`, else raise."""
    if descent_model not in DESCENT_MODELS:
        raise InputError(
            f'descent_model = {descent_model!r} is not one of {", ".join(DESCENT_MODELS)}'
        )
    return descent_model


def check_reefing(ratio: Any, duration_s: Any, initial_ratio: Any, spread_ratio: Any) -> None:
    """Raise :class:`InputError` for a reefed stage the contract refuses.

    A reefed stage needs both ``reefing_drag_area_ratio`` r and ``reefing_duration_s`` t_r
    (one without the other is refused), and its r lies strictly between
    ``drag_area_initial_ratio`` and ``drag_area_spread_ratio`` (the canopy opens past its
    line-stretch area and is held short of its spread one). Takes floats or arrays (one
    element per drop; the message names the first bad row).
    """
    r, t_r, initial, spread = np.broadcast_arrays(
        *(np.atleast_1d(np.asarray(a, dtype=float)) for a in (ratio, duration_s, initial_ratio,
                                                             spread_ratio))
    )  # fmt: skip
    problems = (
        (
            (r > 0.0) & ~(t_r > 0.0),
            lambda k: (
                f'reefing_drag_area_ratio = {r[k]:g} needs a reefing_duration_s > 0'
                ' (a reefed stage needs both)'
            ),
        ),
        (
            (t_r > 0.0) & ~(r > 0.0),
            lambda k: (
                f'reefing_duration_s = {t_r[k]:g} s needs a reefing_drag_area_ratio > 0'
                ' (a reefed stage needs both)'
            ),
        ),
        (
            (r > 0.0) & (t_r > 0.0) & ~((r > initial) & (r < spread)),
            lambda k: (
                f'reefing_drag_area_ratio = {shown(r[k], initial[k], spread[k])} is not'
                f' strictly between drag_area_initial_ratio = {initial[k]:g} and'
                f' drag_area_spread_ratio = {spread[k]:g}'
            ),
        ),
    )
    for bad, message in problems:
        _refuse_first(bad, message)


SPECS_BY_NAME: dict[str, InputSpec] = {spec.name: spec for spec in INPUT_SPECS}

#: How long a drop glides after full opening: one entry for the node's parameter and every
#: offline tool (simulate_opening, the study and design-load configurations). At least 0.1 s
#: so that every drop reaches the gliding phase (t_f2 itself belongs to filling; 0 skipped the
#: phase); at most an hour (guided_descent.md: a guided flight from high altitude lands within
#: it), which bounds a drop's time and memory (1e9 s ran past 615 MB).
GLIDE_DURATION_SPEC = InputSpec(
    'glide_duration_s',
    DEFAULT_GLIDE_DURATION_S,
    0.1,
    3600.0,
    's',
    'simulated time after full opening (t_f2) before the drop ends',
)

#: The horizontal wind of a guided drop, each component towards east and north, m/s: the
#: constant wind's two inputs and every row of a wind profile. The strongest jet-stream cores
#: measured blow at about 110 m/s; 1e6 m/s flew a drop 11 486 km.
WIND_LIMIT_MPS = 120.0
WIND_SPECS: tuple[InputSpec, ...] = (
    InputSpec(
        'wind_east_mps', 0.0, -WIND_LIMIT_MPS, WIND_LIMIT_MPS, 'm/s', 'constant wind towards east'
    ),
    InputSpec(
        'wind_north_mps',
        0.0,
        -WIND_LIMIT_MPS,
        WIND_LIMIT_MPS,
        'm/s',
        'constant wind towards north',
    ),
)
WIND_SPECS_BY_NAME: dict[str, InputSpec] = {s.name: s for s in WIND_SPECS}

#: The input names in the order of :data:`INPUT_SPECS`: the fields of
#: :class:`~.parameters.OpeningInputs` and the columns of the batch's sample array.
INPUT_ORDER: tuple[str, ...] = tuple(spec.name for spec in INPUT_SPECS)

#: The type of :data:`COLUMN`: a named tuple with one field per input, in :data:`INPUT_ORDER`.
InputColumns = namedtuple('InputColumns', INPUT_ORDER)

#: Column of each input in one drop's row of values (``values[COLUMN.load_mass_kg]``), derived
#: from the order of :data:`INPUT_SPECS`. The equations and the engines read a drop's inputs
#: through it, never by a hand-written position; numba compiles each as a constant.
COLUMN = InputColumns(*range(len(INPUT_ORDER)))
