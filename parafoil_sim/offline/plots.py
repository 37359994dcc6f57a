"""Figures of drops: one drop (velocity, path angle, force) and a group of drops (Figs. 4-9)."""

from pathlib import Path

import matplotlib

matplotlib.use('Agg')
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..figures import save_figure  # noqa: E402
from ..model.dynamics import snatch_tension_n, SnatchConstants, Stage  # noqa: E402
from ..model.solver import DropResult  # noqa: E402


def plot_drop(
    result: DropResult, path: Path, title: str = '', flight=None, outputs=None, body=None
) -> Path:  # fmt: skip
    """Write a PNG of velocity, path angle and opening force against time.

    The left column shows the opening (up to 1.5 t_f2), the right column the whole window.
    t_f1, t_f2 and the peak are marked. With ``flight`` (a guided flight,
    :func:`~parafoil_sim.model.guided_solver.solve_guided`), a third column is its plan view:
    the ground track east and north of the deploy point, the landing point marked. With
    ``outputs`` (:class:`~parafoil_sim.model.outputs.DropOutputs`) of a drop with a snatch,
    the line force F_k + T is drawn over the snatch, its peak marked, in an inset of the
    opening's force panel; of a drop with a reefed stage, the reefed and the disreef peaks
    are marked (not the one peak) and t_r1 and t_d drawn with t_f1 and t_f2. With ``body``
    instead of ``flight`` (the rigid body's flight,
    :class:`~parafoil_sim.offline.body_flight.PlantFlight`) the plan view is its load's ground
    track and a fourth column shows the swing: pitch and roll, their rates, the angles of
    attack and sideslip against time.
    """
    s = result.summary
    track = flight is not None or body is not None
    columns = 2 if not track else 3 + (body is not None)
    fig = plt.figure(figsize=(12 if not track else 17 + 5 * (body is not None), 8.5))
    grid = fig.add_gridspec(3, columns)
    axes = np.empty((3, 2), dtype=object)
    for col in range(2):
        for row in range(3):
            shared = axes[0, col] if row else None
            axes[row, col] = fig.add_subplot(grid[row, col], sharex=shared)
    if track:
        from .steering_plots import draw_track, plan_view

        plan = fig.add_subplot(grid[:, 2])
        if body is None:
            plan_view(plan, flight, 'ground track')
        else:
            truths = [step.truth for step in body.steps]
            east = [t.east_m for t in truths]
            north = [t.north_m for t in truths]
            draw_track(plan, east, north, body.landed, body.end_s, 'ground track of the load')
        plan.set_xlabel('east of the deploy point (m)')
        plan.set_ylabel('north (m)')
        plan.set_aspect('equal', adjustable='datalim')
        plan.grid(alpha=0.3)
        plan.set_title('plan view')
    series = (
        (result.velocity_mps, 'speed along path (m/s)'),
        (np.degrees(result.path_angle_rad), 'path angle below horizon (deg)'),
        (result.opening_force_n / 1000.0, 'opening force (kN)'),
    )
    t_f2 = result.time_s[-1] if s.t_f2_s is None else s.t_f2_s  # None: landed while reefed
    opening_end = max(min(1.5 * t_f2, result.time_s[-1]), 1e-3)
    kinks = [(s.t_f1_s, 't_f1 ', 'right'), (t_f2, ' t_f2', 'left')]
    starts = {segment.stage: segment.t_start_s for segment in result.segments}
    kinks += [(starts[stage], name, 'left') for stage, name in ((Stage.DISREEF, ' t_r1'),
              (Stage.FILLING, ' t_d')) if stage in starts and Stage.REEFED in starts]  # fmt: skip
    peaks = [('peak', s.peak_force_n, s.peak_time_s)]
    if outputs is not None and outputs.reefed_peak_force_n is not None:
        peaks = [('reefed peak', outputs.reefed_peak_force_n, outputs.reefed_peak_time_s)]
        if outputs.disreef_peak_force_n is not None:
            peaks.append(
                ('disreef peak', outputs.disreef_peak_force_n, outputs.disreef_peak_time_s)
            )
    for col, t_max in enumerate((opening_end, result.time_s[-1])):
        for row, (values, label) in enumerate(series):
            ax = axes[row, col]
            ax.plot(result.time_s, values, color='C0', lw=1.5)
            ax.set_xlim(0.0, t_max)
            # t_f1 written left of its line, t_f2 right of its own: apart at any time scale.
            for t_kink, name, align in kinks:
                if t_kink > result.time_s[-1]:
                    continue  # touched down before this kink
                ax.axvline(t_kink, color='0.5', ls='--', lw=0.8)
                if row == 0:
                    ax.text(
                        t_kink,
                        0.98,
                        name,
                        transform=ax.get_xaxis_transform(),
                        ha=align,
                        va='top',
                        fontsize=8,
                        color='0.3',
                    )
            if col == 0:
                ax.set_ylabel(label)
            ax.grid(alpha=0.3)
        for k, (name, force_n, time_s) in enumerate(peaks):
            peak_kn = force_n / 1000.0
            axes[2, col].plot(time_s, peak_kn, 'o', color=f'C{3 + k}')
            axes[2, col].annotate(
                f'{name} {peak_kn:.2f} kN at {time_s:.3f} s',
                (time_s, peak_kn),
                textcoords='offset points',
                xytext=(8, -12),
                fontsize=9,
                color=f'C{3 + k}',
            )
        axes[2, col].set_xlabel('time since line stretch (s)')
    if outputs is not None and outputs.snatch_duration_s is not None:
        _snatch_inset(axes[2, 0], result, outputs)
    if body is not None:
        _swing_column(fig, grid, body, s.t_f2_s)
    axes[0, 0].set_title('opening')
    axes[0, 1].set_title('whole drop')
    fig.suptitle(title or _inputs_title(result))
    fig.tight_layout()
    return save_figure(fig, path)


def _swing_column(fig, grid, body, t_f2_s: float) -> None:
    """The rigid body's swing in the last column: pitch, roll and their rates against time."""
    from .body_flight import BodyColumns

    flown = [(float(st.sample.time_s), BodyColumns.of(st.sample)) for st in body.steps]
    flown = [(t, c) for t, c in flown if c.pitch_deg is not None]  # the body, after t_f2
    times = [t for t, _ in flown]
    panels = (
        (('pitch_deg', 'pitch'), ('roll_deg', 'roll')),
        (('pitch_rate_radps', 'pitch rate q'), ('roll_rate_radps', 'roll rate p')),
        (('angle_of_attack_deg', 'angle of attack'), ('sideslip_deg', 'sideslip')),
    )
    labels = ('attitude (deg)', 'body rate (rad/s)', 'at the canopy (deg)')
    top = None
    for row, (pair, label) in enumerate(zip(panels, labels, strict=True)):
        ax = fig.add_subplot(grid[row, 3], sharex=top)
        top = top or ax
        for (name, legend), color in zip(pair, ('C0', 'C1'), strict=True):
            ax.plot(times, [getattr(c, name) for _, c in flown], color=color, lw=1.2, label=legend)
        ax.axvline(t_f2_s, color='0.5', ls='--', lw=0.8)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc='upper right')
    ax.set_xlabel('time since line stretch (s)')
    top.set_title('rigid body: the swing')


def _snatch_inset(ax, result: DropResult, outputs) -> None:
    """The line force F_k + T over the snatch in an inset of ``ax``, both peaks marked."""
    snatch = SnatchConstants.from_inputs(result.inputs)
    t_s = outputs.snatch_duration_s
    times = np.linspace(0.0, t_s, 200)
    opening = np.array([result.force_at(float(t)) for t in times])
    line = opening + np.array([snatch_tension_n(float(t), snatch) for t in times])
    ax.plot(times, line / 1000.0, color='C1', lw=1.2, label='line force F_k + T')
    ax.legend(loc='lower right', fontsize=8)
    inset = ax.inset_axes([0.55, 0.45, 0.42, 0.5])
    inset.plot(times * 1000.0, line / 1000.0, color='C1', lw=1.2)
    inset.plot(times * 1000.0, opening / 1000.0, color='C0', lw=1.0)
    at_peak = outputs.snatch_force_n + result.force_at(outputs.snatch_time_s)
    inset.plot(outputs.snatch_time_s * 1000.0, at_peak / 1000.0, 'o', color='C1', ms=4)
    inset.set_title(
        f'snatch: T max {outputs.snatch_force_n / 1000.0:.2f} kN, line peak'
        f' {outputs.peak_line_force_n / 1000.0:.2f} kN',
        fontsize=7,
    )
    inset.set_xlabel('ms after line stretch', fontsize=7)
    inset.tick_params(labelsize=7)
    inset.grid(alpha=0.3)


def plot_group(results: list, varied: str, path: Path, title: str = '') -> Path:
    """Write a PNG of one group of conditions: speed and force against time, peak trend."""
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.5))
    # a reefed drop landed while reefed has no t_f2: its window ends at touchdown
    opened = [r.time_s[-1] if r.summary.t_f2_s is None else r.summary.t_f2_s for r in results]
    t_end = max(1.6 * max(opened), 0.1)
    values = [r.inputs.as_dict()[varied] for r in results]
    summaries = [r.summary for r in results]
    landed = [bool(s.landed) for s in summaries]
    for result, s, value, down in zip(results, summaries, values, landed, strict=True):
        label = f'{varied} = {value:g}' + (' (touchdown)' if down else '')
        line = axes[0].plot(result.time_s, result.velocity_mps, label=label)[0]
        axes[1].plot(result.time_s, result.opening_force_n / 1000.0, label=label)
        if down:  # the window ends at the ground: mark the impact, not a peak
            t_ground = result.time_s[-1]
            axes[0].plot(t_ground, result.velocity_mps[-1], 'x', color=line.get_color(), ms=9)
            axes[1].plot(t_ground, result.opening_force_n[-1] / 1000.0, 'x', color='k', ms=9)
        else:
            axes[1].plot(s.peak_time_s, s.peak_force_n / 1000.0, 'k.', ms=6)
    for ax, ylabel in ((axes[0], 'speed along path (m/s)'), (axes[1], 'opening force (kN)')):
        ax.set_xlim(0.0, t_end)
        ax.set_xlabel('time since line stretch (s)')
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    peaks = np.array([s.peak_force_n / 1000.0 for s in summaries])
    aloft = ~np.array(landed)
    axes[2].plot(np.array(values)[aloft], peaks[aloft], 'o-', color='C3', label='opens aloft')
    if not aloft.all():
        axes[2].plot(
            np.array(values)[~aloft],
            peaks[~aloft],
            'x',
            color='k',
            ms=10,
            mew=2,
            label='touchdown: force at impact',
        )
        axes[2].legend(fontsize=8)
    axes[2].set_xlabel(varied)
    axes[2].set_ylabel('maximum opening force (kN)')
    axes[2].grid(alpha=0.3)
    fig.suptitle(title or f'varying {varied}')
    fig.tight_layout()
    return save_figure(fig, path)


def _inputs_title(result: DropResult) -> str:
    i = result.inputs
    return (
        f'm_w {i.load_mass_kg:g} kg, A {i.canopy_area_m2:g} m2, v_k {i.deploy_speed_mps:g} m/s, '
        f'h_k {i.deploy_altitude_m:g} m, theta_k {i.deploy_angle_deg:g} deg, '
        f'n {i.inflation_exponent:g}'
    )


def group_plot_path(path: Path, group: str) -> Path:
    """Path of the figure of ``group`` for a ``--plot`` argument ``path``."""
    path = Path(path)
    safe = ''.join(ch if ch.isalnum() or ch in '-_' else '_' for ch in group)
    return path.with_name(f'{path.stem}_{safe}{path.suffix or ".png"}')
