"""The default name of a run folder: the robots, aligner, encoder and seed, then what differs
from the paper's configuration, so that two configurations never share a folder.

``ucat-to-microcat-mmd-cnn-seed0`` is the paper's run; ``dadyn run --scaler similarity
--epochs 2`` writes ``ucat-to-microcat-mmd-cnn-seed0-similarity-epochs2``; a run with several
sources names them all, joined by ``+`` (``ucat+microcat-twin-to-microcat-mmd-cnn-seed0``).
Each setting that differs from the paper's (after every plugin's defaults are filled in) adds
one readable part;
where a part cannot be read back to its value (a list, a long value, characters a folder name
should not hold) or the parts grow long, a short hash of all of them stands in for the
unreadable rest. Settings that do not change the results (the cache folder) are left out.
"""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Iterator, Mapping, Sequence
from typing import Any

from dadyn.experiment.config import (
    COMPONENT_GROUPS,
    Component,
    ExperimentConfig,
    resolve_config,
)

__all__ = ["config_differences", "default_run_name"]

_IGNORED = frozenset({"cache_dir"})
"""Leaf keys that say where data are kept, not what is computed."""

_NAMED = frozenset({"source.name", "target.name", "aligner.name", "encoder.name", "seed"})
"""Keys the name's fixed part already says."""

MAX_SUFFIX = 80
"""The longest readable suffix; past it the rest is a hash."""

_SAFE = re.compile(r"[A-Za-z0-9._+-]+")

_COMPONENTS = tuple(COMPONENT_GROUPS)


def _leaves(data: Mapping[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    for key, value in data.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping) and value:
            yield from _leaves(value, f"{dotted}.")
        else:
            yield dotted, value


def _paper(config: ExperimentConfig) -> ExperimentConfig:
    """The paper's configuration with the run's plugins: each component the paper's where
    the run names the paper's plugin, else the run's plugin with its own defaults."""
    paper = ExperimentConfig()
    components = {}
    for key in _COMPONENTS:
        own, default = getattr(config, key), getattr(paper, key)
        components[key] = default if own.name == default.name else Component(name=own.name)
    return resolve_config(paper.model_copy(update={**components, "seed": config.seed}))


def _extra_source_differences(config: ExperimentConfig) -> dict[str, Any]:
    """Each further source's parameters that differ from its plugin's defaults, keyed
    ``extra_sources.<i>.params.<key>`` (their names are the fixed part's)."""
    out: dict[str, Any] = {}
    for i, comp in enumerate(config.extra_sources):
        alone = ExperimentConfig(source=Component(name=comp.name), target=config.target)
        defaults = dict(_leaves(resolve_config(alone).source.params))
        out.update(
            (key, value)
            for key, value in _leaves(comp.params, f"extra_sources.{i}.params.")
            if key.rsplit(".", 1)[-1] not in _IGNORED
            and defaults.get(key.split(".params.", 1)[1], object()) != value
        )
    return out


def config_differences(config: ExperimentConfig) -> dict[str, Any]:
    """The settings of a resolved ``config`` that differ from the paper's, as dotted keys:
    a component's plugin where it is not the paper's (``scaler.name``), then each setting
    that differs from the paper's or, for another plugin, from that plugin's defaults, then
    each further source's parameters that differ from its plugin's defaults."""
    paper = dict(_leaves(_paper(config).model_dump(mode="json")))
    own = dict(_leaves(config.model_dump(mode="json")))
    own.pop("extra_sources", None)
    defaults = ExperimentConfig()
    differences = {
        f"{key}.name": getattr(config, key).name
        for key in _COMPONENTS
        if getattr(config, key).name != getattr(defaults, key).name
    }
    differences.update(
        (key, value)
        for key, value in own.items()
        if key.rsplit(".", 1)[-1] not in _IGNORED
        and not key.endswith(".name")
        and paper.get(key, object()) != value
    )
    differences.update(_extra_source_differences(config))
    return {key: value for key, value in differences.items() if key not in _NAMED}


def _part(key: str, value: Any) -> str | None:
    """A readable name part for one setting, or None where it would not read back."""
    last = key.rsplit(".", 1)[-1]
    if isinstance(value, bool):
        return last if value else f"no-{last}"
    if isinstance(value, float):
        return f"{last}{int(value) if value.is_integer() else repr(value)}"
    if isinstance(value, int):
        return f"{last}{value}"
    if isinstance(value, str) and len(value) <= 24:
        text = value.replace(",", "+")
        if not _SAFE.fullmatch(text):
            return None
        if last != "name":
            return f"{last}-{text}"
        component = key.split(".", 1)[0]
        return text if component == "scaler" else f"{component}-{text}"
    return None


def default_run_name(config: ExperimentConfig, source: str | Sequence[str], target: str) -> str:
    """The default run-folder name of a resolved ``config`` between robots shown as
    ``source`` (one name per source robot; a single name for a run with one) and
    ``target``: the paper's fixed part, then one part per setting that differs from the
    paper's (a hash where they would not read back).

    Raises
    ------
    ValueError
        Not one display name per source robot of ``config``.
    """
    names = [source] if isinstance(source, str) else list(source)
    if len(names) != len(config.sources):
        raise ValueError(
            f"default_run_name: the config has {len(config.sources)} source robot(s) and "
            f"{len(names)} display name(s) were given ({names}); give one per source"
        )
    fixed = f"{'+'.join(names)}-to-{target}"
    base = f"{fixed}-{config.aligner.name}-{config.encoder.name}-seed{config.seed}"
    differences = config_differences(config)
    parts, unreadable = [], False
    for key, value in differences.items():
        part = _part(key, value)
        if part is None or len("-".join([*parts, part])) > MAX_SUFFIX:
            unreadable = True
            continue
        parts.append(part)
    if unreadable:
        digest = hashlib.sha256(
            json.dumps(differences, sort_keys=True, default=str).encode()
        ).hexdigest()
        parts.append(digest[:8])
    return "-".join([base, *parts])
