"""The estimator on the robot: export a run's row, stream samples through it, estimate logs.

- :func:`export_row`: a run folder's row → one ONNX or TorchScript file (raw canonical
  samples in, ``vx, vy, wz`` in SI units out) and ``FILE.json`` beside it;
- :class:`Estimator`: ``Estimator.load(FILE)``, ``update(sample) -> Velocity | None``;
- :mod:`dadyn.export.estimate`: a whole log through an export, its errors and dead reckoning.
"""

from __future__ import annotations

from pathlib import Path

from dadyn.export.errors import ExportError, InputMismatchError, NotAnExportError
from dadyn.export.estimator import Estimator, Velocity
from dadyn.export.gaps import DEFAULT_MAX_GAP
from dadyn.export.metadata import ExportMeta, Format

__all__ = [
    "DEFAULT_MAX_GAP",
    "Estimator",
    "ExportError",
    "ExportMeta",
    "InputMismatchError",
    "NotAnExportError",
    "Velocity",
    "export_row",
]


def export_row(
    run_dir: Path | str,
    model: str,
    fmt: Format,
    out: Path | str,
    *,
    force: bool = False,
) -> Path:
    """Export the row ``model`` of the run in ``run_dir`` as ``fmt`` to ``out`` (and
    ``out.json``); see :mod:`dadyn.export.rebuild` and :mod:`dadyn.export.writer`."""
    from dadyn.export.rebuild import rebuild_row
    from dadyn.export.writer import write_export

    return write_export(rebuild_row(run_dir, model), fmt, out, force=force)
