"""simulate_opening --guided: one drop flown by the reference law, its landing in the JSON."""

import json
import math

import pytest

from parafoil_sim.model.parameters import OpeningInputs
from parafoil_sim.offline.simulate_opening import main
from parafoil_sim.sensors.settings import TelemetrySettings
from parafoil_sim.sensors.telemetry import Telemetry

TARGET_EN_M = (-300.0, 400.0)


def target_args():
    inputs = OpeningInputs(deploy_altitude_m=800.0)
    lat, lon = Telemetry(inputs, TelemetrySettings()).geodetic_deg(*TARGET_EN_M, 0.0)
    return ['--target-latitude-deg', repr(lat), '--target-longitude-deg', repr(lon)]


def run(capsys, *argv, ground_m: float = 0.0):
    heights = [
        '--deploy-altitude-m',
        f'{ground_m + 800.0:g}',
        '--ground-altitude-m',
        f'{ground_m:g}',
    ]
    status = main([*heights, '--glide-duration-s', '600', *argv, '--json'])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize('ground_m', [0.0, 1000.0])
def test_guided_lands_ten_times_closer_than_the_same_drop_unbraked(capsys, ground_m):
    """Released 800 m above the ground, at sea level and on a 1000 m plateau (the law is told
    the target's altitude: told sea level there, it missed by 839 m)."""
    status, out, err = run(
        capsys, '--wind-east-mps', '3', *target_args(), '--guided', ground_m=ground_m
    )
    assert status == 0, err
    guided = json.loads(out)['landing']
    status, out, err = run(capsys, '--wind-east-mps', '3', *target_args(), ground_m=ground_m)
    assert status == 0, err
    unbraked = json.loads(out)['landing']
    assert guided['miss_m'] < 0.1 * unbraked['miss_m'], (guided['miss_m'], unbraked['miss_m'])
    # the miss is the landing point's distance from the target, in the JSON's own numbers
    east, north = guided['east_m'] - TARGET_EN_M[0], guided['north_m'] - TARGET_EN_M[1]
    assert math.hypot(east, north) == pytest.approx(guided['miss_m'], abs=0.5)


@pytest.mark.parametrize(
    'extra, message',
    [([], '--guided needs --target-latitude-deg'), (['BRAKES'], 'not both')],
)
def test_guided_without_a_target_or_with_brakes_is_refused(capsys, tmp_path, extra, message):
    argv = ['--guided']
    if extra == ['BRAKES']:
        brakes = tmp_path / 'brakes.csv'
        brakes.write_text('time_s,left,right\n0,0,0.5\n')
        argv += [*target_args(), '--brakes', str(brakes)]
    status, _, err = run(capsys, *argv)
    assert status == 2 and message in err and len(err.strip().splitlines()) == 1
