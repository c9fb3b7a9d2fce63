"""The method tests' toy two-robot data, for the commands that train on it."""

from __future__ import annotations

from tests.method.conftest import data_dirs, toy_data, toy_recordings

__all__ = ["data_dirs", "toy_data", "toy_recordings"]
