"""An export's metadata: ``FILE.json`` beside the model, and the same JSON inside the graph.

The sidecar tells a user (or a robot's launch file) what the model reads; the copy embedded in
the graph (ONNX ``metadata_props``, TorchScript extra file) is what a loader checks the sidecar
against, so a sidecar edited to disagree with its graph is refused. The sidecar alone also holds
the model file's SHA-256 (``model_sha256``; a graph cannot hold its own hash), which a loader
checks before it reads the graph, so a model file changed after export is refused.
"""

from __future__ import annotations

import hashlib
import json
import warnings
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from dadyn.export.errors import NotAnExportError
from dadyn.integrity import sha256_file

EXPORT_KIND = "dadyn-velocity-estimator"
"""The ``kind`` of every dadyn export's metadata."""

METADATA_KEY = "dadyn"
"""Key of the embedded metadata: ONNX ``metadata_props`` key, TorchScript ``dadyn.json``."""

ONNX_OPSET = 17
"""The fixed ONNX opset of every export."""

OUTPUT_COLUMNS: tuple[str, ...] = ("vx", "vy", "wz")
OUTPUT_UNITS: tuple[str, ...] = ("m/s", "m/s", "rad/s")

Format = Literal["onnx", "torchscript"]


class ExportMeta(BaseModel):
    """What an exported model reads and gives, and where it came from."""

    model_config = ConfigDict(frozen=True, extra="forbid")

    kind: Literal["dadyn-velocity-estimator"] = EXPORT_KIND
    format: Format
    model: str = Field(description="the run's row, e.g. 'AE source head'")
    robot: str = Field(description="the robot whose samples the model reads (the run's target)")
    input_columns: list[str] = Field(description="raw canonical columns, in input order")
    input_units: list[str]
    feature_names: list[str] = Field(description="the features built inside the graph")
    sample_rate: float = Field(gt=0, description="Hz")
    window_length: int = Field(gt=1, description="samples per input window")
    window_stride: int = Field(
        default=5,
        gt=0,
        description="samples between the starts of the windows the run scored (5, the run's "
        "default, for exports written before this field)",
    )
    window_horizon: int = Field(
        default=10,
        gt=0,
        description="samples from a window to the next one the autoencoder predicts; the run's "
        "windows start at most window_length + window_horizon samples before a recording's end "
        "(10, the run's default, for exports written before this field)",
    )
    output_columns: list[str] = list(OUTPUT_COLUMNS)
    output_units: list[str] = list(OUTPUT_UNITS)
    scaler: str = Field(description="the run's scaler plugin, e.g. 'zscore'")
    label_scale: tuple[float, float, float] = Field(
        description="the target's label divisor: the graph's head output × this = SI (ones: SI "
        "labels); already applied inside the graph"
    )
    run_config_hash: str
    dadyn_version: str
    opset: int | None = None
    input_dtype: Literal["float64"] = "float64"
    output_dtype: Literal["float32"] = "float32"
    model_sha256: str | None = Field(
        default=None,
        pattern=r"^[0-9a-f]{64}$",
        description="the model file's SHA-256, in the sidecar only (None in the graph's copy, "
        "and in sidecars written before this field)",
    )


class UncheckedExportWarning(UserWarning):
    """An export whose sidecar holds no ``model_sha256`` (written by an older dadyn): its
    model file's bytes cannot be checked."""


def config_hash(config: dict[str, Any]) -> str:
    """SHA-256 (first 16 hex digits) of a resolved run config, keys sorted."""
    text = json.dumps(config, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def sidecar_of(path: Path | str) -> Path:
    """``FILE.json`` beside the model file ``FILE``."""
    path = Path(path)
    return path.with_name(path.name + ".json")


def meta_json(meta: ExportMeta) -> str:
    """The metadata as written to the sidecar and embedded in the graph."""
    return json.dumps(meta.model_dump(mode="json"), indent=2) + "\n"


def parse_meta(text: str, where: str) -> ExportMeta:
    """Metadata from JSON text, or :class:`NotAnExportError` naming ``where`` and why."""
    try:
        data = json.loads(text)
    except ValueError as exc:
        raise NotAnExportError(f"{where} is not a dadyn export's metadata: {exc}") from exc
    if not isinstance(data, dict) or data.get("kind") != EXPORT_KIND:
        raise NotAnExportError(f"{where} is not a dadyn export's metadata: no kind {EXPORT_KIND!r}")
    try:
        return ExportMeta.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        loc = ".".join(str(p) if str(p).isprintable() else repr(str(p)) for p in first["loc"])
        raise NotAnExportError(f"{where}: {loc}: {first['msg']}") from exc


def read_sidecar(model_path: Path) -> ExportMeta:
    """The sidecar of ``model_path``; refused when it is missing or not an export's."""
    side = sidecar_of(model_path)
    if not side.is_file():
        raise NotAnExportError(f"{model_path} is not a dadyn export: no {side.name} beside it")
    return parse_meta(side.read_text(encoding="utf-8"), str(side))


def check_model_hash(meta: ExportMeta, model_path: Path) -> None:
    """Refuse a model file whose SHA-256 is not the sidecar's ``model_sha256``; warn, once,
    when the sidecar holds none."""
    side = sidecar_of(model_path)
    if meta.model_sha256 is None:
        warnings.warn(
            UncheckedExportWarning(
                f"{side} holds no model_sha256 (written by an older dadyn): the bytes of "
                f"{model_path.name} are not checked; export the run again to add it"
            ),
            stacklevel=3,
        )
        return
    digest = sha256_file(model_path)
    if digest != meta.model_sha256:
        raise NotAnExportError(
            f"{model_path} is not the file its sidecar {side.name} vouches for: its SHA-256 is "
            f"{digest[:12]}…, the sidecar's model_sha256 {meta.model_sha256[:12]}… (the file "
            "changed after export); export the run again"
        )


def check_agrees(sidecar: ExportMeta, embedded: ExportMeta, model_path: Path) -> None:
    """Refuse a sidecar whose fields (the model's hash aside) differ from the metadata
    embedded in the graph."""
    a, b = (
        sidecar.model_dump(exclude={"model_sha256"}),
        embedded.model_dump(exclude={"model_sha256"}),
    )
    diff = [f"{k} {a[k]!r} ≠ {b[k]!r}" for k in a if a[k] != b[k]]
    if diff:
        raise NotAnExportError(
            f"{sidecar_of(model_path)} disagrees with the graph in {model_path.name}: "
            + "; ".join(diff)
            + " (the graph's values are on the right; re-export instead of editing)"
        )
