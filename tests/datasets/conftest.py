"""Version fixtures as in kedro-datasets' own test suite."""

import pytest
from kedro.io.core import generate_timestamp


@pytest.fixture(params=[None])
def load_version(request):
    return request.param


@pytest.fixture(params=[None])
def save_version(request):
    return request.param or generate_timestamp()
