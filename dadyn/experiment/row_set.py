"""Row sets: named, validated lists of row specs, a plugin group (``dadyn.rows``) like the others.

A config's ``rows`` names one set or several joined by commas (``paper,baselines``): their
specs in that order, each name once. A third party adds rows by registering a
:class:`RowSet` under the entry-point group ``dadyn.rows``; the built-in sets (``paper``,
``few-shot``, ``baselines``, ``all``) register through the same entry points.
"""

from __future__ import annotations

from abc import abstractmethod

from dadyn.errors import DadynError
from dadyn.experiment.rows import RowSpec
from dadyn.plugin import Plugin, PluginConfig


class RowSet(Plugin):
    """A named list of row specs (``specs``), in the order a run fits and shows them."""

    def __init__(self, config: PluginConfig | None = None) -> None:
        self.config = self.Config() if config is None else config

    @abstractmethod
    def specs(self) -> tuple[RowSpec, ...]:
        """The rows of the set, each a :class:`~dadyn.experiment.rows.RowSpec`."""


def row_set_names(rows: str) -> list[str]:
    """The set names of a ``rows`` value (``"paper,baselines"`` → ``["paper", "baselines"]``)."""
    names = [n.strip() for n in rows.split(",")]
    if not rows.strip() or not all(names):
        raise DadynError(
            f"rows={rows!r}: name one row set or several joined by commas, e.g. "
            "rows=paper,baselines"
        )
    return names


def resolve_rows(rows: str) -> tuple[RowSpec, ...]:
    """The specs of the row sets ``rows`` names, in order, a row given by two sets once.

    Raises
    ------
    UnknownPluginError
        A name that no installed row set has (the message lists them).
    DadynError
        Two sets give different specs under one row name, or a set gives no valid spec.
    """
    from dadyn.registry import registry

    out: dict[str, RowSpec] = {}
    for name in row_set_names(rows):
        specs = registry("rows").create(name).specs()
        if not specs or not all(isinstance(s, RowSpec) for s in specs):
            raise DadynError(f"row set {name!r} must give one or more RowSpec, got {specs!r}")
        for spec in specs:
            if spec.name in out and out[spec.name] != spec:
                raise DadynError(
                    f"rows={rows!r}: row {spec.name!r} of set {name!r} differs from the one "
                    "an earlier set gives; rename one of them"
                )
            out.setdefault(spec.name, spec)
    return tuple(out.values())
