"""dadyn: transfer learned dynamics models between morphologically similar robots."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("dadyn")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+unknown"


def __getattr__(name: str) -> object:
    """``dadyn.Estimator`` and ``dadyn.Velocity``, imported on first use (``import dadyn``
    stays cheap)."""
    if name in ("Estimator", "Velocity"):
        from dadyn.export import estimator

        return getattr(estimator, name)
    raise AttributeError(f"module 'dadyn' has no attribute {name!r}")
