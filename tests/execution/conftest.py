"""The toy robots' data folders, as the compare tests write them."""

from tests.compare.conftest import data_dirs

__all__ = ["data_dirs"]
