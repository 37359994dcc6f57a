"""The steering figure of docs/steering.md: ``python -m parafoil_sim.offline.steering_plots DIR``.

``steering_open_loop_turn.png``: the plan view (east, north) of one open-loop brake schedule
flown by the guided solver to touchdown, in still air and in a wind profile, with the
deploy and landing points; beside it the heading, bank and brakes against time.
"""

from pathlib import Path
import sys
from typing import Optional, Sequence

import numpy as np

from ..figures import figure_directory, plt, save_figure
from ..model.guided import BrakeSchedule, GuidedInputs, WindProfile
from ..model.guided_solver import GuidedFlight, solve_guided
from ..model.parameters import OpeningInputs

#: The schedule of the figure: half right, straight, left, symmetric pull, released.
SCHEDULE = BrakeSchedule(
    (0.0, 20.0, 55.0, 70.0, 95.0),
    (0.0, 0.0, 0.8, 0.5, 0.0),
    (0.5, 0.0, 0.2, 0.5, 0.0),
)
PROFILE = WindProfile((0.0, 200.0, 600.0), (2.0, 5.0, 8.0), (0.0, -1.0, -3.0))


def plan_view(ax, flight: GuidedFlight, label: str, samples: int = 600) -> None:
    """Draw a flight's ground track on ``ax`` (east, north, m), deploy and landing marked."""
    times = np.linspace(0.0, flight.end_s, samples)
    states = np.array([flight.state(t) for t in times])
    draw_track(ax, states[:, 4], states[:, 5], flight.landed, flight.end_s, label)


def draw_track(ax, east_m, north_m, landed: bool, end_s: float, label: str) -> None:
    """Draw a ground track (east, north, m) on ``ax``, the deploy point and landing marked."""
    (line,) = ax.plot(east_m, north_m, label=label)
    ax.plot(0.0, 0.0, 'k^')
    if landed:
        ax.plot(east_m[-1], north_m[-1], 'o', color=line.get_color())
        ax.annotate(
            f'landed {end_s:.0f} s',
            (east_m[-1], north_m[-1]),
            textcoords='offset points',
            xytext=(6, -12),
            fontsize=8,
        )


def plot_open_loop_turn(path: Path, inputs: Optional[OpeningInputs] = None) -> Path:
    """The figure of docs/steering.md."""
    inputs = inputs or OpeningInputs(deploy_altitude_m=600.0)
    calm = solve_guided(inputs, GuidedInputs(), SCHEDULE, 600.0)
    windy = solve_guided(inputs, GuidedInputs(wind_profile=PROFILE), SCHEDULE, 600.0)
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 5), gridspec_kw={'width_ratios': [1.2, 1]})
    plan_view(ax, calm, 'still air')
    plan_view(ax, windy, 'wind profile (2 to 8 m/s east, backing with height)')
    ax.set_xlabel('east of the deploy point (m)')
    ax.set_ylabel('north (m)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.grid(True, alpha=0.3)
    ax.legend(loc='best', fontsize=8)
    ax.set_title('plan view: an open-loop brake schedule to touchdown')
    times = np.linspace(0.0, calm.end_s, 800)
    states = np.array([calm.state(t) for t in times])
    bx.plot(times, np.degrees(np.unwrap(states[:, 2])), label='heading (deg)')
    bx.plot(times, np.degrees(states[:, 6]) * 5.0, label='bank x 5 (deg)')
    edges = [*SCHEDULE.time_s, calm.end_s]
    for k, (a, b) in enumerate(zip(edges[:-1], edges[1:], strict=True)):
        bx.hlines(
            SCHEDULE.left[k] * 100.0, a, b, colors='C2', label='left brake (%)' if k == 0 else None
        )
        bx.hlines(SCHEDULE.right[k] * 100.0, a, b, colors='C3', linestyles='--',
                  label='right brake (%)' if k == 0 else None)  # fmt: skip
    bx.axvline(inputs.t_f2_s, color='k', lw=0.5)
    bx.set_xlabel('time since line stretch (s); brakes act from full open (t_f2)')
    bx.grid(True, alpha=0.3)
    bx.legend(loc='best', fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Write the figure into the directory given (default docs/img)."""
    out = figure_directory(sys.argv[1:] if argv is None else argv)
    print(plot_open_loop_turn(out / 'steering_open_loop_turn.png'))
    return 0


if __name__ == '__main__':
    sys.exit(main())
