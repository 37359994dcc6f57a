"""`make demo`: the validation case offline, then a real drop through ROS 2 into an MCAP file.

1. The paper's validation case with the offline solver, next to the paper's figures, and its
   plot (``out/validation.png``).
2. ``opening_node`` and ``recorder`` started as users start them, in the ``/parafoil``
   namespace with DDS on localhost; the validation case deployed with the ``deploy`` client;
   the recorder stopped with SIGINT at the end of the drop; the recording read back with the
   mcap reader and the schemas it embeds; the predicted and recorded peaks, the message counts
   and the MCAP path printed; the three signals read back plotted (``out/demo_recording.png``).
   The GNC telemetry read back too: peak specific force (imu) and riser force beside the
   opening force, static pressure, the fix track and the last /diagnostics status; plotted in
   ``out/demo_telemetry.png``.
3. The loop closed through ROS: ``opening_node`` (sensor noise on), ``homing_guidance`` with a
   target 600 m from the release point and the ``recorder``; a drop from 1000 m at
   ``real_time_factor`` 15 deployed with the target, the landing and the miss printed by
   ``deploy --wait``, and the ground track read back from the recording plotted with the
   target (``out/demo_guided.png``).
"""

import os
from pathlib import Path
import random
import signal
import subprocess
import sys
import threading
import time
from typing import Optional

NAMESPACE = '/parafoil'
NODE = f'{NAMESPACE}/parafoil_opening'
SIGNALS = ('velocity', 'trajectory_angle', 'opening_force')
PAPER_PEAK = (10554.6, 0.76)
FLIGHT_TEST_PEAK = (11061.26, 0.74)


def main() -> int:
    """Run the demo; returns the exit status."""
    out = Path('out')
    out.mkdir(exist_ok=True)
    offline_validation(out)
    status = ros_drop(out, Path('logs'))
    return status if status != 0 else guided_ros_drop(out, Path('logs'))


def offline_validation(out: Path) -> None:
    """Print the validation case as this model computes it, and plot it."""
    from .model import OpeningInputs, simulate_drop
    from .offline.plots import plot_drop

    result = simulate_drop(OpeningInputs())
    s = result.summary
    print('== validation case (paper Tables 1 and 2), offline solver')
    print(
        f'   model:       {s.peak_force_n:9.1f} N at {s.peak_time_s:.3f} s '
        f'(t_f1 {s.t_f1_s:.3f} s, t_f2 {s.t_f2_s:.3f} s)'
    )
    print(f'   paper:       {PAPER_PEAK[0]:9.1f} N at {PAPER_PEAK[1]:.2f} s')
    print(f'   flight test: {FLIGHT_TEST_PEAK[0]:9.1f} N at {FLIGHT_TEST_PEAK[1]:.2f} s')
    print(
        f'   F_max t_peak = {s.peak_force_n * s.peak_time_s:.0f} N s (the closed form '
        f"bounds it near 0.375 m_w v_k = {0.375 * 200 * 40:.0f} N s; the paper's figure "
        f'needs {PAPER_PEAK[0] * PAPER_PEAK[1]:.0f} N s: see README)'
    )
    path = plot_drop(result, out / 'validation.png')
    print(f'   plot: {path}')


def ros_drop(out: Path, logs: Path) -> int:
    """Start node and recorder, deploy, record, read back; returns the exit status."""
    # In this process, and so in every process it starts.
    os.environ.setdefault('ROS_DOMAIN_ID', str(random.SystemRandom().randint(1, 100)))
    os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    print(
        f'== real-time drop through ROS 2 (ROS_DOMAIN_ID {os.environ["ROS_DOMAIN_ID"]}, localhost)'
    )
    started = time.monotonic()
    recording = recorded_drop(logs, node_args=[], deploy_args=[], others=[])
    if recording is None:
        return 1
    return _report(recording, out, time.monotonic() - started)


def recorded_drop(
    logs: Path, node_args: list[str], deploy_args: list[str], others: list[list[str]]
) -> Optional[Path]:
    """One drop recorded; the new MCAP file, or None (said on stderr).

    The node (with ``node_args``), the recorder and ``others`` (executable and arguments)
    started in the namespace, ``deploy --wait`` with ``deploy_args``, the recorder stopped.
    """
    env = dict(os.environ)
    bin_dir = Path(sys.executable).parent
    ns = ['--ros-args', '-r', f'__ns:={NAMESPACE}']
    logs.mkdir(exist_ok=True)
    before = set(logs.glob('*.mcap'))
    processes = [subprocess.Popen([str(bin_dir / 'opening_node'), *ns, *node_args], env=env)]
    for name, *args in others:
        processes.append(subprocess.Popen([str(bin_dir / name), *ns, *args], env=env))
    recorder = subprocess.Popen(
        [str(bin_dir / 'recorder'), *ns, '-p', f'output_dir:={logs}'],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
    )
    ready = _watch_for_ready(recorder)
    try:
        if not _wait_for_ready(recorder, ready, timeout_s=30.0):
            print('demo: the recorder did not say ready: in time', file=sys.stderr)
            return None
        deploy = subprocess.run(
            [str(bin_dir / 'deploy'), '--node', NODE, *deploy_args, '--wait', '--timeout-s', '30'],
            env=env,
            capture_output=True,
            text=True,
            timeout=180,
        )
        print('   deploy: ' + deploy.stdout.strip().replace('\n', '\n   deploy: '))
        if deploy.returncode != 0:
            print(f'demo: deploy failed: {deploy.stderr.strip()}', file=sys.stderr)
            return None
        time.sleep(0.5)  # the last messages on their way to the recorder
        recorder.send_signal(signal.SIGINT)
        recorder.wait(timeout=20)
    finally:
        for process in (recorder, *reversed(processes)):
            if process.poll() is None:
                process.send_signal(signal.SIGINT)
                try:
                    process.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    process.kill()
    new = sorted(set(logs.glob('*.mcap')) - before)
    if recorder.returncode != 0 or not new:
        print('demo: the recorder left no finished recording', file=sys.stderr)
        return None
    return new[-1]


#: The guided drop: its release, its target east and north of the release point, its speed.
GUIDED_ALTITUDE_M = 1000.0
GUIDED_TARGET_EN_M = (420.0, -430.0)
GUIDED_RTF = 15.0


def guided_ros_drop(out: Path, logs: Path) -> int:
    """Node, homing_guidance and recorder; a drop to a target; the track plotted."""
    from .model import OpeningInputs
    from .sensors.settings import TelemetrySettings
    from .sensors.telemetry import Telemetry

    inputs = OpeningInputs(deploy_altitude_m=GUIDED_ALTITUDE_M)
    lat, lon = Telemetry(inputs, TelemetrySettings()).geodetic_deg(*GUIDED_TARGET_EN_M, 0.0)
    east_m, north_m = GUIDED_TARGET_EN_M
    print(f'== the loop closed: homing_guidance steers a drop from {GUIDED_ALTITUDE_M:.0f} m to'
          f' a target {east_m:.0f} m east, {-north_m:.0f} m south')  # fmt: skip
    started = time.monotonic()
    guidance = ['homing_guidance', '-p', f'target_latitude_deg:={lat!r}',
                '-p', f'target_longitude_deg:={lon!r}']  # fmt: skip
    deploy = ['--deploy-altitude-m', str(GUIDED_ALTITUDE_M), '--real-time-factor',
              str(GUIDED_RTF), '--glide-duration-s', '600', '--target-latitude-deg', repr(lat),
              '--target-longitude-deg', repr(lon)]  # fmt: skip
    recording = recorded_drop(logs, ['-p', 'sensor_noise:=true'], deploy, [guidance])
    if recording is None:
        return 1
    plot = _plot_track(recording, out / 'demo_guided.png')
    print(f'   recording: {recording}')
    print(f'   plan view of the recording: {plot}')
    print(f'   guided drop took {time.monotonic() - started:.1f} s')
    return 0


def _plot_track(path: Path, plot_path: Path) -> Path:
    """The odometry's ground track (ENU, m from the release point), the target, the landing."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from .figures import plt, save_figure

    east, north = [], []
    with path.open('rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, _, _, ros_msg in reader.iter_decoded_messages(topics=[f'{NAMESPACE}/odometry']):
            east.append(ros_msg.pose.pose.position.x)
            north.append(ros_msg.pose.pose.position.y)
    figure, ax = plt.subplots(figsize=(6.5, 6.0))
    ax.plot(east, north, lw=1.0, label='ground track (recorded odometry)')
    ax.plot([east[0]], [north[0]], 'o', color='0.4', label='line stretch')
    ax.plot([east[-1]], [north[-1]], 'x', color='C3', ms=9, label='touchdown')
    ax.plot(
        [GUIDED_TARGET_EN_M[0]], [GUIDED_TARGET_EN_M[1]], '+', color='k', ms=14, label='target'
    )
    ax.set_xlabel('east of the release point (m)')
    ax.set_ylabel('north of the release point (m)')
    ax.set_aspect('equal', adjustable='datalim')
    ax.legend(loc='best', fontsize=8)
    ax.set_title(f'homing_guidance from {GUIDED_ALTITUDE_M:.0f} m: {path.name}', fontsize=9)
    return save_figure(figure, plot_path)


def _watch_for_ready(recorder: subprocess.Popen) -> threading.Event:
    """Echo the recorder's stdout; the event is set at its first line beginning ``ready:``.

    The recorder prints that line when every topic it records has a matched publisher and the
    node's latched phase has arrived: from then on, what the node publishes is recorded
    (docs/recorder.md).
    """
    ready = threading.Event()

    def read() -> None:
        for line in recorder.stdout:
            print(f'   recorder: {line.rstrip()}', flush=True)
            if line.startswith('ready:'):
                ready.set()

    threading.Thread(target=read, name='recorder stdout', daemon=True).start()
    return ready


def _wait_for_ready(recorder: subprocess.Popen, ready: threading.Event, timeout_s: float) -> bool:
    """Wait for the recorder's ``ready:`` line; False if it exits or the time runs out first."""
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and recorder.poll() is None:
        if ready.wait(timeout=0.1):
            return True
    return ready.is_set()


def _report(path: Path, out: Path, seconds: float) -> int:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    from .model import OpeningInputs, simulate_drop

    series = {name: ([], []) for name in SIGNALS}
    counts = {}
    phases = []
    stamps = []
    telemetry = {'imu': [], 'riser_force': [], 'static_pressure': [], 'fix': []}
    diagnostics = []
    with path.open('rb') as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _, channel, message, ros_msg in reader.iter_decoded_messages():
            topic = channel.topic.rsplit('/', 1)[-1]
            counts[topic] = counts.get(topic, 0) + 1
            if topic in series:
                series[topic][0].append(message.log_time * 1e-9)
                series[topic][1].append(ros_msg.data)
            elif topic == 'phase':
                phases.append(ros_msg.data)
            elif topic == 'odometry':
                stamps.append(ros_msg.header.stamp.sec + ros_msg.header.stamp.nanosec * 1e-9)
            elif topic in telemetry:
                telemetry[topic].append(ros_msg)
            elif topic == 'diagnostics':
                diagnostics.append(ros_msg)
    predicted = simulate_drop(OpeningInputs()).summary
    force_t, force = series['opening_force']
    if not force:
        print(f'demo: no opening_force messages in {path}', file=sys.stderr)
        return 1
    k = max(range(len(force)), key=force.__getitem__)
    t0 = min(min(ts) for ts, _ in series.values() if ts)
    print(f'   predicted peak: {predicted.peak_force_n:.1f} N at {predicted.peak_time_s:.3f} s')
    if len(stamps) == len(force):  # one odometry per tick; its stamp - the first = sim time
        when = f'{stamps[k] - stamps[0]:.3f} s simulated (odometry stamps, 100 Hz ticks)'
    else:
        when = f'{force_t[k] - t0:.3f} s after the first message (receive time)'
    print(f'   recorded peak:  {force[k]:.1f} N at {when}')
    print('   messages: ' + ', '.join(f'{t} {n}' for t, n in sorted(counts.items())))
    print(f'   phases: {" -> ".join(phases)}')
    _report_telemetry(telemetry, diagnostics, force, stamps)
    print(f'   recording: {path}')
    plot = _plot(series, t0, out / 'demo_recording.png', path.name)
    print(f'   plot of the recording: {plot}')
    if len(stamps) == len(telemetry['imu']) == len(force):
        plot = _plot_telemetry(telemetry, force, stamps, out / 'demo_telemetry.png', path.name)
        print(f'   plot of the telemetry: {plot}')
    print(f'   demo took {seconds:.1f} s')
    return 0


def _report_telemetry(telemetry: dict, diagnostics: list, force: list, stamps: list) -> None:
    import math

    imu, riser = telemetry['imu'], telemetry['riser_force']
    if not imu or not riser or not telemetry['fix']:
        print('   telemetry: none recorded')
        return
    f = [math.hypot(m.linear_acceleration.x, m.linear_acceleration.z) for m in imu]
    r = [math.hypot(m.wrench.force.x, m.wrench.force.z) for m in riser]
    k = max(range(len(f)), key=f.__getitem__)
    t_k = (stamp_s(imu[k].header.stamp) - stamps[0]) if stamps else math.nan
    print(
        f'   imu: peak specific force {f[k]:.2f} m/s^2 ({f[k] / 9.80665:.2f} g) at {t_k:.3f} s;'
        f' riser_force peak {max(r):.1f} N vs opening_force peak {max(force):.1f} N'
    )
    pressure = [m.fluid_pressure for m in telemetry['static_pressure']]
    print(
        f'   static_pressure: {pressure[0]:.1f} Pa at deploy -> {pressure[-1]:.1f} Pa at the end'
    )
    first, last = telemetry['fix'][0], telemetry['fix'][-1]
    print(
        f'   fix: {first.latitude:.6f}, {first.longitude:.6f} -> {last.latitude:.6f},'
        f' {last.longitude:.6f} (altitude {first.altitude:.1f} -> {last.altitude:.1f} m)'
    )
    if diagnostics:
        status = diagnostics[-1].status[0]
        values = ', '.join(f'{kv.key} {kv.value}' for kv in status.values)
        print(f'   /diagnostics ({len(diagnostics)}): {status.name}: {status.message}; {values}')


def stamp_s(stamp) -> float:
    """A ROS time stamp in seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def _plot_telemetry(telemetry: dict, force: list, stamps: list, path: Path, title: str) -> Path:
    import math

    import matplotlib

    from .model import OpeningInputs
    from .sensors.settings import TelemetrySettings
    from .sensors.telemetry import Telemetry

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    t = [s - stamps[0] for s in stamps]
    imu = telemetry['imu']
    f = [math.hypot(m.linear_acceleration.x, m.linear_acceleration.z) for m in imu]
    riser = [
        math.hypot(m.wrench.force.x, m.wrench.force.z) * 1e-3 for m in telemetry['riser_force']
    ]
    fix = telemetry['fix']
    first = TelemetrySettings(
        deploy_latitude_deg=fix[0].latitude, deploy_longitude_deg=fix[0].longitude
    )
    local = Telemetry(OpeningInputs(), first)
    east, north = zip(
        *(local.local_en_m(m.latitude, m.longitude, m.altitude) for m in fix), strict=True
    )
    fig, (ax_f, ax_force, ax_map) = plt.subplots(1, 3, figsize=(14, 4.2))
    ax_f.plot(t, f, lw=1)
    ax_f.set_xlabel('simulated time (s)')
    ax_f.set_ylabel('|specific force| on imu (m/s^2)')
    ax_f.grid(alpha=0.3)
    ax_force.plot(t, [x * 1e-3 for x in force], label='opening_force F_k (Eq. 2)')
    ax_force.plot(t, riser, '--', label='riser_force m_w |f|')
    ax_force.set_xlabel('simulated time (s)')
    ax_force.set_ylabel('force (kN)')
    ax_force.legend()
    ax_force.grid(alpha=0.3)
    for ax in (ax_f, ax_force):
        ax.set_xlim(0.0, 3.0)
    ax_map.plot(east, north, '.-', ms=2)
    ax_map.set_xlabel('east of the first fix (m)')
    ax_map.set_ylabel('north of the first fix (m)')
    ax_map.set_aspect('equal', adjustable='datalim')
    ax_map.grid(alpha=0.3)
    fig.suptitle(f'GNC telemetry read back from {title}')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def _plot(series: dict, t0: float, path: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    labels = {
        'velocity': 'speed along path (m/s)',
        'trajectory_angle': 'path angle (deg)',
        'opening_force': 'opening force (kN)',
    }
    scale = {'velocity': 1.0, 'trajectory_angle': 57.29577951308232, 'opening_force': 1e-3}
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    for ax, name in zip(axes, SIGNALS, strict=True):
        ts, values = series[name]
        ax.plot([t - t0 for t in ts], [v * scale[name] for v in values], '.-', ms=2, lw=0.8)
        ax.set_ylabel(labels[name])
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel('receive time since the first message (s)')
    fig.suptitle(f'read back from {title}')
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


if __name__ == '__main__':
    sys.exit(main())
