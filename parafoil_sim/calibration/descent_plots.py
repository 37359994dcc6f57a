"""The figure of a descent fit: recorded and fitted track, plan view and altitude; residuals."""

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..figures import save_figure  # noqa: E402
from .descent_fit import DescentFit  # noqa: E402


def plot_descent_fit(result: DescentFit, path: Path) -> Path:
    """Write a PNG: plan view and altitude (recorded points, fitted line), the residuals."""
    obs, fit = result.observed, result.fitted
    fig = plt.figure(figsize=(12, 8))
    grid = fig.add_gridspec(2, 2, height_ratios=[3, 2])
    plan = fig.add_subplot(grid[0, 0])
    plan.plot(
        obs.position_enu_m[:, 0],
        obs.position_enu_m[:, 1],
        '.',
        ms=2,
        color='0.5',
        label='recorded',
    )
    plan.plot(fit.position_enu_m[:, 0], fit.position_enu_m[:, 1], color='C3', label='fitted')
    plan.set_xlabel('east of the first fix, m')
    plan.set_ylabel('north, m')
    plan.set_aspect('equal', adjustable='datalim')
    plan.legend()
    plan.set_title(f'{result.model} fitted to {Path(result.source).name}')
    height = fig.add_subplot(grid[0, 1])
    height.plot(
        obs.position_time_s, obs.position_enu_m[:, 2], '.', ms=2, color='0.5', label='recorded'
    )
    height.plot(fit.position_time_s, fit.position_enu_m[:, 2], color='C3', label='fitted')
    height.set_xlabel('time since the first fix, s')
    height.set_ylabel('altitude, m')
    height.legend()
    residual = fig.add_subplot(grid[1, :])
    dp = fit.position_enu_m - obs.position_enu_m
    for k, label in enumerate(('east', 'north', 'altitude')):
        residual.plot(obs.position_time_s, dp[:, k], lw=0.8, label=f'{label}, m')
    dv = fit.velocity_enu_mps - obs.velocity_enu_mps
    residual.plot(
        obs.velocity_time_s, np.linalg.norm(dv, axis=1), lw=0.8, color='k', label='|velocity|, m/s'
    )
    residual.axhline(0.0, color='0.6', lw=0.5)
    residual.set_xlabel('time since the first fix, s')
    residual.set_ylabel('fitted - recorded')
    r = result.residual_rms
    residual.set_title(
        f'residuals: rms {r["position_rms_m"]:.3g} m, {r["velocity_rms_mps"]:.3g} m/s'
    )
    residual.legend(ncol=4, fontsize='small')
    fig.tight_layout()
    return save_figure(fig, path)
