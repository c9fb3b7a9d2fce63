"""The experiment's config: each component a plugin by name, validated against its ``Config``."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import BaseModel, Field, model_validator

from dadyn.data.windows import WindowConfig
from dadyn.folder_robot import validate_robot_params
from dadyn.plugin import CONFIG_RULES
from dadyn.registry import PluginConfigError, UnknownPluginError, registry
from dadyn.train import TrainConfig


class Component(BaseModel):
    """A plugin by name, with its parameters (validated against its ``Config``)."""

    model_config = CONFIG_RULES

    name: str
    params: dict[str, Any] = Field(default_factory=dict)


PAPER_REGRESSOR = Component(name="cnn", params={"dense": False})
"""The paper's supervised regressor's encoder: Conv1d, max-pooling, the flattened map."""


class TargetLabels(BaseModel):
    """How much of the target's labels the run may use (:func:`dadyn.data.windows.label_budget`)."""

    model_config = CONFIG_RULES

    minutes: float | None = Field(
        default=None,
        ge=0,
        description="labelled minutes of the target's training recordings (None: all; 0: "
        "zero-shot); the rest of its training windows stay in the run unlabelled",
    )
    val_minutes: float | None = Field(
        default=None, ge=0, description="labelled minutes of its validation recordings (None: all)"
    )


class HeadConfig(BaseModel):
    """What the rows' outputs are made of beyond their models (:mod:`dadyn.experiment.yaw_rate`)."""

    model_config = CONFIG_RULES

    wz_from: Literal["model", "gyro-residual", "gyro"] = Field(
        default="model",
        description="the rows' yaw rate: from the model (the paper's), the window's last "
        "gyro_z plus a learned residual (gyro-residual), or the gyro unchanged (gyro)",
    )


class ExperimentConfig(BaseModel):
    """Everything that fixes a run (with the seed)."""

    model_config = CONFIG_RULES

    source: Component = Component(name="ucat")
    target: Component = Component(name="microcat")
    encoder: Component = Component(name="cnn")
    baseline_encoder: Component = Field(
        default=PAPER_REGRESSOR,
        description="the supervised baselines' encoder, followed by one linear layer to "
        "(vx, vy, wz); by default the paper's regressor",
    )
    aligner: Component = Component(name="mmd")
    probe: Component = Component(name="linear")
    window: WindowConfig = WindowConfig()
    scaler: Component = Field(
        default=Component(name="zscore"),
        description="what the models see of each robot's features and labels (a "
        "dadyn.scalers plugin): by default each robot standardised by its own statistics",
    )
    train: TrainConfig = TrainConfig()
    hidden: int = Field(default=128, gt=0, description="decoder and dynamics-head width")
    head: HeadConfig = HeadConfig()
    calibration: Literal["none", "split", "weighted"] = Field(
        default="none",
        description="label-free calibration of the rows' predictive std: none; split "
        "(conformal on the source's validation windows); weighted (those scores reweighted "
        "by the target/source density ratio of a domain classifier, no target label read)",
    )
    calibration_level: float = Field(
        default=0.9,
        gt=0,
        lt=1,
        description="the central interval level the calibrated std is scaled to cover",
    )
    target_labels: TargetLabels = TargetLabels()
    rows: str = Field(
        default="paper",
        description="the table's rows: a row set (dadyn.rows plugin: paper, few-shot, "
        "baselines, all) or several joined by commas, e.g. paper,baselines",
    )
    seed: int = Field(default=0, ge=0)

    @model_validator(mode="before")
    @classmethod
    def _legacy_scaling(cls, data: Any) -> Any:
        """Read the configs of runs written before the scaler component (``scaling``,
        ``label_scale``); a config that gives both forms is refused."""
        if not isinstance(data, dict) or not _LEGACY.keys() & data.keys():
            return data
        if "scaler" in data:
            raise ValueError(
                "'scaling' and 'label_scale' were replaced by the scaler component: drop them "
                "and give --scaler (or scaler.name): pooled for scaling=pooled, similarity with "
                "scaler.params.standardise=per-robot for label_scale=fin-tip"
            )
        data = dict(data)
        old = tuple(data.pop(k, default) for k, default in _LEGACY.items())
        if old not in _LEGACY_SCALERS:
            raise ValueError(f"scaling={old[0]!r} with label_scale={old[1]!r} has no scaler")
        data["scaler"] = _LEGACY_SCALERS[old]
        return data


_LEGACY = {"scaling": "per-robot", "label_scale": "si"}
_LEGACY_SCALERS: dict[tuple[object, object], dict[str, Any]] = {
    ("per-robot", "si"): {"name": "zscore"},
    ("pooled", "si"): {"name": "pooled"},
    ("per-robot", "fin-tip"): {"name": "similarity", "params": {"standardise": "per-robot"}},
}


COMPONENT_GROUPS: dict[str, str] = {
    "source": "robots",
    "target": "robots",
    "encoder": "encoders",
    "baseline_encoder": "encoders",
    "aligner": "aligners",
    "probe": "probes",
    "scaler": "scalers",
}
"""Each component of the config and the plugin group it names."""
_SHARED_GROUP = {"baseline_encoder"}
"""Components whose unknown-plugin error is prefixed with their key: they share a group with
a component the user names more often (``encoder``)."""


def _validate(key: str, comp: Component) -> Any:
    group = COMPONENT_GROUPS[key]
    if group == "robots":
        return validate_robot_params(comp.name, comp.params, loc=key)
    try:
        return registry(group).validate_params(comp.name, comp.params, loc=key)
    except UnknownPluginError as exc:
        if key in _SHARED_GROUP:
            raise UnknownPluginError(f"{key}: {exc}") from exc
        raise


def resolve_config(config: ExperimentConfig) -> ExperimentConfig:
    """Validate each component's params against its plugin; fill in the plugins' defaults.

    Idempotent: a resolved config resolves to itself.

    Raises
    ------
    PluginConfigError
        Listing every bad parameter as ``<component>.params.<field>: <message>``.
    PluginError
        An unknown or broken plugin (``baseline_encoder: unknown encoders plugin 'x'; ...``
        for the baselines' encoder).
    """
    resolved: dict[str, Component] = {}
    errors: list[str] = []
    for key in COMPONENT_GROUPS:
        comp: Component = getattr(config, key)
        try:
            cfg = _validate(key, comp)
        except PluginConfigError as exc:
            lines = str(exc).splitlines()
            errors += [ln.strip() for ln in lines[1:]] or [lines[0].partition(": ")[2]]
            continue
        resolved[key] = Component(name=comp.name, params=cfg.model_dump(mode="json"))
    if len(errors) == 1:
        raise PluginConfigError(f"invalid experiment config: {errors[0]}")
    if errors:
        raise PluginConfigError("invalid experiment config:\n  " + "\n  ".join(errors))
    from dadyn.experiment.row_set import resolve_rows

    resolve_rows(config.rows)
    return config.model_copy(update=resolved)
