"""The figure of a landing-dispersion study: both clouds in plan view, the target, the CEPs."""

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..figures import save_figure  # noqa: E402
from .statistics import LandingStatistics  # noqa: E402

#: Colour of each flight mode.
COLOURS = {'guided': 'C0', 'unguided': 'C3'}
#: Written on a panel with no landing to show (no drop landed within glide_duration_s).
NO_LANDING_NOTE = 'no drop landed within glide_duration_s'


def landings_figure(
    points: dict[str, tuple[np.ndarray, np.ndarray]],
    statistics: dict[str, LandingStatistics],
    path: Path,
    title: str,
) -> Path:
    """Plan view (east, north of the target, m) of each mode's landings, MPI and CEP circles.

    Left, every mode to scale; right, the first mode (the guided one) alone, zoomed to its
    landings, whose cloud is too small to see beside the unguided one. Solid circle: CEP50
    about the mean point of impact (x); dashed: CEP90. ``points`` holds the modes with a
    landing; with none, both panels show the target and say that no drop landed.
    """
    fig, axes = plt.subplots(1, 2, figsize=(13.0, 6.4))
    modes = list(points)
    for ax, shown in zip(axes, (modes, modes[:1]), strict=True):
        for mode in shown:
            _draw_mode(ax, mode, points[mode], statistics[mode])
        ax.plot([0.0], [0.0], '+', color='k', ms=16, mew=2, label='target')
        ax.set_aspect('equal', adjustable='datalim')
        ax.set_xlabel('east of the target (m)')
        ax.set_ylabel('north of the target (m)')
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc='upper left', framealpha=0.8)
        if not shown:
            ax.text(0.5, 0.5, NO_LANDING_NOTE, ha='center', va='center', transform=ax.transAxes)
    axes[0].set_title('all landings', fontsize=9)
    axes[1].set_title(f'{modes[0]} landings, zoomed' if modes else 'no landings', fontsize=9)
    fig.suptitle(title, fontsize=10)
    return save_figure(fig, path)


def _draw_mode(ax, mode: str, en: tuple[np.ndarray, np.ndarray], stats: LandingStatistics):
    colour = COLOURS[mode]
    angle = np.linspace(0.0, 2.0 * np.pi, 361)
    ax.plot(*en, '.', color=colour, alpha=0.55, ms=4, label=f'{mode} landings')
    cx, cy = stats.mean_east_m, stats.mean_north_m
    ax.plot([cx], [cy], 'x', color=colour, ms=9, mew=2)
    for radius, style, name in ((stats.cep50_m, '-', 'CEP50'), (stats.cep90_m, '--', 'CEP90')):
        ax.plot(
            cx + radius * np.cos(angle),
            cy + radius * np.sin(angle),
            style,
            color=colour,
            lw=1.2,
            label=f'{mode} {name} {radius:.0f} m',
        )
