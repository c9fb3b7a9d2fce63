"""Run an exported file: onnxruntime for ONNX, torch for TorchScript, one interface.

Loading checks that the file is a dadyn export, that its bytes are those its ``FILE.json``
vouches for (``model_sha256``), and that the sidecar agrees with the graph (the metadata
embedded in it, and the graph's input and output shapes); anything else is refused with the
reason (:class:`~dadyn.export.errors.NotAnExportError`).
"""

from __future__ import annotations

import warnings
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from dadyn.export.errors import NotAnExportError
from dadyn.export.metadata import (
    METADATA_KEY,
    ExportMeta,
    check_agrees,
    check_model_hash,
    parse_meta,
    read_sidecar,
)


class Backend(Protocol):
    """An exported model ready to run."""

    meta: ExportMeta

    def run(self, windows: np.ndarray) -> np.ndarray:
        """(B, T, C) float64 raw windows → (B, 3) float32 ``vx, vy, wz``."""
        ...


def _shape_problem(meta: ExportMeta, shape: list[Any]) -> str | None:
    want = [meta.window_length, len(meta.input_columns)]
    if len(shape) != 3 or list(shape[1:]) != want:
        return (
            f"the graph reads windows of shape {list(shape)}, the metadata says "
            f"[batch, {want[0]}, {want[1]}] (window_length, input_columns)"
        )
    return None


class OnnxBackend:
    """An ONNX export run by onnxruntime on the CPU with ``threads`` intra-op threads."""

    def __init__(self, path: Path, meta: ExportMeta, *, threads: int = 1) -> None:
        import onnxruntime as ort

        opts = ort.SessionOptions()
        opts.intra_op_num_threads = threads
        opts.inter_op_num_threads = 1
        opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        try:
            self.session = ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])
        except Exception as exc:
            first = (str(exc).strip().splitlines() or [""])[0]
            raise NotAnExportError(
                f"{path} is not a dadyn export: not an ONNX model ({first})"
            ) from None
        embedded = self.session.get_modelmeta().custom_metadata_map.get(METADATA_KEY)
        if embedded is None:
            raise NotAnExportError(f"{path} is not a dadyn export: the graph holds no metadata")
        check_agrees(meta, parse_meta(embedded, f"{path} (embedded metadata)"), path)
        (inp,) = self.session.get_inputs()
        problem = _shape_problem(meta, inp.shape)
        if problem is not None:
            raise NotAnExportError(f"{path}: {problem}")
        self.input_name = inp.name
        self.meta = meta

    def run(self, windows: np.ndarray) -> np.ndarray:
        return self.session.run(None, {self.input_name: windows})[0]


class TorchScriptBackend:
    """A TorchScript export run by torch (its global thread setting)."""

    def __init__(self, path: Path, meta: ExportMeta) -> None:
        import torch

        extra = {f"{METADATA_KEY}.json": ""}
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", DeprecationWarning)
                self.module = torch.jit.load(str(path), map_location="cpu", _extra_files=extra)
        except Exception as exc:
            first = (str(exc).strip().splitlines() or [""])[0]
            raise NotAnExportError(
                f"{path} is not a dadyn export: not a TorchScript file ({first})"
            ) from None
        embedded = extra[f"{METADATA_KEY}.json"]
        if not embedded:
            raise NotAnExportError(f"{path} is not a dadyn export: the graph holds no metadata")
        check_agrees(meta, parse_meta(embedded, f"{path} (embedded metadata)"), path)
        self.module.eval()
        self._torch = torch
        self.meta = meta
        self._check_shape(path)

    def _check_shape(self, path: Path) -> None:
        meta = self.meta
        probe = np.zeros((1, meta.window_length, len(meta.input_columns)))
        try:
            out = self.run(probe)
        except Exception as exc:
            first = (str(exc).strip().splitlines() or [""])[0]
            raise NotAnExportError(
                f"{path}: the graph does not take windows of shape [batch, "
                f"{meta.window_length}, {len(meta.input_columns)}] as its metadata says "
                f"(window_length, input_columns): {first}"
            ) from None
        if out.shape != (1, len(meta.output_columns)):
            raise NotAnExportError(
                f"{path}: the graph gives {list(out.shape)[1:]} outputs, the metadata "
                f"{len(meta.output_columns)} ({', '.join(meta.output_columns)})"
            )

    def run(self, windows: np.ndarray) -> np.ndarray:
        with self._torch.no_grad():
            return self.module(self._torch.from_numpy(windows)).numpy()


def load_backend(path: Path | str, *, threads: int = 1) -> tuple[Backend, ExportMeta]:
    """The export at ``path`` (format from its ``FILE.json``), checked against its graph.

    Raises
    ------
    NotAnExportError
        No sidecar, a sidecar that is not an export's, a file whose SHA-256 is not the
        sidecar's, a file that is not ONNX/TorchScript or holds no dadyn metadata, or
        metadata that disagrees with the graph.
    """
    path = Path(path)
    if not path.is_file():
        raise NotAnExportError(f"{path}: no such file")
    meta = read_sidecar(path)
    check_model_hash(meta, path)
    backend: Backend
    if meta.format == "onnx":
        backend = OnnxBackend(path, meta, threads=threads)
    else:
        backend = TorchScriptBackend(path, meta)
    return backend, meta
