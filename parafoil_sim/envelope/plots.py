"""The figure of the deploy envelope: a contour map of the lowest deploy altitude.

One panel per load mass: deploy speed across, path angle up, filled contours of the lowest
deploy altitude (margin included), every cell's value written on it and the cells with no
altitude crossed out. A grid with a single speed or angle is drawn as a curve instead.
matplotlib draws by Agg without pyplot, so the command runs headless.
"""

from pathlib import Path

import numpy as np

from .search import Envelope


def envelope_figure(envelope: Envelope, path: Path) -> None:
    """Write the contour map(s) of ``envelope`` to ``path`` (PNG)."""
    from matplotlib.figure import Figure

    masses = envelope.masses_kg
    fig = Figure(figsize=(6.4 * len(masses), 5.0), dpi=110, layout='constrained')
    axes = np.atleast_1d(fig.subplots(1, len(masses), squeeze=False)[0])
    speeds = np.array(envelope.speeds_mps)
    angles = np.array(envelope.angles_deg)
    finite = [c.min_altitude_m for c in envelope.cells if c.min_altitude_m is not None]
    levels = _levels(finite)
    for ax, mass in zip(axes, masses, strict=True):
        grid = envelope.altitude_grid(mass)
        title = f'load {mass:g} kg'
        if len(speeds) >= 2 and len(angles) >= 2 and np.isfinite(grid).sum() >= 4:
            filled = ax.contourf(speeds, angles, np.ma.masked_invalid(grid), levels=levels)
            ax.contour(speeds, angles, np.ma.masked_invalid(grid), levels=levels, colors='k',
                       linewidths=0.4)  # fmt: skip
            fig.colorbar(filled, ax=ax, label='lowest deploy altitude (m)')
            for i, angle in enumerate(angles):
                for j, speed in enumerate(speeds):
                    text = 'x' if np.isnan(grid[i, j]) else f'{grid[i, j]:.1f}'
                    ax.plot(speed, angle, 'k.', markersize=3)
                    ax.annotate(text, (speed, angle), xytext=(2, 2), textcoords='offset points',
                                fontsize=7)  # fmt: skip
            ax.set_xlabel('deploy speed (m/s)')
            ax.set_ylabel('deploy path angle below horizon (deg)')
        elif len(speeds) >= len(angles):
            for i, angle in enumerate(angles):
                ax.plot(speeds, grid[i], 'o-', label=f'{angle:g} deg')
            ax.set_xlabel('deploy speed (m/s)')
            ax.set_ylabel('lowest deploy altitude (m)')
            ax.legend(title='path angle')
        else:
            for j, speed in enumerate(speeds):
                ax.plot(angles, grid[:, j], 'o-', label=f'{speed:g} m/s')
            ax.set_xlabel('deploy path angle below horizon (deg)')
            ax.set_ylabel('lowest deploy altitude (m)')
            ax.legend(title='deploy speed')
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
    fig.suptitle(
        'lowest deploy altitude: fully open and within 1 deg of the steady glide\n'
        f'before touchdown (margin {envelope.margin_m:g} m included; x: none)',
        fontsize=9,
    )
    path = Path(path)
    tmp = path.with_name(path.stem + '.tmp' + path.suffix)
    try:
        fig.savefig(tmp)
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)


def _levels(values):
    """Round contour levels over the altitudes of every panel (one colour scale)."""
    from matplotlib.ticker import MaxNLocator

    if not values:
        return 10
    low, high = min(values), max(values)
    if high - low < 1e-9:
        return np.array([low - 1.0, high + 1.0])
    return MaxNLocator(12).tick_values(low, high)
