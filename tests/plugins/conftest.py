"""The method tests' toy two-robot data, and one torch thread for the plugins' tests."""

from tests.method.conftest import toy_data, toy_recordings

__all__ = ["toy_data", "toy_recordings"]
