"""The experiment's config: each component a plugin by name, validated against its ``Config``."""

from __future__ import annotations

from typing import Any, Literal

from pydantic import (
    BaseModel,
    Field,
    SerializerFunctionWrapHandler,
    model_serializer,
    model_validator,
)

from dadyn.data.window_config import WindowConfig
from dadyn.errors import DadynError
from dadyn.plugin import CONFIG_RULES
from dadyn.registry import PluginConfigError, UnknownPluginError, registry
from dadyn.train_config import TrainConfig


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

    source: Component = Field(
        default=Component(name="ucat"),
        description="the robot whose labels train the models: a dadyn.robots plugin, a robot "
        "folder (robot.toml and recordings) or the twin of either (twin:REF); --source given "
        "again names one more source robot each time (extra_sources)",
    )
    extra_sources: list[Component] = Field(
        default_factory=list,
        description="more source robots beside source, each named as source is: every row "
        "that trains on the source trains on all of them, each robot with its own scaling and "
        "its own autoencoder decoder (left out of the config when empty)",
    )
    target: Component = Field(
        default=Component(name="microcat"),
        description="the robot the models are transferred to and scored on: a dadyn.robots "
        "plugin, a robot folder or the twin of either (twin:REF)",
    )
    encoder: Component = Field(
        default=Component(name="cnn"),
        description="the autoencoder's encoder of the windows (a dadyn.encoders plugin)",
    )
    baseline_encoder: Component = Field(
        default=PAPER_REGRESSOR,
        description="the supervised baselines' encoder, followed by one linear layer to "
        "(vx, vy, wz); by default the paper's regressor",
    )
    aligner: Component = Field(
        default=Component(name="mmd"),
        description="what aligns the two robots' latents in training (a dadyn.aligners "
        "plugin; none: no alignment)",
    )
    probe: Component = Field(
        default=Component(name="linear"),
        description="the read-out from the latents to (vx, vy, wz) (a dadyn.probes plugin)",
    )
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
    seed: int = Field(
        default=0,
        ge=0,
        description="the seed of the run: initial weights, batch order, label budgets",
    )

    @property
    def sources(self) -> list[Component]:
        """Every source robot: ``source``, then ``extra_sources``."""
        return [self.source, *self.extra_sources]

    @model_serializer(mode="wrap")
    def _one_source_as_before(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        """Leave ``extra_sources`` out while it is empty, so that a one-source config dumps
        (``config.json``, run-folder names, compare cells, checkpoints) as before the key."""
        out: dict[str, Any] = handler(self)
        if not self.extra_sources:
            out.pop("extra_sources", None)
        return out

    @model_validator(mode="after")
    def _distinct_sources(self) -> ExperimentConfig:
        """Refuse source robots that cannot train together (:func:`source_problem`)."""
        problem = source_problem(self)
        if problem is not None:
            raise ValueError(problem)
        return self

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


def _source_key(index: int) -> str:
    """The config key of source robot ``index`` (0: ``source``)."""
    return "source" if index == 0 else f"extra_sources.{index - 1}"


def source_problem(config: ExperimentConfig) -> str | None:
    """Why ``config``'s source robots cannot train together (None: they can): a robot named
    twice among them, or, with several, one that is the target (same name and parameters),
    whose labels would reach the rows that must not see the target's."""
    sources = config.sources
    for i, comp in enumerate(sources):
        first = sources.index(comp)
        if first < i:
            return (
                f"{_source_key(i)} ({comp.name!r}) is the robot {_source_key(first)} already "
                "names: give each source robot once"
            )
    if len(sources) > 1 and config.target in sources:
        i = sources.index(config.target)
        return (
            f"{_source_key(i)} ({config.target.name!r}) is the target robot: with several "
            "sources none may be the target (its labels would train the label-free rows); drop "
            "it, or give it other data (e.g. its twin, twin:REF)"
        )
    return None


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
    group = COMPONENT_GROUPS.get(key, "robots")
    if group == "robots":
        from dadyn.folder_robot import validate_robot_params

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
    DadynError
        Source robots that are the same once their defaults are filled in
        (:func:`source_problem`).
    """
    resolved: dict[str, Component] = {}
    errors: list[str] = []
    keyed = [(key, getattr(config, key)) for key in COMPONENT_GROUPS]
    keyed += [(_source_key(i + 1), comp) for i, comp in enumerate(config.extra_sources)]
    for key, comp in keyed:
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
    extras = [resolved.pop(_source_key(i + 1)) for i in range(len(config.extra_sources))]
    out = config.model_copy(update={**resolved, "extra_sources": extras})
    problem = source_problem(out)
    if problem is not None:
        raise DadynError(f"invalid experiment config: {problem}")
    return out
