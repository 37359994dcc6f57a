"""Cross-distribution tests: executables of two venvs on one localhost graph.

Run by `make test-cross`, which builds both venvs and passes their bin/ directories as
JAZZY_BIN and KILTED_BIN; `make test` does not collect this directory (--ignore). The domain
settings come from test/conftest.py, and every process is started with only PATH and them.
"""

import os
from pathlib import Path

import pytest


def venv_bin(variable: str) -> Path:
    value = os.environ.get(variable)
    if not value:
        pytest.skip(f'{variable} is not set: run make test-cross', allow_module_level=True)
    path = Path(value)
    assert (path / 'opening_node').is_file(), f'{variable}={value} holds no opening_node'
    return path


@pytest.fixture(scope='session')
def jazzy_bin() -> Path:
    return venv_bin('JAZZY_BIN')


@pytest.fixture(scope='session')
def kilted_bin() -> Path:
    return venv_bin('KILTED_BIN')


@pytest.fixture
def bare_env() -> dict[str, str]:
    """Only PATH and this session's domain settings: each executable finds its own venv."""
    env = {'PATH': '/usr/local/bin:/usr/bin:/bin'}
    for name in ('ROS_DOMAIN_ID', 'ROS_AUTOMATIC_DISCOVERY_RANGE'):
        env[name] = os.environ[name]
    return env
