"""The README's telemetry figures, offline: ``python -m parafoil_sim.offline.telemetry_plots DIR``.

``telemetry_opening.png``: the specific force an IMU on the load reads, and the riser force
beside the paper's opening force, through the opening of the validation drop.
``telemetry_wind_map.png``: the fix track of a long glide in still air and in two winds.
Both from the model's stepper and :class:`parafoil_sim.sensors.telemetry.Telemetry` (no ROS).
"""

import math
from pathlib import Path
import sys
from typing import Optional, Sequence

from ..figures import figure_directory, plt, save_figure
from ..model.atmosphere import G0_MPS2
from ..model.parameters import OpeningInputs
from ..model.stepper import OpeningStepper
from ..sensors.settings import TelemetrySettings
from ..sensors.telemetry import Telemetry

STEP_S = 1e-3


def _series(inputs: OpeningInputs, settings: TelemetrySettings, end_s: float, every_s: float):
    stepper = OpeningStepper(inputs, step_s=STEP_S)
    telemetry = Telemetry(inputs, settings)
    rows = []
    n = int(round(end_s / every_s))
    for i in range(n + 1):
        state = stepper.advance_to(i * every_s)
        rows.append((state, telemetry.sample(state)))
        if state.landed:
            break
    return rows


def plot_opening(path: Path, inputs: Optional[OpeningInputs] = None) -> Path:
    """Specific force and the two forces through the opening (0 to 3 s)."""
    inputs = inputs or OpeningInputs()
    rows = _series(inputs, TelemetrySettings(), 3.0, 1e-3)
    t = [s.time_s for s, _ in rows]
    fig, (ax_f, ax_n) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    ax_f.plot(t, [x.specific_force_mps2 / G0_MPS2 for _, x in rows], label='|f| (imu)')
    ax_f.plot(t, [-x.specific_force_x_mps2 / G0_MPS2 for _, x in rows], '--', label='D / (M g)')
    ax_f.plot(t, [x.specific_force_z_mps2 / G0_MPS2 for _, x in rows], ':', label='L / (M g)')
    ax_f.set_ylabel('specific force (g)')
    ax_f.legend()
    ax_f.grid(alpha=0.3)
    ax_n.plot(t, [s.opening_force_n * 1e-3 for s, _ in rows], label='opening_force F_k (Eq. 2)')
    ax_n.plot(t, [x.riser_force_n * 1e-3 for _, x in rows], '--', label='riser_force m_w |f|')
    ax_n.set_ylabel('force (kN)')
    ax_n.set_xlabel('time since line stretch (s)')
    ax_n.legend()
    ax_n.grid(alpha=0.3)
    for ax in (ax_f, ax_n):
        for kink, name in ((inputs.t_f1_s, 't_f1'), (inputs.t_f2_s, 't_f2')):
            ax.axvline(kink, color='grey', lw=0.6)
            ax.text(kink, ax.get_ylim()[1], f' {name}', va='top', fontsize=8, color='grey')
    fig.suptitle('validation drop: what the IMU and a riser load cell see')
    fig.tight_layout()
    return save_figure(fig, path)


WINDS = (
    ('still air, track 0 deg', TelemetrySettings()),
    ('wind 6 m/s towards east', TelemetrySettings(wind_east_mps=6.0)),
    (
        'track 45 deg, wind (-4, -3) m/s',
        TelemetrySettings(track_heading_deg=45.0, wind_east_mps=-4.0, wind_north_mps=-3.0),
    ),
)


def plot_wind_map(path: Path, glide_s: float = 120.0) -> Path:
    """The fix track (longitude, latitude) of a drop and glide in still air and in wind."""
    inputs = OpeningInputs()
    fig, ax = plt.subplots(figsize=(8, 7))
    for label, settings in WINDS:
        rows = _series(inputs, settings, glide_s, 0.5)
        lons, lats = [x.longitude_deg for _, x in rows], [x.latitude_deg for _, x in rows]
        (line,) = ax.plot(lons, lats, label=label)
        ax.plot(lons[-1], lats[-1], 'o', ms=4, color=line.get_color())
    lat0 = TelemetrySettings().deploy_latitude_deg
    ax.plot(TelemetrySettings().deploy_longitude_deg, lat0, 'k^', label='deploy point')
    ax.set_aspect(1.0 / math.cos(math.radians(lat0)))  # metres equal on both axes
    ax.set_xlabel('longitude (deg)')
    ax.set_ylabel('latitude (deg)')
    ax.ticklabel_format(useOffset=False)
    ax.grid(alpha=0.3)
    ax.legend()
    ax.set_title(
        f'fix of the validation drop and {glide_s:.0f} s of glide from PX4 SITL home:'
        '\nthe wind moves the ground track, not the forces'
    )
    fig.tight_layout()
    return save_figure(fig, path)


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Write both figures into the directory given (default docs/img)."""
    directory = figure_directory(sys.argv[1:] if argv is None else argv)
    for written in (
        plot_opening(directory / 'telemetry_opening.png'),
        plot_wind_map(directory / 'telemetry_wind_map.png'),
    ):
        print(written)
    return 0


if __name__ == '__main__':
    sys.exit(main())
