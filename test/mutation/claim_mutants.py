# ruff: noqa: E501  (snippets are exact source lines)
"""The mutants of the accuracy claims (`run_mutants.py --claims`, docs/testing.md).

Each row is a plausible bug (a wrong constant, alpha for alpha / 2, an order statistic one
rank off) that moves a number the README or docs/ state an accuracy for, by more than that
accuracy and less than the tolerance the backing test used to allow. Each runs against the
tests that back its claim only (CLAIM_TESTS), not the model tests of mutants.py.
"""

from mutants import _m

TEL = 'model/geodesy.py'
STA = 'loads/statistics.py'
SES = 'model/stepper.py'
MSG = 'node/telemetry_messages.py'

FIX_TEST = 'test/sensors/test_telemetry.py::test_fix_is_deploy_point_plus_track_and_wind_drift'
LOADS = 'test/loads/test_design_loads.py'

CLAIM_MUTANTS = (
    _m(
        'fix-latitude-prime-vertical-radius',
        TEL,
        'DEG_PER_RAD * (north_m / (meridian_m + altitude_m))',
        'DEG_PER_RAD * (north_m / (prime_m + altitude_m))',
        'latitude from the prime-vertical radius, not the meridian radius: 0.4 m off (issue 17)',
    ),
    _m(
        'fix-radius-without-altitude',
        TEL,
        'DEG_PER_RAD * (north_m / (meridian_m + altitude_m))',
        'DEG_PER_RAD * (north_m / meridian_m)',
        'latitude on the ellipsoid, the 530 m altitude left out of the radius: 22 mm off',
    ),
    _m(
        'exceedance-lower-end-at-alpha',
        STA,
        'low = 0.0 if x == 0 else float(stats.beta.ppf(0.5 * alpha, x, n - x + 1))',
        'low = 0.0 if x == 0 else float(stats.beta.ppf(alpha, x, n - x + 1))',
        'Clopper-Pearson lower end at alpha instead of alpha / 2 (issue 17)',
    ),
    _m(
        'bootstrap-cdf-one-rank-off',
        STA,
        'return float(stats.binom.sf(k - 1, n, j / n))',
        'return float(stats.binom.sf(k, n, j / n))',
        'exact bootstrap P(Bin(N, j/N) > k) for >= k: percentile intervals one rank high',
    ),
    _m(
        'percentile-lower-end-at-alpha',
        STA,
        'low = _smallest_rank(bootstrap_cdf, 0.5 * alpha, n)',
        'low = _smallest_rank(bootstrap_cdf, alpha, n)',
        'percentile interval lower end at the 5 % point of the bootstrap, not 2.5 %',
    ),
    _m(
        'tolerance-rank-one-off',
        STA,
        'return _smallest_rank(lambda k: float(stats.binom.cdf(k - 1, n, coverage)), confidence, n)',
        'return _smallest_rank(lambda k: float(stats.binom.cdf(k, n, coverage)), confidence, n)',
        '95/95 bound one order statistic low (P(Bin <= k) for P(Bin < k))',
    ),
    _m(
        'node-glide-step-5x',
        SES,
        'GLIDE_STEP_S = 2e-2',
        'GLIDE_STEP_S = 1e-1',
        "the node's glide step 100 ms, not 20 ms: the published path angle 5e-6 off",
    ),
    _m(
        'gyro-roll-yaw-sign',
        MSG,
        'g.x, g.y, g.z = sensors.gyro_radps',
        'g.x, g.y, g.z = -sensors.gyro_radps[0], sensors.gyro_radps[1], -sensors.gyro_radps[2]',
        "imu's roll and yaw rates with their signs flipped: every other test passed (issue 28)",
    ),
)

#: The tests that back each claim (pytest node ids).
CLAIM_TESTS = {
    'fix-latitude-prime-vertical-radius': (FIX_TEST,),
    'fix-radius-without-altitude': (FIX_TEST,),
    'exceedance-lower-end-at-alpha': (
        f'{LOADS}::test_exceedance_interval_is_the_exact_clopper_pearson_interval',
    ),
    'bootstrap-cdf-one-rank-off': (
        f'{LOADS}::test_percentile_and_its_interval_are_their_order_statistic_definitions',
    ),
    'percentile-lower-end-at-alpha': (
        f'{LOADS}::test_percentile_and_its_interval_are_their_order_statistic_definitions',
    ),
    'tolerance-rank-one-off': (
        f'{LOADS}::test_tolerance_rank_is_its_definition_in_exact_arithmetic',
    ),
    'node-glide-step-5x': (
        'test/node/test_node_session.py::test_ticks_follow_the_offline_trajectory_at_irregular_wall_times',
    ),
    'gyro-roll-yaw-sign': (
        'test/node/test_node_gyro.py::test_the_gyro_is_the_rate_of_the_published_orientation',
    ),
}
