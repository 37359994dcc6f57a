"""One guided drop solved accurately: :func:`.guided.guided_slopes` by scipy's solve_ivp.

The flight is cut into smooth pieces, each its own initial value problem: the stages of the
inflation law (kinks at t_f1 and t_f2; with a reefed stage at t_r1 and t_d too, t_d and t_f2
from the airspeed at disreef, :func:`.dynamics.disreef_constants`), every change of the
brake schedule after full opening, and every altitude row of a wind profile (where the
shear jumps; found as an event and restarted from). Each piece is integrated by
Dormand-Prince 8(5,3) at rtol 1e-10 with dense output, and touchdown at
``ground_altitude_m`` is a terminal event.
"""

from dataclasses import dataclass
import math
from typing import Callable, Optional

import numpy as np
from scipy.integrate import solve_ivp

from . import compiled
from .dynamics import (
    deployed_on_ground,
    disreef_constants,
    disreef_pending,
    DropConstants,
    FULLY_OPEN,
    INITIAL_INFLATION,
    Stage,
    stage_end_s,
)
from .guided import (
    BrakeSchedule,
    guided_force,
    guided_slopes,
    GuidedInputs,
    GuidedSample,
    initial_state,
    STATE_SIZE,
    wind_layer,
)
from .parameters import DEFAULT_GLIDE_DURATION_S, OpeningInputs
from .solver import SolverError

_RTOL = 1e-10
#: v (m/s), theta, psi (rad), h, E, N (m), phi (rad), s (m).
_ATOL = np.array([1e-9, 1e-12, 1e-12, 1e-8, 1e-8, 1e-8, 1e-12, 1e-8])


@dataclass(frozen=True)
class GuidedPiece:
    """One smooth piece: its stage, span, brakes and dense output (``None``: zero length)."""

    stage: int
    t_start_s: float
    t_end_s: float
    brakes: tuple
    dense: Optional[Callable]
    y_start: tuple


@dataclass(frozen=True)
class GuidedFlight:
    """A solved guided drop: dense state at any time, how it ended."""

    inputs: OpeningInputs
    guided: GuidedInputs
    pieces: tuple
    landed: bool
    #: The constants as flown (a reefed drop's t_d and t_f2 from disreef on; the laws of the
    #: stages before disreef do not read them). None: those of the inputs.
    constants: Optional[DropConstants] = None

    @property
    def end_s(self) -> float:
        """End of the drop (touchdown or the end of the glide), s."""
        return self.pieces[-1].t_end_s

    def _piece(self, t_s: float) -> GuidedPiece:
        for piece in self.pieces:
            if t_s <= piece.t_end_s:
                return piece
        return self.pieces[-1]

    def state(self, t_s: float) -> np.ndarray:
        """State ``(v, theta, psi, h, E, N, phi, s)`` at ``t_s`` (a kink: the earlier piece)."""
        piece = self._piece(t_s)
        if piece.dense is None:
            return np.array(piece.y_start)
        return piece.dense(min(max(t_s, piece.t_start_s), piece.t_end_s))

    def sample(self, t_s: float) -> GuidedSample:
        """The state at ``t_s`` with its acceleration, opening force and brakes in effect."""
        piece = self._piece(t_s)
        y = tuple(float(x) for x in self.state(t_s))
        accel, force = self.force(t_s)
        return GuidedSample.from_state(
            t_s, y, accel, force, piece.stage, self.landed and t_s >= self.end_s, piece.brakes
        )

    def force(self, t_s: float) -> tuple[float, float]:
        """Path acceleration and opening force at ``t_s``: ``(dv/dt, F_k)``."""
        piece = self._piece(t_s)
        c = DropConstants.from_inputs(self.inputs) if self.constants is None else self.constants
        y = tuple(float(x) for x in self.state(t_s))
        g = self.guided.constants(self.inputs)
        return guided_force(piece.stage, t_s, y, c, g, *piece.brakes)

    def slopes(self, t_s: float) -> tuple:
        """The state's rate at ``t_s``: ``d(v, theta, psi, h, E, N, phi, s)/dt``.

        The right-hand side of :func:`.guided.guided_slopes` at :meth:`state`, in the wind
        layer the state flies into (:func:`.guided.wind_layer`; a kink: the earlier piece).
        """
        piece = self._piece(t_s)
        c = DropConstants.from_inputs(self.inputs)
        y = tuple(float(x) for x in self.state(t_s))
        g = self.guided.constants(self.inputs)
        layer = wind_layer(y[3], -y[0] * math.sin(y[1]), g)
        return tuple(guided_slopes(piece.stage, layer, t_s, y, c, g, *piece.brakes))


def solve_guided(
    inputs: OpeningInputs,
    guided: Optional[GuidedInputs] = None,
    brakes: Optional[BrakeSchedule] = None,
    glide_duration_s: float = DEFAULT_GLIDE_DURATION_S,
    engine: Optional[compiled.Engine] = None,
) -> GuidedFlight:
    """Solve one guided drop from line stretch to touchdown or ``t_f2 + glide_duration_s``.

    The right-hand side is ``engine``'s :func:`.guided.guided_slopes`: the compiled one by
    default, :func:`.compiled.plain_python` for the definition as written.

    Raises
    ------
    SolverError
        If solve_ivp does not succeed on a piece.
    """
    if not (math.isfinite(glide_duration_s) and glide_duration_s >= 0.0):
        raise ValueError(f'glide_duration_s = {glide_duration_s} must be finite and >= 0')
    guided = guided or GuidedInputs()
    brakes = brakes or BrakeSchedule()
    engine = compiled.engine() if engine is None else engine
    c = DropConstants.from_inputs(inputs)
    g = guided.constants(inputs)
    y = np.array(initial_state(inputs, guided))
    ground = c.ground_altitude_m
    if deployed_on_ground(y[3], math.sin(y[1]), c):
        piece = GuidedPiece(INITIAL_INFLATION, 0.0, 0.0, (0.0, 0.0), None, tuple(y))
        return GuidedFlight(inputs, guided, (piece,), True)
    rows = list(zip(brakes.time_s, brakes.left, brakes.right, strict=True))

    def command(t_s):
        held = (0.0, 0.0)
        for t_row, left, right in rows:
            if t_row <= t_s:
                held = (left, right)
        return held

    altitudes = g.profile_altitudes_m if len(g.profile_altitudes_m) > 1 else ()
    pieces = []

    def spans():
        """The pieces' stages and spans, each made when the flight reaches its start."""
        nonlocal c
        t = 0.0
        for stage in (s for s in Stage if s != FULLY_OPEN):
            if disreef_pending(c, t):  # at t_r1: the times from the airspeed there
                c = disreef_constants(c, float(y[0]))
            t_end = stage_end_s(stage, c, 0.0)
            if t_end > t:
                yield int(stage), t, t_end
                t = t_end
        end = c.t_f2_s + glide_duration_s
        cuts = [t for t in brakes.time_s if c.t_f2_s < t < end]
        edges = [c.t_f2_s, *cuts, end]
        yield from ((FULLY_OPEN, a, b) for a, b in zip(edges[:-1], edges[1:], strict=True))

    for stage, t0, t1 in spans():
        skip = -1  # the profile row the previous piece ended on
        brakes_now = command(t0) if stage == FULLY_OPEN else (0.0, 0.0)
        while t0 < t1:
            events = [_crossing(ground, terminal=True, direction=-1)]
            rows_watched = [k for k in range(len(altitudes)) if k != skip]
            events += [_crossing(altitudes[k], terminal=True) for k in rows_watched]
            layer = wind_layer(y[3], -y[0] * math.sin(y[1]), g)
            solution = solve_ivp(
                _rhs(engine, stage, layer, c, g, brakes_now),
                (t0, t1),
                y,
                method='DOP853',
                rtol=_RTOL,
                atol=_ATOL,
                dense_output=True,
                events=events,
            )
            if not solution.success:
                raise SolverError(f'integration failed at t = {t0:.6f} s: {solution.message}')
            t_end = float(solution.t[-1])
            y = solution.y[:, -1].copy()
            pieces.append(GuidedPiece(stage, t0, t_end, brakes_now, solution.sol, tuple(y)))
            if solution.status == 1:
                if len(solution.t_events[0]):
                    return GuidedFlight(inputs, guided, tuple(pieces), True, c)
                fired = next(i for i in range(1, len(events)) if len(solution.t_events[i]))
                skip = rows_watched[fired - 1]
                y[3] = altitudes[skip]
            t0 = t_end
    return GuidedFlight(inputs, guided, tuple(pieces), False, c)


def _rhs(engine, stage, layer, c, g, brakes):
    slopes = engine.guided_slopes

    def rhs(t_s, y):
        return slopes(stage, layer, t_s, tuple(y.tolist()), c, g, *brakes)

    return rhs


def _crossing(level_m, terminal, direction=0):
    def event(t_s, y):
        return y[3] - level_m

    event.terminal = terminal
    event.direction = direction
    return event


__all__ = ['GuidedFlight', 'GuidedPiece', 'solve_guided', 'STATE_SIZE']
