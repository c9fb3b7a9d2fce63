"""Where dadyn keeps what outlives a command: ``$DADYN_CACHE_DIR``, else ``~/.cache/dadyn``
(the simulated-data cache under ``sim/``, saved tracebacks under ``tracebacks/``)."""

from __future__ import annotations

import os
from pathlib import Path

CACHE_ENV = "DADYN_CACHE_DIR"
"""The environment variable that moves dadyn's cache folder."""


def cache_home() -> Path:
    """``$DADYN_CACHE_DIR``, or ``~/.cache/dadyn``."""
    env = os.environ.get(CACHE_ENV)
    return Path(env).expanduser() if env else Path.home() / ".cache" / "dadyn"
