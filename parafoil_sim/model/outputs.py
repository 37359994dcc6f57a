"""The outputs of a drop: one typed list of what an airdrop engineer signs.

:class:`DropOutputs` is the list: one field per output, each with its unit and definition in
the field's metadata; :data:`OUTPUT_SPECS` is derived from it, so a name, its unit and its
definition are written once (docs/outputs.md gives the same definitions with their reasons).
An output a drop never reaches (it lands before full opening, or before its steady glide) is
``None``: null in JSON, an empty CSV cell, never a made-up number.

:func:`.solver_outputs.solver_outputs` computes them for one drop from the adaptive solver's
dense output; :func:`.batch.drop_outputs` the same list for many drops in one pass.

The glide criterion (``time_to_glide_s``, ``altitude_loss_to_glide_m``) is a property of the
flight, not of where the ground is: it is taken over the whole window ``[0, t_f2 + glide]`` of
the drop's equations, continued below the ground when the drop lands earlier, and the drop
reaches its glide only if that happens above the ground. A path angle that swings through the
band on a phugoid just before touchdown is therefore not a glide.
"""

from dataclasses import asdict, dataclass, field, fields
from typing import Optional

__all__ = [
    'DropOutputs',
    'GLIDE_BAND_DEG',
    'GLIDE_OUTPUTS',
    'LINE_OUTPUTS',
    'REEFED_OUTPUTS',
    'OUTPUT_NAMES',
    'OUTPUT_SPECS',
    'OUTPUTS_BY_NAME',
    'OutputSpec',
    'parse_output_names',
]

#: Half-width of the band around the steady glide angle that counts as gliding, deg.
GLIDE_BAND_DEG = 1.0


@dataclass(frozen=True)
class OutputSpec:
    """Name, unit and definition of one drop output."""

    name: str
    unit: str
    definition: str
    #: True where a drop can leave it undefined (it lands first).
    optional: bool

    @property
    def unit_label(self) -> str:
        """The unit for a description: ``N``, or ``dimensionless`` for unit ``1``."""
        return 'dimensionless' if self.unit == '1' else self.unit


def _output(unit: str, definition: str):
    return field(metadata={'unit': unit, 'definition': definition})


@dataclass(frozen=True)
class DropOutputs:
    """The outputs of one drop; ``None`` where the drop lands before the output is defined.

    The window is ``[0, t_end]``, t = 0 at line stretch, ``t_end = min(t_f2 + glide,
    touchdown)``. Definitions in docs/outputs.md.
    """

    peak_force_n: float = _output('N', 'largest opening force F_k (paper Eq. 2) in the window')
    peak_time_s: float = _output('s', 'time of peak_force_n after line stretch')
    peak_load_factor: float = _output('1', 'peak_force_n / (m_w g)')
    peak_riser_force_n: float = _output(
        'N', 'largest riser force m_w |D + L| / M in the window (the riser_force topic)'
    )
    altitude_loss_opening_m: Optional[float] = _output(
        'm', 'h_k - h(t_f2): altitude lost from line stretch to full open'
    )
    altitude_loss_to_glide_m: Optional[float] = _output(
        'm', 'h_k - h(time_to_glide_s): altitude lost from line stretch to the steady glide'
    )
    time_to_glide_s: Optional[float] = _output(
        's',
        'first t >= t_f2 from which the path angle stays within 1 deg of atan((CA)_D,s / '
        '(CA)_L,s) up to t_f2 + glide; null if that is not above the ground',
    )
    opening_shock_factor: float = _output(
        '1', 'peak_force_n / (q_k (CA)_D,2): the X1 of the classic hand method'
    )
    dynamic_pressure_at_line_stretch_pa: float = _output(
        'Pa', 'q_k = rho(h_k) v_k^2 / 2 at line stretch'
    )
    peak_line_force_n: float = _output(
        'N',
        'largest line force at the load F_k + T in the window, T the snatch tension; '
        'peak_force_n without a snatch',
    )
    snatch_force_n: Optional[float] = _output(
        'N', 'largest line tension T of the snatch at line stretch; null without a snatch'
    )
    snatch_time_s: Optional[float] = _output(
        's', 'time of snatch_force_n after line stretch; null without a snatch'
    )
    snatch_duration_s: Optional[float] = _output(
        's', 'time t_s at which the lines go slack after the snatch; null without a snatch'
    )
    reefed_peak_force_n: Optional[float] = _output(
        'N',
        'largest opening force F_k of the initial inflation and the reefed stage; '
        'null without a reefed stage',
    )
    reefed_peak_time_s: Optional[float] = _output(
        's', 'time of reefed_peak_force_n after line stretch; null without a reefed stage'
    )
    disreef_peak_force_n: Optional[float] = _output(
        'N',
        'largest opening force F_k of the disreef inflation and the filling; null without a '
        'reefed stage or for a drop that lands before disreef',
    )
    disreef_peak_time_s: Optional[float] = _output(
        's', 'time of disreef_peak_force_n after line stretch; null where that is null'
    )

    def as_dict(self) -> dict[str, Optional[float]]:
        """``{name: value}`` in the list's order; ``None`` where undefined."""
        return asdict(self)

    def value(self, name: str) -> Optional[float]:
        """The output called ``name`` (one of :data:`OUTPUT_NAMES`)."""
        return getattr(self, OUTPUTS_BY_NAME[name].name)


#: Every drop output, in order: derived from the fields of :class:`DropOutputs`.
OUTPUT_SPECS: tuple[OutputSpec, ...] = tuple(
    OutputSpec(
        f.name,
        f.metadata['unit'],
        f.metadata['definition'],
        f.type == Optional[float],
    )
    for f in fields(DropOutputs)
)
OUTPUTS_BY_NAME: dict[str, OutputSpec] = {spec.name: spec for spec in OUTPUT_SPECS}
OUTPUT_NAMES: tuple[str, ...] = tuple(OUTPUTS_BY_NAME)
#: The outputs of the glide criterion (docs/outputs.md).
GLIDE_OUTPUTS: tuple[str, ...] = ('altitude_loss_to_glide_m', 'time_to_glide_s')
#: The outputs of the snatch at line stretch (docs/outputs.md).
LINE_OUTPUTS: tuple[str, ...] = (
    'peak_line_force_n',
    'snatch_force_n',
    'snatch_time_s',
    'snatch_duration_s',
)
#: The outputs of the reefed stage (docs/outputs.md).
REEFED_OUTPUTS: tuple[str, ...] = (
    'reefed_peak_force_n',
    'reefed_peak_time_s',
    'disreef_peak_force_n',
    'disreef_peak_time_s',
)


def parse_output_names(text: str) -> tuple[str, ...]:
    """``NAME[,NAME...]`` as output names, in the given order; ValueError names a bad one."""
    names = tuple(part.strip() for part in text.split(','))
    if not names or any(not name for name in names):
        raise ValueError(f'{text!r}: expected output names separated by commas')
    for name in names:
        if name not in OUTPUTS_BY_NAME:
            raise ValueError(f'unknown output {name!r}; known: {", ".join(OUTPUT_NAMES)}')
    if len(set(names)) != len(names):
        raise ValueError(f'{text!r}: an output is named twice')
    return names
