"""dadyn: transfer learned dynamics models between morphologically similar robots."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("dadyn")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"
