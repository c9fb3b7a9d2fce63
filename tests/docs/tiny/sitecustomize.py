"""The docs tier's tiny scale, loaded into every Python process a docs block starts.

Python imports ``sitecustomize`` at start-up from ``sys.path``; the docs tier puts this
folder first on ``PYTHONPATH``, so that a page's commands (``dadyn run``, a compare's worker
processes, a ``python`` block calling :func:`dadyn.experiment.run_experiment`) run as
written at a size a test can afford. When :mod:`dadyn.experiment.config` and
:mod:`dadyn.sim.plan` are first imported, it lays over them:

- every resolved experiment config trains for at most :data:`EPOCHS` epochs;
- every simulated dataset's plan has at most :data:`TRAIN_MINUTES` training minutes and
  validation and test recordings of at most :data:`VAL_MINUTES` and :data:`TEST_MINUTES`.

Only the sizes change; every check, file and message is the product's.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
from types import ModuleType
from typing import Any

EPOCHS = 1
TRAIN_MINUTES = 1.0
VAL_MINUTES = 0.5
TEST_MINUTES = 0.5


def _shrink_config(module: ModuleType) -> None:
    original = module.resolve_config

    def resolve_config(config: Any) -> Any:
        resolved = original(config)
        train = resolved.train.model_copy(update={"epochs": min(resolved.train.epochs, EPOCHS)})
        return resolved.model_copy(update={"train": train})

    module.resolve_config = resolve_config


def _shrink_plan(module: ModuleType) -> None:
    original = module.dataset_plan

    def dataset_plan(minutes: float, seed: int, *, robot: str, splits: Any = None) -> Any:
        splits = module.resolve_splits(splits)
        tiny = module.SplitMinutes(
            val=min(splits.val, VAL_MINUTES), test=min(splits.test, TEST_MINUTES)
        )
        return original(min(minutes, TRAIN_MINUTES), seed, robot=robot, splits=tiny)

    module.dataset_plan = dataset_plan


_PATCHES = {"dadyn.experiment.config": _shrink_config, "dadyn.sim.plan": _shrink_plan}


class _Loader(importlib.abc.Loader):
    def __init__(self, loader: importlib.abc.Loader, patch: Any) -> None:
        self._loader, self._patch = loader, patch

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType | None:
        return self._loader.create_module(spec)

    def exec_module(self, module: ModuleType) -> None:
        self._loader.exec_module(module)
        self._patch(module)


class _Finder(importlib.abc.MetaPathFinder):
    def find_spec(self, name: str, path: Any, target: Any = None) -> Any:
        if name not in _PATCHES:
            return None
        for finder in sys.meta_path:
            if finder is self:
                continue
            spec = finder.find_spec(name, path, target)
            if spec is not None and spec.loader is not None:
                spec.loader = _Loader(spec.loader, _PATCHES[name])
                return spec
        return None


sys.meta_path.insert(0, _Finder())
