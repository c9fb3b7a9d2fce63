"""The built-in aligners live in one plugin package (the core never imports it:
tests/test_layers.py)."""

from __future__ import annotations

from dadyn import registry as reg

BUILT_IN = {"mmd", "coral", "kl", "dann", "none"}


def test_the_built_in_aligners_are_entry_points_into_dadyn_aligners() -> None:
    infos = {i.name: i for i in reg.aligners.infos() if i.name in BUILT_IN}
    assert set(infos) == BUILT_IN
    for name, info in infos.items():
        assert info.source == "entry-point"
        assert info.target.startswith(f"dadyn_aligners.{name}:"), info.target
        assert reg.aligners.load(name).__module__ == f"dadyn_aligners.{name}"
