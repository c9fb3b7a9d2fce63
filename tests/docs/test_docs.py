"""The docs as tests: every ``bash`` and ``python`` block of the README and ``docs/*.md``
runs, in order, page by page, at tiny scale (``tests/docs/tiny``), in a scratch folder.

A page's blocks share one scratch folder (what one block writes, the next reads) with the
checkout's ``docs/``, ``benchmarks/``, ``experiments/`` and ``Makefile`` and the running
virtual environment (as ``.venv``) linked in, and every page
shares one simulated-data cache (also across ``pytest -n`` workers, which take pages, not
blocks). A block fails the page on a non-zero exit it does not
declare (``<!-- docs: exit N -->``); a block that cannot run here says why
(``<!-- docs: skip: REASON -->``). ``python -m pytest tests/docs -m docs -rA`` prints the
tally of blocks run and skipped.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.docs.markdown import (
    PAGES,
    ROOT,
    RUN,
    Block,
    blocks,
    indented_commands,
    parse_directive,
)

TINY = Path(__file__).parent / "tiny"
LINKED = ("docs", "benchmarks", "experiments", "robots", "plugins", "pyproject.toml", "Makefile")
BLOCK_TIMEOUT_S = 600


def _page_id(page: Path) -> str:
    return str(page.relative_to(ROOT))


def test_every_fence_is_tagged_and_every_directive_known() -> None:
    untagged = [b.where for page in PAGES for b in blocks(page) if not b.lang]
    assert untagged == [], (
        "tag these blocks: bash or python to run them, text (output, layouts), toml, ...: "
        + ", ".join(untagged)
    )
    for page in PAGES:
        for b in blocks(page):
            if b.directive == "skip":
                assert b.lang in RUN, f"{b.where}: skip marks a {b.lang} block, which never runs"
            if b.directive == "file":
                assert not Path(b.value or "").is_absolute(), f"{b.where}: file path is absolute"


def test_no_command_hides_in_an_indented_block() -> None:
    found = [where for page in PAGES for where in indented_commands(page)]
    assert found == [], "fence these commands (```bash) so that the docs tier runs them: " + (
        ", ".join(found)
    )


def test_directives_are_parsed() -> None:
    assert parse_directive("<!-- docs: skip: needs a Ray cluster -->") == (
        "skip",
        "needs a Ray cluster",
    )
    assert parse_directive("<!-- docs: exit 1 -->") == ("exit", "1")
    assert parse_directive("<!-- docs: file maps/lab.toml -->") == ("file", "maps/lab.toml")
    assert parse_directive("<!-- a comment -->") is None
    with pytest.raises(ValueError, match="unknown docs directive 'skipp'"):
        parse_directive("<!-- docs: skipp -->")


@pytest.fixture(scope="session")
def docs_cache(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The simulated-data cache of every page; under ``pytest -n`` one for all workers (in the
    folder above theirs), as concurrent builds of one dataset are safe (the first rename wins)."""
    base = tmp_path_factory.getbasetemp()
    if "PYTEST_XDIST_WORKER" in os.environ:
        base = base.parent
    cache = base / "docs-cache"
    cache.mkdir(exist_ok=True)
    return cache


def _scratch(tmp_path: Path) -> Path:
    for name in LINKED:
        (tmp_path / name).symlink_to(ROOT / name)
    (tmp_path / ".venv").symlink_to(Path(sys.prefix))
    return tmp_path


def _installed() -> None:
    """``make`` in a scratch folder must find the environment installed: an install from
    there would point the editable install at the scratch folder."""
    stamp = Path(sys.prefix) / ".dadyn-installed"
    if not stamp.is_file() or stamp.stat().st_mtime < (ROOT / "pyproject.toml").stat().st_mtime:
        pytest.fail(f"{stamp} is older than pyproject.toml: run `make install` first")


def _env(cache: Path) -> dict[str, str]:
    env = dict(os.environ)
    bin_dir = str(Path(sys.executable).parent)
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = os.pathsep.join([str(TINY), str(ROOT), env.get("PYTHONPATH", "")])
    env["DADYN_CACHE_DIR"] = str(cache)
    env["VENV"] = sys.prefix
    env["MPLBACKEND"] = "Agg"
    env.pop("COLUMNS", None)
    return env


def _run(block: Block, cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess[str]:
    if block.lang == "python":
        argv, script = [sys.executable, "-"], block.text
    else:
        argv = ["bash", "-eo", "pipefail", "-s"]
        script = block.transcript()[0] if block.lang == "console" else block.text
    return subprocess.run(
        argv,
        input=script,
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=BLOCK_TIMEOUT_S,
        check=False,
    )


def _pages_with_blocks() -> list[Path]:
    return [p for p in PAGES if any(b.runs or b.directive == "file" for b in blocks(p))]


@pytest.mark.slow
@pytest.mark.docs
@pytest.mark.parametrize("page", _pages_with_blocks(), ids=_page_id)
def test_the_page_runs_as_written(page: Path, tmp_path: Path, docs_cache: Path) -> None:
    cwd, env = _scratch(tmp_path), _env(docs_cache)
    ran, skipped = 0, []
    for block in blocks(page):
        if block.directive == "file":
            target = cwd / str(block.value)
            target.parent.mkdir(parents=True, exist_ok=True)
            target.write_text(block.text, encoding="utf-8")
            continue
        if block.lang not in RUN:
            continue
        if block.directive == "skip":
            skipped.append(f"{block.where} ({block.value})")
            continue
        if "make " in block.text:
            _installed()
        res = _run(block, cwd, env)
        expected = int(block.value) if block.directive == "exit" else 0
        assert res.returncode == expected, (
            f"{block.where}: exit {res.returncode}, expected {expected}\n--- block\n"
            f"{block.text}--- stdout\n{res.stdout[-3000:]}--- stderr\n{res.stderr[-3000:]}"
        )
        if block.lang == "console":
            shown = " ".join(block.transcript()[1].split())
            printed = " ".join((res.stdout + res.stderr).split())
            assert shown in printed, f"{block.where}: printed\n{printed}\nnot\n{shown}"
        ran += 1
    print(f"{_page_id(page)}: {ran} blocks run, {len(skipped)} skipped: {'; '.join(skipped)}")
