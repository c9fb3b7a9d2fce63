"""Shared fixtures (fake installed distributions with entry points) and the grouping of tests
for ``pytest -n`` (pytest-xdist with ``--dist loadgroup``)."""

from __future__ import annotations

import sys
import textwrap
import types
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from dadyn import registry as reg

FakeDist = Callable[..., Path]

SHARED_RUNS = ("toy_results", "run_dir", "compared")
"""Session- and package-scoped fixtures that train models: the tests using one of them run on
one xdist worker, so that it is made once and not once per worker."""


def _xdist_group(item: pytest.Item) -> str | None:
    """The xdist group of ``item``: its shared run's, ``ray`` for a module that imports Ray
    (two local Ray instances at once would contend for the same cores), else its module (its
    module-scoped fixtures are made once); ``None`` for a docs page, each page on its own."""
    if item.get_closest_marker("docs") is not None:
        return None
    shared = [name for name in SHARED_RUNS if name in getattr(item, "fixturenames", ())]
    if shared:
        return shared[0]
    module = getattr(item, "module", None)
    if module is None:
        return None
    if isinstance(getattr(module, "ray", None), types.ModuleType):
        return "ray"
    return module.__name__


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark each test with its :func:`_xdist_group` (used by ``--dist loadgroup``)."""
    if not config.pluginmanager.hasplugin("xdist"):
        return
    for item in items:
        group = _xdist_group(item)
        if group is not None and item.get_closest_marker("xdist_group") is None:
            item.add_marker(pytest.mark.xdist_group(group))


@pytest.fixture
def fake_dist(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Iterator[FakeDist]:
    """Make ``fake_dist(name, entry_points, modules)`` visible on ``sys.path``.

    ``entry_points`` maps group → {plugin name: "module:attr"}; ``modules`` maps a module
    name to its source. The distribution is a real ``*.dist-info`` folder, as pip leaves it.
    """
    made: list[str] = []

    def make(
        name: str,
        entry_points: dict[str, dict[str, str]],
        modules: dict[str, str] | None = None,
        version: str = "1.0",
    ) -> Path:
        root = tmp_path / f"site-{name}"
        info = root / f"{name.replace('-', '_')}-{version}.dist-info"
        info.mkdir(parents=True)
        (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: {version}\n")
        lines = []
        for group, eps in entry_points.items():
            lines.append(f"[{group}]")
            lines += [f"{k} = {v}" for k, v in eps.items()]
        (info / "entry_points.txt").write_text("\n".join(lines) + "\n")
        for mod, src in (modules or {}).items():
            (root / f"{mod}.py").write_text(textwrap.dedent(src))
            made.append(mod)
        monkeypatch.syspath_prepend(str(root))
        return root

    yield make
    for mod in made:
        sys.modules.pop(mod, None)
    for r in reg.REGISTRIES.values():
        r._loaded.clear()


@pytest.fixture(autouse=True, scope="session")
def _one_torch_thread() -> Iterator[None]:
    """Tests run small models: one thread is faster, and fair to a shared 2-core machine."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


@pytest.fixture(autouse=True)
def _fresh_registries() -> Iterator[None]:
    """Each test sees entry points as they are now, not as an earlier test loaded them."""
    yield
    for r in reg.REGISTRIES.values():
        r._loaded.clear()
