"""The row-set check."""

from __future__ import annotations

from dadyn.plugin import PluginConfig
from dadyn.testing.contract import (
    _build,
    _fail,
    check_config,
    check_contract,
)


def check_row_set(cls: type, config: PluginConfig | None = None) -> None:
    """Check a row-set class against the row-set contract; raise AssertionError if broken.

    Built by ``from_config(config)``, ``specs()`` must return a non-empty tuple of
    :class:`~dadyn.experiment.rows.RowSpec` with distinct names, each a frozen dataclass
    whose ``predicts`` names components of (vx, vy, wz) and whose ``learns`` is a bool, and
    which implements ``graph()`` where it declares ``has_graph``; the same specs on a second
    call.
    """
    import dataclasses

    from dadyn.evaluate import COMPONENTS
    from dadyn.experiment.row_set import RowSet
    from dadyn.experiment.rows import RowSpec

    check_contract(cls, RowSet)
    cfg = check_config(cls, config)
    specs = _build(cls, cfg, 0, {}).specs()
    if not isinstance(specs, tuple) or not specs:
        raise _fail(cls, f"specs() must return a non-empty tuple of RowSpec, got {specs!r}")
    for spec in specs:
        if not isinstance(spec, RowSpec):
            raise _fail(cls, f"specs() gave a {type(spec).__name__}, not a RowSpec")
        if not dataclasses.is_dataclass(spec) or not type(spec).__dataclass_params__.frozen:  # type: ignore[attr-defined]
            raise _fail(cls, f"row {spec.name!r}: {type(spec).__name__} is not a frozen dataclass")
        if not set(spec.predicts) <= set(COMPONENTS) or not spec.predicts:
            raise _fail(
                cls, f"row {spec.name!r}: predicts {spec.predicts!r}, not among {COMPONENTS}"
            )
        if not isinstance(spec.learns, bool):
            raise _fail(cls, f"row {spec.name!r}: learns must be a bool, got {spec.learns!r}")
        if spec.has_graph and type(spec).graph is RowSpec.graph:
            raise _fail(
                cls, f"row {spec.name!r}: has_graph is true but it does not implement graph()"
            )
    names = [s.name for s in specs]
    if len(set(names)) != len(names):
        raise _fail(cls, f"specs() names a row twice: {names}")
    if _build(cls, cfg, 0, {}).specs() != specs:
        raise _fail(cls, "specs() gave different rows on a second call")
