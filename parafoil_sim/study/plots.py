"""Figures of the study: indices with their intervals (Fig. 11), indices against N (Fig. 10).

matplotlib is imported lazily and drawn by Agg without pyplot, so the study runs headless.
"""

from pathlib import Path
from typing import Optional, Sequence

import numpy as np

from .estimators import SobolIndices


def _figure(**kwargs):
    """A matplotlib Figure drawn by Agg, without pyplot (which costs 0.3 s to import)."""
    from matplotlib.figure import Figure

    return Figure(**kwargs)


def indices_bar_chart(
    result: SobolIndices, path: Path, title: Optional[str] = None, labels: Sequence = ()
) -> None:
    """Bar chart of S1 and ST with their confidence intervals, written to ``path`` (PNG)."""
    names = list(labels) or list(result.names)
    x = np.arange(len(names))
    width = 0.38
    fig = _figure(figsize=(7.0, 4.0), dpi=120)
    ax = fig.subplots()
    ax.bar(x - width / 2, result.S1, width, yerr=result.S1_conf, capsize=4, label='first order S1')
    ax.bar(x + width / 2, result.ST, width, yerr=result.ST_conf, capsize=4, label='total ST')
    ax.set_xticks(x, names, rotation=15)
    ax.set_ylabel('Sobol index')
    ax.axhline(0.0, color='black', linewidth=0.6)
    ax.grid(axis='y', alpha=0.3)
    ax.legend()
    ax.set_title(
        title
        or (
            f'{result.method}: N = {result.samples}, {result.evaluations} evaluations, '
            f'{100 * result.conf_level:g} % intervals'
        ),
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path)


def convergence_chart(results: Sequence[SobolIndices], path: Path) -> None:
    """S1 and ST of every input against the number of base samples N (log axis), PNG."""
    n = np.array([r.samples for r in results])
    fig = _figure(figsize=(10.0, 4.0), dpi=120)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, key in zip(axes, ('S1', 'ST'), strict=True):
        values = np.array([getattr(r, key) for r in results])
        conf = np.array([getattr(r, key + '_conf') for r in results])
        for j, name in enumerate(results[0].names):
            line = ax.plot(n, values[:, j], marker='o', markersize=3, label=name)[0]
            ax.fill_between(
                n,
                values[:, j] - conf[:, j],
                values[:, j] + conf[:, j],
                color=line.get_color(),
                alpha=0.15,
            )
        ax.set_xscale('log')
        ax.set_xlabel('base samples N')
        ax.set_title(f'{"first order S1" if key == "S1" else "total ST"} ({results[0].method})')
        ax.grid(alpha=0.3)
    # The intervals at the smallest N can be wide; keep the indices themselves in view.
    every = np.array([[getattr(r, key) for r in results] for key in ('S1', 'ST')])
    axes[0].set_ylim(max(-0.5, float(every.min()) - 0.1), min(1.5, float(every.max()) + 0.1))
    axes[0].set_ylabel('Sobol index (bands: confidence intervals)')
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
