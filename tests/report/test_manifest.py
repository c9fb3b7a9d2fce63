"""The manifest names every plugin a run used, with its distribution and version, and says
what changed between two such records."""

from __future__ import annotations

import copy

from dadyn.experiment import ExperimentConfig, resolve_config
from dadyn.registry import registry
from dadyn.report.manifest import manifest, plugins_changed, plugins_used


def _config() -> dict:
    return resolve_config(ExperimentConfig(rows="paper,baselines")).model_dump(mode="json")


def test_every_plugin_of_the_config_is_recorded_with_its_distribution() -> None:
    used = plugins_used(_config())
    assert set(used) == {
        "source",
        "target",
        "encoder",
        "baseline_encoder",
        "aligner",
        "probe",
        "scaler",
        "rows:paper",
        "rows:baselines",
    }
    info = next(i for i in registry("aligners").infos() if i.name == "mmd")
    assert used["aligner"] == {
        "name": "mmd",
        "target": info.target,
        "distribution": info.distribution,
        "version": info.version,
    }
    assert manifest(_config(), seed=0)["plugins"] == used


def test_a_changed_version_or_module_is_said_and_an_unchanged_record_is_not() -> None:
    used = plugins_used(_config())
    assert plugins_changed(copy.deepcopy(used), used) is None
    older = copy.deepcopy(used)
    older["aligner"]["version"] = "0.0.1"
    older["scaler"]["target"] = "elsewhere:Scaler"
    message = plugins_changed(older, used)
    assert message is not None and message.startswith("the plugins changed since it ran: ")
    assert f"aligner mmd 0.0.1 → {used['aligner']['version']}" in message
    assert "scaler zscore" in message
    assert plugins_changed(None, used) == "its manifest does not record the plugins it used"
