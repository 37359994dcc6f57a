"""The lockstep closed loop against the one-flight loop, draw by draw, on both plants.

``fly_lockstep`` flies many drops at once (their glides by the compiled kernels of
model/fleet.py, their readings by the telemetry's own functions); with the one-flight
controllers in it (``OneAtATime``) each drop must be the flight ``fly_guided`` flies alone:
the same landing (the docs promise 0.5 m; the same tick times, steps and noise give the same
bits here), the same final time and tick count. The draws are the default
``landing_dispersion`` study's (noise on; released at 250 m, not 1000, for the suite's
time), with a reefed drop, one that lands during its opening and one just after. Then: a
batch's results do not depend on which drops share it, a glide ends at its own t_f2 plus
the glide's duration, and a bad command of a batch is refused by ``landing_dispersion`` in
one line, nothing written.
"""

from dataclasses import replace
import json

import numpy as np
import pytest

from parafoil_sim.dispersion import landing_dispersion
from parafoil_sim.dispersion.config import default_config_path, load_config
from parafoil_sim.dispersion.flights import drop_of, NOISE_SEED_END
from parafoil_sim.flight_loop import Flight
from parafoil_sim.guidance.batch import OneAtATime
from parafoil_sim.guidance.controller import HomingController
from parafoil_sim.guidance.flight import fly_guided, navigation_settings
from parafoil_sim.guidance.lockstep import fly_lockstep

#: The landing the lockstep loop promises against the one-flight loop, m (docs/dispersion.md).
LANDING_TOLERANCE_M = 0.5
DRAWS = {'point_mass': 5, 'rigid_body': 3}
#: The draws released this high (the study's 1000 m: the same flights, four times longer).
RELEASE_M = 250.0


def drops_of(descent_model: str) -> tuple:
    """The study's first draws, a reefed drop and a drop that lands during its opening."""
    config = replace(load_config(default_config_path()), descent_model=descent_model)
    rng = np.random.default_rng(0)
    count = DRAWS[descent_model]
    draws = config.sample(rng, count)
    seeds = rng.integers(0, NOISE_SEED_END, size=count)
    drops = [drop_of(config, row, int(seed)) for row, seed in zip(draws, seeds, strict=True)]
    drops = [replace(d, inputs=d.inputs.replace(deploy_altitude_m=RELEASE_M)) for d in drops]
    reefed = drops[0].inputs.replace(reefing_drag_area_ratio=0.15, reefing_duration_s=1.5)
    low = drops[1].inputs.replace(deploy_altitude_m=4.0)  # lands in its opening
    short = drops[1].inputs.replace(deploy_altitude_m=12.0)  # lands a second after it
    drops += [replace(drops[0], inputs=inputs) for inputs in (reefed, low, short)]
    return config, drops


def one_flight_controllers(config, drops) -> list:
    return [
        HomingController(navigation_settings(d.settings, d.inputs, config.descent_model))
        for d in drops
    ]


def lockstep(config, drops, glide_duration_s=None, batch_law=False) -> list:
    """The drops in lockstep with the one-flight controllers, or the reference's own batch."""
    flights = [Flight(d.inputs, d.settings, d.where, descent_model=config.descent_model)
               for d in drops]  # fmt: skip
    if batch_law:
        settings = [navigation_settings(d.settings, d.inputs, config.descent_model) for d in drops]
        controller = HomingController.batch(settings)
    else:
        controller = OneAtATime(one_flight_controllers(config, drops))
    glide_s = config.glide_duration_s if glide_duration_s is None else glide_duration_s
    return fly_lockstep(flights, controller, config.control_rate_hz, glide_s)


def alone(config, drops, glide_duration_s=None) -> list:
    glide_s = config.glide_duration_s if glide_duration_s is None else glide_duration_s
    return [
        fly_guided(d.inputs, c, d.where, d.settings, config.control_rate_hz, glide_s,
                   config.descent_model)
        for d, c in zip(drops, one_flight_controllers(config, drops), strict=True)
    ]  # fmt: skip


@pytest.fixture(scope='module', params=sorted(DRAWS))
def flown(request):
    """Each drop flown alone by fly_guided and all together in lockstep."""
    config, drops = drops_of(request.param)
    return config, drops, alone(config, drops), lockstep(config, drops)


@pytest.mark.parametrize('batch_law', [False, True], ids=['one-flight controllers', 'batch law'])
def test_each_drop_lands_where_it_lands_alone(flown, batch_law):
    """With the one-flight controllers in lockstep, and with the reference law's own batch
    (``HomingController.batch``: the same law compiled), the path ``landing_dispersion``
    takes for the reference controller."""
    config, drops, one_by_one, together = flown
    if batch_law:
        together = lockstep(config, drops, batch_law=True)
    assert len(together) == len(drops)
    differences = []
    for one, many in zip(one_by_one, together, strict=True):
        assert many.final.time_s == one.final.time_s
        assert many.control_ticks == one.control_ticks
        assert (many.landing is None) == (one.landing is None)
        if one.landing is not None:
            differences.append(
                np.hypot(many.landing.east_m - one.landing.east_m,
                         many.landing.north_m - one.landing.north_m)
            )  # fmt: skip
            assert many.landing.miss_m == pytest.approx(one.landing.miss_m, abs=0.5)
    assert len(differences) >= len(drops) - 1  # the draws land (the glide is long enough)
    assert max(differences) <= LANDING_TOLERANCE_M, differences


def test_the_drops_include_a_reefed_one_and_landings_in_and_after_the_opening(flown):
    config, drops, one_by_one, _ = flown
    reefed, low, short = one_by_one[-3:]
    assert drops[-3].inputs.reefing_drag_area_ratio > 0.0 and reefed.landing is not None
    assert low.landing is not None and low.final.time_s < drops[-2].inputs.t_f2_s
    t_f2 = drops[-1].inputs.t_f2_s
    assert short.landing is not None and t_f2 < short.final.time_s < t_f2 + 2.0


def test_a_drop_flies_the_same_whichever_drops_share_its_batch(flown):
    """The results of the study are the same for any chunking: split in two, the same bits.

    On the point mass (the rigid body's batch is the same loop, its kernel the other).
    """
    config, drops, _, together = flown
    if config.descent_model != 'point_mass':
        pytest.skip('the point mass shows it')
    split = lockstep(config, drops[:1]) + lockstep(config, drops[1:3])
    for a, b in zip(split, together[:3], strict=True):
        assert a.final == b.final and a.landing == b.landing


def test_a_glide_ends_at_its_own_full_opening_plus_the_glide_duration(flown):
    """Cut short, the flights end in the air, each at its t_f2 + 3 s: the same states."""
    config, drops, _, _ = flown
    some = [drops[0], drops[-3]]  # the reefed one's t_f2 is known only at its disreef
    for one, many in zip(alone(config, some, 3.0), lockstep(config, some, 3.0), strict=True):
        assert one.landing is None and many.landing is None
        assert many.final == one.final and many.control_ticks == one.control_ticks


# ------------------------------------------------------------------------ refusals
def small_study(tmp_path, controller: str):
    config = load_config(default_config_path())
    document = {
        'samples': 3,
        'seed': 1,
        'controller': controller,
        'telemetry': {
            'deploy_latitude_deg': config.telemetry.deploy_latitude_deg,
            'deploy_longitude_deg': config.telemetry.deploy_longitude_deg,
            'wind_east_mps': 2.0,
            'target_latitude_deg': config.target[0],
            'target_longitude_deg': config.target[1],
        },
        'scatter': {'heading_error_deg': {'uniform': [-180.0, 180.0]}},
        'fixed': {'deploy_altitude_m': 300.0},
    }
    path = tmp_path / 'study.yaml'
    path.write_text(json.dumps(document), encoding='utf-8')
    return path


@pytest.mark.parametrize(
    ('controller', 'problem'),
    [
        ('BatchOutOfRange', 'its command was refused: left brake = 1.5 is outside [0, 1]'),
        ('BatchNaN', 'its command was refused: right brake = nan is outside [0, 1]'),
        ('BatchReturnsNone', 'update_batch() returned None, not brakes'),
    ],
)
def test_a_bad_batch_command_is_refused_in_one_line_and_nothing_written(
    tmp_path, capsys, controller, problem
):
    spec = f'dispersion_controllers:{controller}'
    path = small_study(tmp_path, spec)
    out = tmp_path / 'out'
    status = landing_dispersion.main(['--config', str(path), '--out', str(out), '--no-progress'])
    err = capsys.readouterr().err
    assert status == 2
    assert len(err.splitlines()) == 1 and f'controller {spec}: {problem}' in err, err
    assert not out.exists()


def test_landing_dispersion_takes_the_fast_path_to_the_same_landings(tmp_path):
    """The reference controller (its ``batch``, the fast path) gives landings.csv within the
    promised 0.5 m of the same law flown one draw at a time (a subclass without ``batch``),
    the unguided twins the very same."""
    tables = {}
    for name, controller in (
        ('slow', 'dispersion_controllers:OneFlightHoming'),
        ('fast', 'parafoil_sim.guidance.controller:HomingController'),
    ):
        path = small_study(tmp_path, controller)
        args = ['--config', str(path), '--out', str(tmp_path / name), '--no-progress']
        assert landing_dispersion.main(args) == 0
        lines = (tmp_path / name / 'landings.csv').read_text(encoding='utf-8').splitlines()
        header = lines[0].split(',')
        tables[name] = np.array([[float(x) for x in line.split(',')] for line in lines[1:]])
    guided = [header.index('guided_east_m'), header.index('guided_north_m')]
    unguided = [header.index('unguided_east_m'), header.index('unguided_north_m')]
    slow, fast = tables['slow'], tables['fast']
    assert np.hypot(*(fast[:, guided] - slow[:, guided]).T).max() <= LANDING_TOLERANCE_M
    assert np.array_equal(fast[:, unguided], slow[:, unguided])
