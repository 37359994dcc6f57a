"""The figure of a design-load study: histogram and distribution of an output (the peak force)."""

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..figures import save_figure  # noqa: E402


def loads_figure(result, path: Path, output: str = 'peak_force_n') -> Path:
    """Histogram (left) and exceedance curve (right) with percentiles, 95/95 and limit marked.

    The peak force in kN; any other output in its own unit, over the drops that have a value;
    when none has (a snatch output of drops without a snatch), the figure says so.
    """
    from ..model.outputs import OUTPUTS_BY_NAME

    stats = result.outputs[output]
    spec = OUTPUTS_BY_NAME[output]
    if output == 'peak_force_n':
        scale, unit, what = 1000.0, 'kN', 'maximum opening force'
    else:
        scale, unit, what = 1.0, spec.unit_label, output
    values = stats.defined / scale
    if not len(values):
        return _no_value_figure(result, path, output, spec.definition)
    fig, (hist, cdf) = plt.subplots(1, 2, figsize=(13, 4.8))
    hist.hist(
        values,
        bins=min(200, max(20, int(np.sqrt(len(values))))),
        color='C0',
        alpha=0.8,
        density=True,
    )
    hist.set_xlabel(f'{what} ({unit})')
    hist.set_ylabel(f'probability density (1/{unit})')
    ordered = np.sort(values)
    n = len(ordered)
    exceed = 1.0 - np.arange(1, n + 1) / (n + 1)
    # The curve needs every point only in the tail; elsewhere 4000 of them draw it as well.
    shown = np.unique(
        np.r_[np.linspace(0, n - 1, 4000).astype(int), np.arange(max(n - 4000, 0), n)]
    )
    cdf.semilogy(ordered[shown], exceed[shown], color='C0', lw=1.5, label='empirical')
    cdf.set_xlabel(f'{what} ({unit})')
    cdf.set_ylabel('probability of exceeding')
    cdf.set_ylim(max(0.3 / n, 1e-7), 1.0)
    marks = [(f'P{key}', iv.value / scale, iv, 'C1') for key, iv in stats.percentiles.items()]
    for ax in (hist, cdf):
        for _label, value, iv, color in marks:
            ax.axvline(value, color=color, ls='--', lw=0.9)
            ax.axvspan(iv.ci95_low / scale, iv.ci95_high / scale, color=color, alpha=0.12)
        if stats.tolerance_bound_95_95 is not None:
            ax.axvline(stats.tolerance_bound_95_95 / scale, color='C2', lw=1.4)
        if stats.limit is not None:
            ax.axvline(stats.limit / scale, color='C3', lw=1.8)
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
    if stats.tolerance_bound_95_95 is not None:
        bound = stats.tolerance_bound_95_95 / scale
        cdf.plot([], [], color='C2', label=f'95/95 bound {bound:.2f} {unit}')
    if stats.limit is not None and stats.exceedance_probability is not None:
        p = stats.exceedance_probability
        cdf.plot(
            [],
            [],
            color='C3',
            lw=1.8,
            label=f'limit {stats.limit / scale:g} {unit}: P = {p.value:.2g} '
            f'[{p.ci95_low:.2g}, {p.ci95_high:.2g}]',
        )
    cdf.legend(fontsize=8, loc='lower left')
    missing = f' ({stats.undefined} without a value not shown)' if stats.undefined else ''
    fig.suptitle(f'{what}, N = {n} drops{missing}, seed {result.seed}: ' + ', '.join(result.names))
    fig.tight_layout()
    return save_figure(fig, path)


def _no_value_figure(result, path: Path, output: str, definition: str) -> Path:
    """The figure of an output no drop of the study has: what it is and why it is empty."""
    n = result.outputs[output].undefined
    fig, ax = plt.subplots(figsize=(13, 4.8))
    ax.axis('off')
    ax.text(
        0.5,
        0.5,
        f'{output}: none of the {n} drops has a value\n({definition})',
        ha='center',
        va='center',
        wrap=True,
    )
    fig.suptitle(f'{output}, N = {n} drops, seed {result.seed}: ' + ', '.join(result.names))
    return save_figure(fig, path)
