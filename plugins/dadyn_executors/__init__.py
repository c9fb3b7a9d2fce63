"""The built-in executors, registered through entry points exactly as a third party's are.

``local`` (this process for one worker, else a spawned process pool; the default) and
``ray`` (a local Ray instance, or a Ray cluster to join; ``pip install 'dadyn[ray]'``). The
core package never imports this one.
"""

from dadyn_executors.local import LocalExecutor
from dadyn_executors.ray import RayConfig, RayExecutor

__all__ = ["LocalExecutor", "RayConfig", "RayExecutor"]
