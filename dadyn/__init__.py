"""dadyn: transfer learned dynamics models between morphologically similar robots."""


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("dadyn")
    except PackageNotFoundError:  # running from a source tree that is not installed
        return "0.0.0+unknown"


def __getattr__(name: str) -> object:
    """``dadyn.__version__`` (from the package metadata), ``dadyn.Estimator``,
    ``dadyn.Velocity`` and ``dadyn.FusedEstimator``, looked up on first use (``import dadyn``
    stays cheap)."""
    if name == "__version__":
        globals()["__version__"] = value = _version()
        return value
    if name in ("Estimator", "Velocity"):
        from dadyn.export import estimator

        return getattr(estimator, name)
    if name == "FusedEstimator":
        from dadyn.export.fused import FusedEstimator

        return FusedEstimator
    raise AttributeError(f"module 'dadyn' has no attribute {name!r}")
