"""The run manifest: resolved config, seeds, package versions, the plugins used (each with its
distribution and version) and git revision."""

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


def _plugin(kind: str, name: str) -> dict[str, str | None]:
    from dadyn.registry import registry

    infos = [i for i in registry(kind).infos() if i.name == name]
    if not infos:
        return {"name": name, "target": None, "distribution": None, "version": None}
    info = infos[0]
    return {
        "name": name,
        "target": info.target,
        "distribution": info.distribution or "(in memory)",
        "version": info.version or None,
    }


def plugins_used(config: dict[str, Any]) -> dict[str, dict[str, str | None]]:
    """Each plugin a resolved ``config`` (as JSON) names, with the module it comes from and
    its distribution and version: ``{"aligner": {"name": "mmd", "target":
    "dadyn_aligners.mmd:MmdAligner", "distribution": "dadyn", "version": "0.1.0"}, ...}``, the
    row sets as ``rows:<set>``. A robot folder names no plugin (``target`` None)."""
    from dadyn.experiment.config import COMPONENT_GROUPS

    out = {
        key: _plugin(kind, str(config[key]["name"]))
        for key, kind in COMPONENT_GROUPS.items()
        if isinstance(config.get(key), dict)
    }
    for i, comp in enumerate(config.get("extra_sources", [])):
        out[f"extra_sources.{i}"] = _plugin("robots", str(comp["name"]))
    for name in str(config.get("rows", "")).split(","):
        if name.strip():
            out[f"rows:{name.strip()}"] = _plugin("rows", name.strip())
    return out


def plugins_changed(
    saved: dict[str, Any] | None, current: dict[str, dict[str, str | None]]
) -> str | None:
    """What differs between the plugins a result was made with (``saved``, its manifest's
    ``plugins``; None for a manifest from before they were recorded) and ``current``, in
    words; None when nothing does."""
    if saved is None:
        return "its manifest does not record the plugins it used"
    changed = []
    for key, now in current.items():
        then = saved.get(key) if isinstance(saved, dict) else None
        if then != now:
            was = "none" if not isinstance(then, dict) else f"{then.get('version')}"
            changed.append(f"{key} {now['name']} {was} → {now.get('version')}")
    return "the plugins changed since it ran: " + ", ".join(changed) if changed else None


def manifest(config: dict[str, Any], *, seed: int, extra: dict[str, Any] | None = None) -> dict:
    """Everything needed to rerun and trust a result."""
    return {
        "created": datetime.now(UTC).isoformat(timespec="seconds"),
        "config": config,
        "seed": seed,
        "versions": versions(),
        "plugins": plugins_used(config),
        "git_revision": git_revision(),
        "platform": platform.platform(),
        **(extra or {}),
    }
