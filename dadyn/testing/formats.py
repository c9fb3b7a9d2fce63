"""The input-format check."""

from __future__ import annotations

from pathlib import Path
from typing import Any, get_args

from dadyn.plugin import PluginConfig
from dadyn.testing.contract import _build, _fail, check_config, check_contract


def _check_declarations(cls: type) -> None:
    """What ``dadyn import <name>`` shows before anything is read."""
    from dadyn.importers.mapping import SourceKind

    kinds = get_args(SourceKind)
    kind = getattr(cls, "mapping_kind", None)
    if kind not in kinds:
        raise _fail(cls, f"mapping_kind must be one of {', '.join(kinds)}, got {kind!r}")
    for attr in ("help", "argument", "argument_help"):
        value = getattr(cls, attr, None)
        if not isinstance(value, str) or not value.strip() or "\n" in value.strip():
            raise _fail(cls, f"{attr} must be a one-line string, got {value!r}")
    if len(cls.argument.split()) != 1:
        raise _fail(cls, f"argument is the log's metavar, one word (INPUT), got {cls.argument!r}")


def _signals(cls: type, data: Any, outputs: dict[str, str]) -> dict[str, tuple[Any, Any]]:
    """The signals of one read, checked: name → (time, values)."""
    import numpy as np

    from dadyn.importers.signals import Signal, SourceData

    if not isinstance(data, SourceData):
        raise _fail(cls, f"read() must return a SourceData, got {type(data).__name__}")
    if not isinstance(data.format, str) or not data.format.strip():
        raise _fail(cls, f"read() must name the format it read (format), got {data.format!r}")
    out: dict[str, tuple[Any, Any]] = {}
    for s in data.signals:
        if not isinstance(s, Signal):
            raise _fail(cls, f"read() gave a {type(s).__name__} among its signals, not a Signal")
        if s.name in out:
            raise _fail(cls, f"read() gave signal {s.name!r} twice")
        shapes = {np.shape(s.time), np.shape(s.values), np.shape(s.rows)}
        if len(shapes) != 1 or len(next(iter(shapes))) != 1:
            raise _fail(cls, f"signal {s.name!r}: time, values and rows must be 1-D of one length")
        t = np.asarray(s.time, dtype=float)
        if s.kind != "constant" and not (np.isfinite(t).all() and (np.diff(t) > 0).all()):
            raise _fail(cls, f"signal {s.name!r}: time must be finite and strictly increasing")
        out[s.name] = (t, np.asarray(s.values, dtype=float))
    if set(out) != set(outputs):
        missing = sorted(set(outputs) - set(out))
        extra = sorted(set(out) - set(outputs))
        raise _fail(
            cls,
            f"read() must give one signal per mapped column: missing {missing}, not mapped {extra}",
        )
    return out


def check_format(
    cls: type,
    config: PluginConfig | None = None,
    *,
    sample: Path | str | None = None,
    mapping: Path | str | None = None,
) -> None:
    """Check an input-format class against the format contract; raise AssertionError if broken.

    The class declares a ``mapping_kind`` the importer knows (``tabular`` or ``rosbag``) and
    one-line ``help``, ``argument`` (one word, the log's metavar) and ``argument_help``, and
    builds by ``from_config(config)``. Given a ``sample`` log and its ``mapping`` file,
    ``read`` must return a :class:`~dadyn.importers.signals.SourceData` naming its format,
    with one :class:`~dadyn.importers.signals.Signal` per mapped column (1-D time, values and
    rows of one length; times finite and strictly increasing), the same signals on a second
    read, and signals that assemble into a canonical table.
    """
    import numpy as np

    from dadyn.importers.assembly import assemble
    from dadyn.importers.errors import ImporterError
    from dadyn.importers.format import InputFormat
    from dadyn.importers.mapping import load_mapping
    from dadyn.importers.pipeline import acceleration_spec

    check_contract(cls, InputFormat)
    cfg = check_config(cls, config)
    _check_declarations(cls)
    fmt = _build(cls, cfg, 0, {})
    if sample is None or mapping is None:
        return
    spec = load_mapping(Path(mapping), cls.mapping_kind)
    outputs = spec.outputs(cls.mapping_kind)
    data = fmt.read(Path(sample), spec)
    first = _signals(cls, data, outputs)
    again = _signals(cls, _build(cls, cfg, 0, {}).read(Path(sample), spec), outputs)
    for name, (t, v) in first.items():
        t2, v2 = again[name]
        if not (np.array_equal(t, t2) and np.array_equal(v, v2, equal_nan=True)):
            raise _fail(cls, f"signal {name!r} differs between two reads of {sample}")
    try:
        assemble(data, spec, acceleration_spec(spec, cls.mapping_kind))
    except ImporterError as exc:
        raise _fail(cls, f"the signals read from {sample} do not assemble: {exc}") from exc
