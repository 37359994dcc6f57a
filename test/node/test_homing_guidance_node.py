"""Out of process: the installed opening_node steered by the installed homing_guidance.

The loop through ROS, as a user runs it: the node, the reference guidance node in the same
namespace with a target, and ``deploy --wait`` printing the landing. The guidance node reads
only the sensor topics; the landing must be far closer to the target than the same drop
without brakes (the model's guided solver, offline), and within the miss that the same
draw flown offline (``fly_guided``, the same law and noise seed) predicts.
"""

import math
import os
import re
import signal
import subprocess

from node_helpers import NodeProcess, run_deploy
import pytest
from suite_groups import ROS_GRAPH

from parafoil_sim.guidance.controller import HomingController
from parafoil_sim.guidance.flight import fly_guided
from parafoil_sim.guidance.navigation import NavigationSettings
from parafoil_sim.model.guided import GuidedInputs
from parafoil_sim.model.guided_solver import solve_guided
from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.sensors.settings import TelemetrySettings
from parafoil_sim.sensors.telemetry import Telemetry

pytestmark = ROS_GRAPH

NS = '/homing'
NODE = f'{NS}/parafoil_opening'
ALTITUDE_M = 500.0
TARGET_EN_M = (250.0, 150.0)
RTF = 10.0
MISS = re.compile(r'; miss ([0-9.]+) m, bearing')
#: 'A few metres' of issue 19's live test.
FEW_M = 5.0
POINT = re.compile(r'([-0-9.]+) m east, ([-0-9.]+) m north')


def test_the_guidance_node_steers_the_drop_onto_its_target(venv_bin, tmp_path):
    inputs = OpeningInputs(deploy_altitude_m=ALTITUDE_M)
    lat, lon = Telemetry(inputs, TelemetrySettings()).geodetic_deg(*TARGET_EN_M, 0.0)
    node = NodeProcess(venv_bin, tmp_path, '-r', f'__ns:={NS}', '-p', 'sensor_noise:=true')
    guidance_log = open(tmp_path / 'homing_guidance.err', 'wb')
    guidance = subprocess.Popen(
        [os.path.join(venv_bin, 'homing_guidance'), '--ros-args', '-r', f'__ns:={NS}',
         '-p', f'target_latitude_deg:={lat!r}', '-p', f'target_longitude_deg:={lon!r}',
         '-p', 'control_rate_hz:=50.0'],
        stdout=subprocess.DEVNULL, stderr=guidance_log,
    )  # fmt: skip
    try:
        node.wait_ready()
        done = run_deploy(
            venv_bin, '--node', NODE, '--deploy-altitude-m', str(ALTITUDE_M),
            '--real-time-factor', str(RTF), '--glide-duration-s', '600',
            '--target-latitude-deg', repr(lat), '--target-longitude-deg', repr(lon),
            '--wait', '--timeout-s', '60', timeout_s=120.0,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr
        landing = [line for line in done.stdout.splitlines() if line.startswith('landing:')]
        assert landing, done.stdout
        miss_m = float(MISS.search(landing[0]).group(1))
        live_en = tuple(float(v) for v in POINT.search(landing[0]).groups())
    finally:
        guidance.send_signal(signal.SIGINT)
        guidance_status = guidance.wait(timeout=10.0)
        guidance_log.close()
        node.stop()
    assert guidance_status == 0
    assert 'Traceback' not in (tmp_path / 'homing_guidance.err').read_text()
    unbraked = solve_guided(inputs, GuidedInputs(), None, 600.0)
    end = unbraked.sample(unbraked.end_s)
    unguided_miss_m = math.hypot(end.east_m - TARGET_EN_M[0], end.north_m - TARGET_EN_M[1])
    assert unbraked.landed and unguided_miss_m > 1000.0  # the target is not on its way
    print(f'homing_guidance: miss {miss_m:.1f} m; without brakes {unguided_miss_m:.0f} m')
    assert miss_m < 0.1 * unguided_miss_m, (miss_m, unguided_miss_m)
    # The same draw offline: the node's sensor noise (seed 0), the law at the live rate in
    # simulated time (50 Hz of wall time at real_time_factor 10 is 5 Hz of drop time).
    settings = TelemetrySettings(sensor_noise=True, target_latitude_deg=lat,
                                 target_longitude_deg=lon)  # fmt: skip
    navigation = NavigationSettings(
        target_latitude_deg=lat,
        target_longitude_deg=lon,
        magnetic_declination_deg=settings.magnetic_declination_deg,
        magnetic_inclination_deg=settings.magnetic_inclination_deg,
    )
    offline = fly_guided(inputs, HomingController(navigation), None, settings,
                         control_rate_hz=50.0 / RTF, glide_duration_s=600.0).landing  # fmt: skip
    apart_m = math.hypot(live_en[0] - offline.east_m, live_en[1] - offline.north_m)
    print(f'offline prediction: miss {offline.miss_m:.1f} m, {apart_m:.1f} m from the live one')
    # Issue 19: the live drop lands within the miss the offline flight predicts, to a few
    # metres (the live ticks fall at other times and read other noise samples). Four runs
    # here: live 40.3 to 42.5 m against 41.8 m offline; the landing points themselves were
    # 17 to 50 m apart, on that circle around the target at other bearings.
    assert miss_m <= offline.miss_m + FEW_M, (miss_m, offline.miss_m)


@pytest.mark.parametrize('bad', ['control_rate_hz:=0.0', 'target_latitude_deg:=91.0'])
def test_a_bad_parameter_is_one_line_and_exit_2(venv_bin, bad):
    done = subprocess.run(
        [os.path.join(venv_bin, 'homing_guidance'), '--ros-args', '-p', bad],
        capture_output=True, text=True, timeout=30,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and 'Traceback' not in done.stderr
