"""The run manifest: resolved config, seeds, package versions and git revision."""

from __future__ import annotations

import platform
import subprocess
import sys
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

PACKAGES = ("dadyn", "torch", "numpy", "pandas", "scikit-learn", "scipy", "pydantic", "numba")


def git_revision(cwd: Path | None = None) -> str | None:
    """The checkout's commit (with ``-dirty`` when it has changes), or None outside git."""
    here = cwd or Path(__file__).resolve().parent
    try:
        rev = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "status", "--porcelain"], cwd=here, capture_output=True, text=True, check=True
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return None
    return rev + ("-dirty" if dirty else "")


def versions() -> dict[str, str | None]:
    """Installed versions of the packages a result depends on."""
    out: dict[str, str | None] = {"python": sys.version.split()[0]}
    for pkg in PACKAGES:
        try:
            out[pkg] = version(pkg)
        except PackageNotFoundError:
            out[pkg] = None
    return out


def manifest(config: dict[str, Any], *, seed: int, extra: dict[str, Any] | None = None) -> dict:
    """Everything needed to rerun and trust a result."""
    return {
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "config": config,
        "seed": seed,
        "versions": versions(),
        "git_revision": git_revision(),
        "platform": platform.platform(),
        **(extra or {}),
    }
