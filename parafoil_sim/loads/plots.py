"""The figure of a design-load study: histogram and distribution of the peak force."""

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..figures import save_figure  # noqa: E402


def loads_figure(result, path: Path) -> Path:
    """Histogram (left) and exceedance curve (right) with percentiles, 95/95 and limit marked."""
    force_kn = result.peak_force_n / 1000.0
    fig, (hist, cdf) = plt.subplots(1, 2, figsize=(13, 4.8))
    hist.hist(
        force_kn,
        bins=min(200, max(20, int(np.sqrt(len(force_kn))))),
        color='C0',
        alpha=0.8,
        density=True,
    )
    hist.set_xlabel('maximum opening force (kN)')
    hist.set_ylabel('probability density (1/kN)')
    ordered = np.sort(force_kn)
    n = len(ordered)
    exceed = 1.0 - np.arange(1, n + 1) / (n + 1)
    # The curve needs every point only in the tail; elsewhere 4000 of them draw it as well.
    shown = np.unique(
        np.r_[np.linspace(0, n - 1, 4000).astype(int), np.arange(max(n - 4000, 0), n)]
    )
    cdf.semilogy(ordered[shown], exceed[shown], color='C0', lw=1.5, label='empirical')
    cdf.set_xlabel('maximum opening force (kN)')
    cdf.set_ylabel('probability of exceeding')
    cdf.set_ylim(max(0.3 / n, 1e-7), 1.0)
    marks = [(f'P{key}', iv.value / 1000.0, iv, 'C1') for key, iv in result.percentiles.items()]
    for ax in (hist, cdf):
        for _label, value, iv, color in marks:
            ax.axvline(value, color=color, ls='--', lw=0.9)
            ax.axvspan(iv.ci95_low / 1000.0, iv.ci95_high / 1000.0, color=color, alpha=0.12)
        ax.axvline(result.tolerance_bound_95_95_n / 1000.0, color='C2', lw=1.4)
        if result.limit_load_n is not None:
            ax.axvline(result.limit_load_n / 1000.0, color='C3', lw=1.8)
        ax.grid(alpha=0.3)
    for label, value, _, color in marks:
        hist.text(
            value,
            0.98,
            f' {label}',
            transform=hist.get_xaxis_transform(),
            rotation=90,
            va='top',
            ha='right',
            fontsize=8,
            color=color,
        )
    cdf.plot([], [], color='C1', ls='--', label='percentiles 50/90/99/99.9 (95% CI shaded)')
    cdf.plot(
        [], [], color='C2', label=f'95/95 bound {result.tolerance_bound_95_95_n / 1000:.2f} kN'
    )
    if result.limit_load_n is not None:
        p = result.exceedance_probability
        cdf.plot(
            [],
            [],
            color='C3',
            lw=1.8,
            label=f'limit {result.limit_load_n / 1000:g} kN: P = {p.value:.2g} '
            f'[{p.ci95_low:.2g}, {p.ci95_high:.2g}]',
        )
    cdf.legend(fontsize=8, loc='lower left')
    fig.suptitle(
        f'maximum opening force, N = {n} drops, seed {result.seed}: ' + ', '.join(result.names)
    )
    fig.tight_layout()
    return save_figure(fig, path)
