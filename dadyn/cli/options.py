"""The options ``dadyn run``, ``compare`` and ``curve`` share, and the one map from flags to
experiment-config keys.

A config flag (:data:`CONFIG_FLAGS`) takes its help and its default from the config's field
(:class:`~dadyn.experiment.config.ExperimentConfig` and its sub-models), read when the help
is shown (:class:`ConfigFlagsCommand`): the config imports torch, which ``import dadyn.cli``
must not. :func:`config_flags` adds every config flag to a command, so a flag added to
:data:`CONFIG_FLAGS` appears on every command that does not set its key per cell.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable, Collection, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, get_type_hints

import typer
from typer.core import TyperCommand, TyperOption

__all__ = [
    "CONFIG_FLAGS",
    "CacheOpt",
    "ConfigFlag",
    "ConfigFlagsCommand",
    "ConfigOpt",
    "ExecutorOpt",
    "OverrideOpt",
    "PresetOpt",
    "PrintConfigOpt",
    "QuietOpt",
    "RayAddressOpt",
    "ScoreAgainstOpt",
    "WorkersOpt",
    "config_field",
    "config_flags",
    "flag_help",
    "flag_values",
]


@dataclass(frozen=True)
class ConfigFlag:
    """A flag that sets one key of the experiment config: its dotted key and its type."""

    key: str
    type: Any


CONFIG_FLAGS: dict[str, ConfigFlag] = {
    "source": ConfigFlag("source.name", list[str]),
    "target": ConfigFlag("target.name", str),
    "aligner": ConfigFlag("aligner.name", str),
    "encoder": ConfigFlag("encoder.name", str),
    "baseline_encoder": ConfigFlag("baseline_encoder.name", str),
    "probe": ConfigFlag("probe.name", str),
    "scaler": ConfigFlag("scaler.name", str),
    "epochs": ConfigFlag("train.epochs", int),
    "seed": ConfigFlag("seed", int),
    "target_minutes": ConfigFlag("target_labels.minutes", float),
    "target_val_minutes": ConfigFlag("target_labels.val_minutes", float),
    "rows": ConfigFlag("rows", str),
}
"""Each config flag by its parameter name (``target_minutes`` is ``--target-minutes``), in
the order the help lists them."""


def config_field(key: str) -> tuple[str | None, object]:
    """The description and the default of the experiment config's dotted ``key``.

    The description is that of the nearest field on the key's path that has one (a
    component's ``name`` is described by the component's field: ``source.name`` by
    ``source``).

    Raises
    ------
    KeyError
        ``key`` is not a key of the config.
    """
    from pydantic import BaseModel

    from dadyn.experiment.config import ExperimentConfig

    value: object = ExperimentConfig()
    description: str | None = None
    for part in key.split("."):
        fields = type(value).model_fields if isinstance(value, BaseModel) else {}
        if part not in fields:
            raise KeyError(f"{key!r} is not a key of the experiment config")
        description = fields[part].description or description
        value = getattr(value, part)
    return description, value


def flag_help(name: str, *, with_default: bool = True) -> str:
    """The help of the config flag ``name``: its field's description, and the config's
    default (``with_default``; a command that gives the flag a default of its own shows
    that one instead)."""
    key = CONFIG_FLAGS[name].key
    description, default = config_field(key)
    text = description or f"the config's {key}"
    text = text[0].upper() + text[1:]
    return f"{text} (default: {default}; config key {key})." if with_default else f"{text}."


def flag_values(name: str, value: object) -> dict[str, object]:
    """The config keys the flag ``name`` sets to ``value`` (None: not given): its key, and
    for ``--source`` the further sources too, one per ``--source`` after the first
    (``extra_sources``; none for a single ``--source``)."""
    key = CONFIG_FLAGS[name].key
    if name != "source" or not value:
        return {key: value}
    first, *more = value  # type: ignore[misc]
    return {key: first, "extra_sources": [{"name": n} for n in more]}


def config_flags(
    *, exclude: Collection[str] = (), defaults: Mapping[str, object] | None = None
) -> Callable[[Callable[..., None]], Callable[..., None]]:
    """Give a command every config flag but ``exclude``, ahead of its own options.

    The command takes a ``flags`` parameter instead: each flag's config key and value, None
    for a flag not given (:func:`dadyn.config_file.experiment_config_data`). ``defaults``
    gives some flags a default of the command's own (``curve``'s rows). Register the command
    with ``cls=ConfigFlagsCommand`` so that its help shows the config's descriptions.
    """
    given = dict(defaults or {})
    unknown = (set(exclude) | given.keys()) - CONFIG_FLAGS.keys()
    if unknown:
        raise KeyError(f"not config flags: {', '.join(sorted(unknown))}")
    names = [name for name in CONFIG_FLAGS if name not in exclude]

    def wrap(command: Callable[..., None]) -> Callable[..., None]:
        own = inspect.signature(command)
        hints = get_type_hints(command, include_extras=True)
        added = [
            inspect.Parameter(
                name,
                inspect.Parameter.KEYWORD_ONLY,
                default=given.get(name),
                annotation=Annotated[CONFIG_FLAGS[name].type | None, typer.Option()],
            )
            for name in names
        ]
        kept = [
            p.replace(kind=inspect.Parameter.KEYWORD_ONLY, annotation=hints[p.name])
            for p in own.parameters.values()
            if p.name != "flags"
        ]

        @functools.wraps(command)
        def with_flags(**kwargs: Any) -> None:
            flags: dict[str, object] = {}
            for name in names:
                flags.update(flag_values(name, kwargs.pop(name)))
            command(flags=flags, **kwargs)

        params = [*added, *kept]
        with_flags.__signature__ = own.replace(parameters=params)  # type: ignore[attr-defined]
        with_flags.__annotations__ = {p.name: p.annotation for p in params}
        return with_flags

    return wrap


class ConfigFlagsCommand(TyperCommand):
    """A command whose config flags' help (:func:`flag_help`) is filled in when its help is
    shown, so that only ``--help`` imports the config."""

    def format_help(self, ctx: typer.Context, formatter: Any) -> None:
        for param in self.params:
            if isinstance(param, TyperOption) and param.name in CONFIG_FLAGS and not param.help:
                param.help = flag_help(param.name, with_default=param.default is None)
        super().format_help(ctx, formatter)


ConfigOpt = Annotated[
    Path | None, typer.Option("--config", help="Experiment config (TOML, JSON or YAML).")
]
PresetOpt = Annotated[
    str | None,
    typer.Option(
        help="A named, complete configuration to start from (a dadyn.presets plugin: paper, "
        "the default; recommended, the best measured); --config, the flags and -o apply on "
        "top. dadyn plugins show NAME says what one sets."
    ),
]
OverrideOpt = Annotated[
    list[str] | None,
    typer.Option(
        "-o",
        "--override",
        help="key=value on the experiment config (-o train.batch_size=128), or a plugin's "
        "parameter by group and name, on each component that is that plugin "
        "(-o aligners.mmd.sigma=0.5, -o encoders.gru.hidden=64); values in YAML; repeatable.",
    ),
]
CacheOpt = Annotated[
    Path | None,
    typer.Option(
        help="Simulated-data cache of the simulated robots (default $DADYN_CACHE_DIR/sim, "
        "else ~/.cache/dadyn/sim); the same as -o source.params.cache_dir=... for each."
    ),
]
QuietOpt = Annotated[bool, typer.Option(help="No progress bars.")]
ScoreAgainstOpt = Annotated[
    str,
    typer.Option(
        help="What the printed table, paired statistics, sensitivity, selection ρ and curve "
        "rank by: labels (the paper's), clean (labels of a perfect camera: clean_* columns) "
        "or truth (true_* columns). Every yardstick the test recordings have is saved."
    ),
]
PrintConfigOpt = Annotated[
    bool,
    typer.Option(
        "--print-config",
        help="Print the resolved experiment config (YAML, which --config reads; a grid's "
        "first cell's) and exit.",
    ),
]
ExecutorOpt = Annotated[
    str,
    typer.Option(
        help="What runs the cells: local (this machine: a spawned process pool, or this "
        "process for one worker) or ray (a local Ray instance of --workers CPUs, or the "
        "cluster at --ray-address; pip install 'dadyn\\[ray]'). See docs/compare.md."
    ),
]
WorkersOpt = Annotated[
    int | None,
    typer.Option(
        help="Cells run at once (default: one per CPU core; with --ray-address, the cluster's "
        "CPUs)."
    ),
]
RayAddressOpt = Annotated[
    str | None,
    typer.Option(
        help="HOST:PORT of a running Ray cluster's head (`ray start --head`) to run the cells "
        "on, with --executor ray."
    ),
]
