"""Write a rebuilt row as an ONNX or TorchScript file with its ``FILE.json`` beside it."""

from __future__ import annotations

import hashlib
import io
import warnings
from pathlib import Path

import numpy as np
import torch

from dadyn import __version__
from dadyn.atomic import atomic_write_bytes, atomic_write_text, exists_error
from dadyn.data.schema import column_unit
from dadyn.export.errors import ExportError
from dadyn.export.metadata import (
    METADATA_KEY,
    ONNX_OPSET,
    OUTPUT_UNITS,
    ExportMeta,
    Format,
    config_hash,
    meta_json,
    sidecar_of,
)
from dadyn.export.rebuild import RebuiltRow

INPUT_NAME = "window"
OUTPUT_NAME = "velocity"
PARITY_TOLERANCE = 1e-5
"""Largest |exported − eager| accepted when an export checks itself, relative to the largest
output on its random windows (at least 1 m/s): random windows are rougher than any recording
and drive the outputs far beyond the robot's speeds."""


def export_meta(row: RebuiltRow, fmt: Format) -> ExportMeta:
    """The metadata of ``row`` exported as ``fmt``."""
    return ExportMeta(
        format=fmt,
        model=row.name,
        robot=row.data.target.robot,
        input_columns=row.columns,
        input_units=[column_unit(c) for c in row.columns],
        output_columns=list(row.output_columns),
        output_units=list(OUTPUT_UNITS) * (len(row.output_columns) // len(OUTPUT_UNITS)),
        feature_names=row.data.target.feature_names,
        sample_rate=row.sample_rate,
        window_length=row.config.window.length,
        window_stride=row.config.window.stride,
        window_horizon=row.config.window.horizon,
        scaler=row.config.scaler.name,
        label_scale=tuple(float(v) for v in row.data.target.scaling.label_scale),
        run_config_hash=config_hash(row.config_json),
        dadyn_version=__version__,
        opset=ONNX_OPSET if fmt == "onnx" else None,
    )


def example_input(row: RebuiltRow, batch: int = 4, seed: int = 0) -> torch.Tensor:
    """Random raw windows (float64) of the export's input shape, at the scale of the
    training data: each column about its training mean and spread, offsets over [−π, π]."""
    gen = torch.Generator().manual_seed(seed)
    names = row.data.target.feature_names
    scaling = row.data.target.scaling
    centre = np.zeros(len(row.columns))
    spread = np.full(len(row.columns), np.pi)
    for k, col in enumerate(row.columns):
        if col in names:
            centre[k] = scaling.offset[names.index(col)]
            spread[k] = scaling.scale[names.index(col)]
    shape = (batch, row.config.window.length, len(row.columns))
    noise = torch.randn(shape, generator=gen, dtype=torch.float64)
    return torch.from_numpy(centre) + torch.from_numpy(spread) * noise


def _cannot(row: RebuiltRow, fmt: str, exc: BaseException) -> ExportError:
    first = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
    return ExportError(
        f"row {row.name!r}: encoder {row.encoder_name!r} cannot be exported to {fmt}: {first}"
    )


def onnx_bytes(row: RebuiltRow, meta: ExportMeta) -> bytes:
    """The row as an ONNX model (opset :data:`ONNX_OPSET`, legacy TorchScript-based exporter,
    batch axis dynamic) with the metadata embedded, checked with ``onnx.checker``."""
    import onnx

    buf = io.BytesIO()
    try:
        with torch.no_grad(), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            torch.onnx.export(
                row.model,
                (example_input(row),),
                buf,
                dynamo=False,
                opset_version=ONNX_OPSET,
                input_names=[INPUT_NAME],
                output_names=[OUTPUT_NAME],
                dynamic_axes={INPUT_NAME: {0: "batch"}, OUTPUT_NAME: {0: "batch"}},
            )
    except Exception as exc:
        raise _cannot(row, "ONNX", exc) from exc
    proto = onnx.load_from_string(buf.getvalue())
    entry = proto.metadata_props.add()
    entry.key, entry.value = METADATA_KEY, meta_json(meta)
    proto.producer_name = "dadyn"
    proto.producer_version = meta.dadyn_version
    onnx.checker.check_model(proto, full_check=True)
    return proto.SerializeToString()


def torchscript_bytes(row: RebuiltRow, meta: ExportMeta) -> bytes:
    """The row traced to TorchScript, with the metadata as the extra file ``dadyn.json``."""
    buf = io.BytesIO()
    try:
        with torch.no_grad(), warnings.catch_warnings():
            warnings.simplefilter("ignore")
            traced = torch.jit.trace(row.model, (example_input(row),))
            torch.jit.save(traced, buf, _extra_files={f"{METADATA_KEY}.json": meta_json(meta)})
    except Exception as exc:
        raise _cannot(row, "TorchScript", exc) from exc
    return buf.getvalue()


def _self_check(row: RebuiltRow, path: Path) -> float:
    from dadyn.export.backends import load_backend

    backend, _ = load_backend(path)
    x = example_input(row, batch=16, seed=1)
    with torch.no_grad():
        want = row.model(x).numpy()
    diff = float(np.max(np.abs(backend.run(x.numpy()) - want)))
    if not diff <= PARITY_TOLERANCE * max(1.0, float(np.max(np.abs(want)))):
        raise ExportError(
            f"row {row.name!r}: the exported graph differs from the model by {diff:.3g} "
            f"on random windows; encoder {row.encoder_name!r} does not trace faithfully"
        )
    return diff


def write_export(row: RebuiltRow, fmt: Format, out: Path | str, *, force: bool = False) -> Path:
    """Write ``row`` as ``out`` (``fmt``) and ``out.json`` (the metadata and the model file's
    SHA-256), then load it back and check it predicts what the model does on random windows.

    Raises
    ------
    ExportError
        A part of the model cannot be exported (named, with the exporter's reason).
    FileExistsError
        ``out`` or its sidecar exists and ``force`` is false.
    """
    out = Path(out)
    side = sidecar_of(out)
    taken = [p for p in (out, side) if p.exists()]
    if taken and not force:
        raise exists_error(*taken)
    meta = export_meta(row, fmt)
    data = onnx_bytes(row, meta) if fmt == "onnx" else torchscript_bytes(row, meta)
    atomic_write_bytes(out, data, force=force)
    vouched = meta.model_copy(update={"model_sha256": hashlib.sha256(data).hexdigest()})
    atomic_write_text(side, meta_json(vouched), force=force)
    _self_check(row, out)
    return out
