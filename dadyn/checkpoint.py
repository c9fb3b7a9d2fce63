"""Per-epoch checkpoints of a run's training stages, so that a killed run resumes where it
stopped and ends with the very weights and numbers of an uninterrupted one.

A run's checkpoints lie in one folder (:data:`CHECKPOINT_DIR` of the run folder):

- ``run.json``: what they were trained on (the resolved config and a summary of the data);
  checkpoints saved for another config or other data are never resumed;
- ``<stage>.pt``, one a training stage (the autoencoder, each baseline, each fine-tune),
  rewritten atomically after every epoch: the modules' and the optimiser's state, the stage's
  batch-order generator, the global torch, numpy and Python random states, the history so far
  and what the next epoch depends on beyond them (``extra``, e.g. early stopping's best
  epoch). A stage that ended is saved once more, marked finished, with its final weights: a
  resumed run loads it instead of training it again.
"""

from __future__ import annotations

import hashlib
import io
import json
import random
import re
import shutil
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn

from dadyn.atomic import atomic_write_bytes, atomic_write_text
from dadyn.errors import DadynError
from dadyn.run_folder import RunFolder

__all__ = [
    "CHECKPOINT_DIR",
    "RUN_FILE",
    "CheckpointError",
    "CheckpointWarning",
    "Checkpointer",
    "Resumed",
    "StageCheckpoint",
    "check_resumable",
    "first_difference",
    "has_checkpoints",
    "remove_checkpoints",
]

CHECKPOINT_DIR = RunFolder.CHECKPOINTS
"""The checkpoint folder's name in a run folder (:class:`~dadyn.run_folder.RunFolder`'s)."""

RUN_FILE = "run.json"
"""The file of a checkpoint folder naming the config and data its checkpoints belong to."""

FORMAT = 1
"""The version of the checkpoint files' layout."""


class CheckpointError(DadynError):
    """A checkpoint that cannot be resumed: unreadable, of another stage, or of another run."""


class CheckpointWarning(UserWarning):
    """Checkpoints of another config or other data were found and removed: training starts
    over."""


def first_difference(here: Any, there: Any, prefix: str = "") -> str | None:
    """The dotted key (``train.epochs``) of the first value that differs between two JSON
    trees, in ``here``'s key order then ``there``'s; ``None`` when they are equal."""
    if isinstance(here, dict) and isinstance(there, dict):
        for key in [*here, *(k for k in there if k not in here)]:
            path = f"{prefix}.{key}" if prefix else str(key)
            if key not in here or key not in there:
                return path
            found = first_difference(here[key], there[key], path)
            if found is not None:
                return found
        return None
    same = here == there or (here != here and there != there)  # NaN written as NaN
    return None if same else (prefix or "(the whole file)")


def _lookup(tree: Any, dotted: str) -> Any:
    for key in dotted.split("."):
        if not isinstance(tree, dict) or key not in tree:
            return "(not set)"
        tree = tree[key]
    return tree


def _json(tree: Any) -> Any:
    return json.loads(json.dumps(tree))


def _read_run(directory: Path) -> dict[str, Any] | None:
    path = directory / RUN_FILE
    if not path.is_file():
        return None
    try:
        saved = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise CheckpointError(
            f"{path} cannot be read ({exc}); run without --resume to start over"
        ) from exc
    if not isinstance(saved, dict):
        raise CheckpointError(
            f"{path} is not a run's fingerprint; run without --resume to start over"
        )
    return saved


def has_checkpoints(directory: Path) -> bool:
    """Whether ``directory`` holds a run's checkpoints (its :data:`RUN_FILE`)."""
    return (directory / RUN_FILE).is_file()


def check_resumable(directory: Path, config: dict[str, Any]) -> None:
    """Refuse to resume from ``directory`` unless it holds checkpoints of ``config`` (a
    resolved config as JSON).

    Raises
    ------
    CheckpointError
        No checkpoints there, or a config that differs, named by its first differing key:
        ``"... differs from the checkpointed run's at train.epochs (2 here, 3 in ...)"``.
    """
    saved = _read_run(directory)
    if saved is None:
        raise CheckpointError(
            f"{directory.parent} has no checkpoints to resume from (no {directory / RUN_FILE});"
            " run without --resume to start the run"
        )
    if not isinstance(saved.get("config"), dict):
        raise CheckpointError(
            f"{directory / RUN_FILE} holds no config; run without --resume to start over"
        )
    config = _json(config)
    key = first_difference(config, saved["config"])
    if key is not None:
        raise CheckpointError(
            f"the config differs from the checkpointed run's at {key} "
            f"({_lookup(config, key)!r} here, {_lookup(saved['config'], key)!r} in "
            f"{directory / RUN_FILE}); resume with the same options, or run without --resume "
            "to start over"
        )


def remove_checkpoints(directory: Path) -> None:
    """Remove a checkpoint folder and everything in it (nothing when it does not exist)."""
    if directory.is_dir():
        shutil.rmtree(directory)


def _slug(name: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", name.lower()).strip("-") or "stage"


def _global_rng() -> dict[str, Any]:
    kind, key, pos, has_gauss, gauss = np.random.get_state()
    return {
        "torch": torch.get_rng_state(),
        "numpy": {"kind": kind, "key": key.tolist(), "pos": pos, "gauss": (has_gauss, gauss)},
        "python": random.getstate(),
    }


def _set_global_rng(state: dict[str, Any]) -> None:
    torch.set_rng_state(state["torch"])
    npy = state["numpy"]
    key = np.array(npy["key"], dtype=np.uint32)
    np.random.set_state((npy["kind"], key, npy["pos"], *npy["gauss"]))
    random.setstate(state["python"])


@dataclass(frozen=True)
class Resumed:
    """What a stage's checkpoint restored.

    Attributes
    ----------
    epoch
        Epochs done.
    finished
        Whether the stage had ended: its modules hold the final weights.
    history
        The per-epoch losses so far (``History.losses``).
    extra
        What the stage saved beyond its modules and optimiser (e.g. early stopping's state).
    """

    epoch: int
    finished: bool
    history: dict[str, list[float]]
    extra: dict[str, Any] = field(default_factory=dict)


class StageCheckpoint:
    """The checkpoint file of one training stage.

    :meth:`begin` binds the stage's modules, optimiser and batch-order generator and restores
    them (and the global random states) from the file, if there is one; :meth:`save` writes
    them after an epoch.
    """

    def __init__(self, path: Path, stage: str) -> None:
        self.path, self.stage = path, stage
        self._modules: dict[str, nn.Module] = {}
        self._optimizer: torch.optim.Optimizer | None = None
        self._generator: torch.Generator | None = None

    def begin(
        self,
        modules: dict[str, nn.Module],
        optimizer: torch.optim.Optimizer,
        generator: torch.Generator,
        *,
        epochs: int | None = None,
    ) -> Resumed | None:
        """Bind the stage's state and restore it from the file; ``None`` when there is none.

        ``epochs`` is the stage's configured length: a checkpoint past it, or whose history
        does not hold one value a term for each epoch done, is refused (a
        :class:`CheckpointError` naming the file).
        """
        self._modules, self._optimizer, self._generator = modules, optimizer, generator
        if not self.path.is_file():
            return None
        state = self._read()
        self._check_progress(state, epochs)
        try:
            for name, module in modules.items():
                module.load_state_dict(state["modules"][name])
            optimizer.load_state_dict(state["optimizer"])
            generator.set_state(state["generator"])
            _set_global_rng(state["rng"])
        except (KeyError, RuntimeError, ValueError, TypeError) as exc:
            raise self._unusable(f"does not fit the stage's model ({exc})") from exc
        return Resumed(
            epoch=int(state["epoch"]),
            finished=bool(state["finished"]),
            history={k: list(v) for k, v in state["history"].items()},
            extra=dict(state["extra"]),
        )

    def save(
        self,
        epoch: int,
        history: dict[str, list[float]],
        *,
        finished: bool = False,
        extra: dict[str, Any] | None = None,
    ) -> None:
        """Write the bound state after ``epoch`` epochs (atomically, over the last one)."""
        if self._optimizer is None or self._generator is None:
            raise RuntimeError(f"{self.stage}: StageCheckpoint.save before begin")
        state = {
            "format": FORMAT,
            "stage": self.stage,
            "epoch": epoch,
            "finished": finished,
            "modules": {name: m.state_dict() for name, m in self._modules.items()},
            "optimizer": self._optimizer.state_dict(),
            "generator": self._generator.get_state(),
            "rng": _global_rng(),
            "history": history,
            "extra": extra or {},
        }
        buf = io.BytesIO()
        torch.save(state, buf)
        atomic_write_bytes(self.path, buf.getvalue(), force=True)

    def _read(self) -> dict[str, Any]:
        try:
            state = torch.load(self.path, weights_only=True)
        except Exception as exc:
            raise self._unusable(f"cannot be read ({type(exc).__name__})") from exc
        if not isinstance(state, dict) or state.get("format") != FORMAT:
            raise self._unusable("is not a dadyn checkpoint of this version")
        if state.get("stage") != self.stage:
            raise self._unusable(f"belongs to stage {state.get('stage')!r}")
        return state

    def _check_progress(self, state: dict[str, Any], epochs: int | None) -> None:
        """Refuse an epoch count that is not a count, is past ``epochs``, or disagrees with
        the saved history's length."""
        epoch, history = state.get("epoch"), state.get("history")
        if isinstance(epoch, bool) or not isinstance(epoch, int) or epoch < 0:
            raise self._unusable(f"holds epoch {epoch!r}, not a count of epochs")
        if epochs is not None and epoch > epochs:
            raise self._unusable(
                f"says {epoch} epochs are done, past the {epochs} the stage is configured to train"
            )
        if not isinstance(history, dict) or not all(isinstance(v, list) for v in history.values()):
            raise self._unusable("holds no per-epoch history")
        lengths = {name: len(v) for name, v in history.items()}
        longest = max(lengths.values(), default=0)
        if longest != epoch:
            name = max(lengths, key=lengths.__getitem__) if lengths else "any term"
            raise self._unusable(
                f"says {epoch} epochs are done, its history holds {longest} (of {name!r})"
            )

    def _unusable(self, why: str) -> CheckpointError:
        return CheckpointError(
            f"{self.path}: the checkpoint of stage {self.stage!r} {why}; remove it, or run "
            "without --resume to start over"
        )


class Checkpointer:
    """The checkpoints of one run, one file a stage in ``directory``.

    Open with :meth:`open`, which resumes checkpoints saved for the same run and removes any
    others.
    """

    def __init__(self, directory: Path) -> None:
        self.directory = directory
        self._files: dict[str, str] = {}

    @classmethod
    def open(cls, directory: Path, fingerprint: dict[str, Any]) -> Checkpointer:
        """The checkpoints in ``directory`` of the run ``fingerprint`` describes (its config
        and data, as JSON).

        Checkpoints saved there for the same fingerprint are resumed. Any others (or those of
        an unreadable :data:`RUN_FILE`) are removed, with a :class:`CheckpointWarning` naming
        the first differing key, and the run starts over.
        """
        fingerprint = _json(fingerprint)
        try:
            saved = _read_run(directory)
            why = None if saved is None else first_difference(fingerprint, saved)
            why = why and f"{why} differs"
        except CheckpointError:
            saved, why = None, f"{RUN_FILE} cannot be read"
        if why is not None:
            warnings.warn(
                CheckpointWarning(
                    f"{directory}: checkpoints of another run ({why}) removed; training starts over"
                ),
                stacklevel=2,
            )
        if saved is None or why is not None:
            remove_checkpoints(directory)
            directory.mkdir(parents=True, exist_ok=True)
            atomic_write_text(directory / RUN_FILE, json.dumps(fingerprint, indent=2) + "\n")
        return cls(directory)

    def stage(self, name: str) -> StageCheckpoint:
        """The checkpoint of the stage ``name`` (file ``<slug of name>.pt``; a slug taken by
        another stage of the run gets the name's hash as well)."""
        slug = _slug(name)
        if self._files.get(slug, name) != name:
            slug = f"{slug}-{hashlib.sha1(name.encode()).hexdigest()[:8]}"
        self._files[slug] = name
        return StageCheckpoint(self.directory / f"{slug}.pt", name)
