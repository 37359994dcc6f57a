"""One guided drop solved accurately: :func:`.guided.guided_slopes` by adaptive Dormand-Prince.

The flight is cut into smooth pieces, each its own initial value problem: the stages of the
inflation law (kinks at t_f1 and t_f2; with a reefed stage at t_r1 and t_d too, t_d and t_f2
from the airspeed at disreef, :func:`.dynamics.disreef_constants`), every change of the
brake schedule after full opening, and every altitude row of a wind profile (where the
shear jumps; found as an event and restarted from). Each piece is integrated by
Dormand-Prince 5(4) at rtol 1e-10 with its dense output, the opening solver's integrator
(:func:`.kernels.integrate_stage`) compiled on the guided equations
(``integrate_guided``, :data:`.kernels.REBOUND`); touchdown at ``ground_altitude_m`` and
the profile's rows end a piece at the root of h on the dense output.
"""

from dataclasses import dataclass, field
import math
from typing import Callable, Optional

import numpy as np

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
_MAX_STEPS = 2_000_000


@dataclass(frozen=True)
class DenseOutput:
    """A piece's dense output: its Dormand-Prince steps, evaluated by ``engine``."""

    step_start_s: np.ndarray = field(repr=False)
    step_s: np.ndarray = field(repr=False)
    step_state: np.ndarray = field(repr=False)
    step_dense: np.ndarray = field(repr=False)
    t_start_s: float
    t_end_s: float
    engine: compiled.Engine = field(repr=False, compare=False)

    def __call__(self, t_s) -> np.ndarray:
        """The state at ``t_s`` (float: shape (8,); array: (8, M)), clipped to the piece."""
        times = np.atleast_1d(np.asarray(t_s, dtype=float))
        out = np.empty((STATE_SIZE, len(times)))
        self.engine.segment_states(
            self.step_start_s, self.step_s, self.step_state, self.step_dense,
            self.t_start_s, self.t_end_s, times, out,
        )  # fmt: skip
        return out[:, 0] if np.ndim(t_s) == 0 else out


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

    The integrator and the right-hand side are ``engine``'s (``integrate_guided`` on
    :func:`.guided.guided_slopes`): the compiled ones by default,
    :func:`.compiled.plain_python` for the definitions as written.

    Raises
    ------
    SolverError
        If the integrator fails on a piece (too many steps, or a step too small).
    """
    if not (math.isfinite(glide_duration_s) and glide_duration_s >= 0.0):
        raise ValueError(f'glide_duration_s = {glide_duration_s} must be finite and >= 0')
    guided = guided or GuidedInputs()
    brakes = brakes or BrakeSchedule()
    engine = compiled.engine() if engine is None else engine
    c = DropConstants.from_inputs(inputs)
    g = guided.constants(inputs)
    y = np.array(initial_state(inputs, guided))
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
        brakes_now = command(t0) if stage == FULLY_OPEN else (0.0, 0.0)
        while t0 < t1:
            layer = wind_layer(y[3], -y[0] * math.sin(y[1]), g)
            n, t_old, h, y_old, q, t_final, y_final, event = engine.integrate_guided(
                int(stage), t0, t1, y, (layer, c, g, *brakes_now), _RTOL, _ATOL, _MAX_STEPS
            )
            if n < 0:
                reason = 'too many steps' if n == -1 else 'step size too small'
                raise SolverError(f'integration failed at t = {t0:.6f} s: {reason}')
            t_end = float(t_final)
            dense = DenseOutput(t_old[:n], h[:n], y_old[:n], q[:n], t0, t_end, engine)
            y = y_final.copy()
            pieces.append(GuidedPiece(stage, t0, t_end, brakes_now, dense, tuple(y)))
            if event == 0:
                return GuidedFlight(inputs, guided, tuple(pieces), True, c)
            if event > 0:  # on a row of the wind profile: the next layer's law from here
                y[3] = g.profile_altitudes_m[event - 1]
            t0 = t_end
    return GuidedFlight(inputs, guided, tuple(pieces), False, c)


__all__ = ['GuidedFlight', 'GuidedPiece', 'solve_guided', 'STATE_SIZE']
