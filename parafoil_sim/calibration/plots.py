"""The figure of a calibration: the measurement, the fitted and the uncalibrated model."""

from pathlib import Path
from typing import Optional

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..figures import save_figure  # noqa: E402
from ..model.solver import simulate_drop  # noqa: E402
from .fit import FitResult  # noqa: E402
from .trace import Trace  # noqa: E402


def plot_fit(result: FitResult, path: Path, trace: Optional[Trace] = None) -> Path:
    """Write a PNG of the opening force: measured (trace or peak), fitted, uncalibrated."""
    end = float(trace.time_s[-1]) if trace is not None else 2.5 * result.measured_peak_time_s
    end = max(end, 1.2 * result.inputs.t_f2_s if trace is None else end)
    rows = 2 if trace is not None else 1
    fig, axes = plt.subplots(
        rows,
        1,
        figsize=(10, 6.5 if rows == 2 else 4.8),
        squeeze=False,
        sharex=True,
        gridspec_kw={'height_ratios': [3, 1][:rows]},
    )
    ax = axes[0, 0]
    curves = {}
    for label, inputs, style in (
        ('uncalibrated model', result.start, dict(color='C0', ls='--')),
        ('fitted model', result.inputs, dict(color='C3')),
    ):
        drop = simulate_drop(inputs, glide_duration_s=max(0.0, end - inputs.t_f2_s) + 0.01)
        keep = drop.time_s <= end
        curves[label] = drop
        summary = drop.summary
        peak = summary.peak_force_n
        ax.plot(
            drop.time_s[keep],
            drop.opening_force_n[keep] / 1000.0,
            lw=1.6,
            label=f'{label}: peak {peak / 1000:.2f} kN at {summary.peak_time_s:.3f} s',
            **style,
        )
    if trace is not None:
        ax.plot(
            trace.time_s,
            trace.force_n / 1000.0,
            '.',
            color='0.4',
            ms=2.5,
            label=f'measured trace ({len(trace.time_s)} points)',
            zorder=1,
        )
        fitted = np.interp(
            trace.time_s, curves['fitted model'].time_s, curves['fitted model'].opening_force_n
        )
        res = axes[1, 0]
        res.plot(trace.time_s, (trace.force_n - fitted) / 1000.0, '.', color='0.4', ms=2)
        res.axhline(0.0, color='C3', lw=1)
        res.set_ylabel('measured - fitted (kN)')
        res.grid(alpha=0.3)
        res.set_xlabel('time since line stretch (s)')
    else:
        ax.plot(
            result.measured_peak_time_s,
            result.measured_peak_force_n / 1000.0,
            'kx',
            ms=12,
            mew=2.5,
            label=f'measured peak {result.measured_peak_force_n / 1000:.2f} kN at '
            f'{result.measured_peak_time_s:g} s',
        )
        ax.set_xlabel('time since line stretch (s)')
    errors = result.standard_errors or {}
    fitted_text = ', '.join(
        f'{n} = {v:.4g}' + (f' ± {errors[n]:.2g}' if errors.get(n) is not None else '')
        for n, v in result.fitted.items()
    )
    ax.set_title(f'fitted {fitted_text}', fontsize=10)
    ax.set_ylabel('opening force (kN)')
    ax.set_xlim(0.0, end)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)
