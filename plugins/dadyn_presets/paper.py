"""``paper``: the paper's configuration, which is every default."""

from __future__ import annotations

from typing import Any

from dadyn.preset import Preset


class PaperPreset(Preset):
    """The paper's configuration: z-scored features, the five rows of its Table I."""

    name = "paper"
    summary = "the paper's configuration (every default)"

    def settings(self) -> dict[str, Any]:
        return {}
