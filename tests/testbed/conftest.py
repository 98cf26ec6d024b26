"""The throwaway project and its pipeline runner of tests/pipelines, for the test bed's tests."""

from tests.pipelines.conftest import project, run_pipeline  # noqa: F401 - fixtures
