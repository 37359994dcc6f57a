"""The recorder's settings table against what ships: config/recorder.yaml, docs, descriptors.

No ROS graph. The values the table must hold are written here from the contract
(interfaces.md, docs/recorder.md), not read from the table.
"""

import inspect

from paths import REPO
import pytest
from rcl_interfaces.msg import ParameterType
import yaml

from parafoil_sim import topics
from parafoil_sim.recorder import settings
from parafoil_sim.recorder.mcap_file import McapRecording
from parafoil_sim.recorder.recorder_node import descriptor, ros_default

CONFIG = REPO / 'config' / 'recorder.yaml'
REGENERATE = (
    "python -c 'from parafoil_sim.recorder.settings import recorder_yaml; "
    'print(recorder_yaml(), end="")\' > config/recorder.yaml'
)


def test_the_shipped_params_file_is_the_table():
    assert CONFIG.read_text() == settings.recorder_yaml(), f'regenerate it: {REGENERATE}'


def test_the_params_file_sets_the_documented_defaults():
    values = yaml.safe_load(CONFIG.read_text())['/**']['ros__parameters']
    assert values == {
        'output_dir': 'logs',
        'file_prefix': 'parafoil',
        'compression': 'zstd',
        'flush_period_s': 0.5,
        'fsync': True,
        'chunk_size_bytes': 1048576,
        'history_depth': 1000,
    }
    assert values == {s.name: ros_default(s) for s in settings.SETTINGS if s.in_yaml}


def test_the_default_topics_are_the_contract():
    assert settings.TOPICS.default == tuple(t.name for t in topics.recorded())
    assert settings.TYPES.default == tuple(t.type_name for t in topics.recorded())
    assert settings.TRANSIENT_LOCAL_TOPICS.default == ('phase',)


def test_the_docs_table_is_the_table():
    assert settings.markdown_table() in (REPO / 'docs' / 'recorder.md').read_text()


def test_every_parameter_is_described_read_only_with_its_type():
    kinds = {
        'topics': ParameterType.PARAMETER_STRING_ARRAY,
        'types': ParameterType.PARAMETER_STRING_ARRAY,
        'transient_local_topics': ParameterType.PARAMETER_STRING_ARRAY,
        'output_dir': ParameterType.PARAMETER_STRING,
        'file_prefix': ParameterType.PARAMETER_STRING,
        'compression': ParameterType.PARAMETER_STRING,
        'flush_period_s': ParameterType.PARAMETER_DOUBLE,
        'fsync': ParameterType.PARAMETER_BOOL,
        'chunk_size_bytes': ParameterType.PARAMETER_INTEGER,
        'history_depth': ParameterType.PARAMETER_INTEGER,
    }
    assert [s.name for s in settings.SETTINGS] == list(kinds)
    for setting in settings.SETTINGS:
        d = descriptor(setting)
        assert (d.name, d.type, d.read_only) == (setting.name, kinds[setting.name], True)
        assert d.description.startswith(setting.description)
    assert descriptor(settings.FLUSH_PERIOD_S).description.endswith(', s')
    assert descriptor(settings.FLUSH_PERIOD_S).additional_constraints == 'allowed [0.01, 1] s'
    assert descriptor(settings.COMPRESSION).additional_constraints == ('allowed zstd, lz4 or none')


@pytest.mark.parametrize(
    ('setting', 'value', 'words'),
    [
        (settings.FLUSH_PERIOD_S, 5.0, "'flush_period_s' = 5 s is outside [0.01, 1] s"),
        (settings.FLUSH_PERIOD_S, 0.0099, 'outside [0.01, 1] s'),
        (settings.FLUSH_PERIOD_S, float('nan'), "'flush_period_s' = nan s is outside"),
        (settings.CHUNK_SIZE_BYTES, 1023, 'outside [1024, 1073741824] bytes'),
        (settings.HISTORY_DEPTH, 0, "'history_depth' = 0 messages is outside [1, 1000000]"),
        (settings.COMPRESSION, 'brotli', "unknown value 'brotli' (choose zstd, lz4 or none)"),
        (settings.OUTPUT_DIR, ' ', "parameter 'output_dir' is empty"),
    ],
)
def test_a_value_outside_the_table_is_refused_by_name(setting, value, words):
    with pytest.raises(settings.SettingError, match=None) as error:
        setting.check(value)
    assert words in str(error.value)


@pytest.mark.parametrize(
    ('setting', 'value'),
    [
        (settings.FLUSH_PERIOD_S, 0.01),
        (settings.FLUSH_PERIOD_S, 1.0),
        (settings.CHUNK_SIZE_BYTES, 1 << 30),
        (settings.HISTORY_DEPTH, 1),
        (settings.COMPRESSION, 'none'),
        (settings.TRANSIENT_LOCAL_TOPICS, ()),
    ],
)
def test_the_bounds_are_closed(setting, value):
    assert setting.check(value) == value


def test_the_writer_states_no_default_of_a_setting():
    signature = inspect.signature(McapRecording)
    for name in ('compression', 'chunk_size', 'fsync'):
        assert signature.parameters[name].default is inspect.Parameter.empty, name
