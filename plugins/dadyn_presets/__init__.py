"""The built-in presets, registered through entry points exactly as a third party's are.

``paper`` (the paper's configuration: every default) and ``recommended`` (the settings that
measured best on the built-in robots, ``docs/method.md``). The core package never imports
this one.
"""

from dadyn_presets.paper import PaperPreset
from dadyn_presets.recommended import RecommendedPreset

__all__ = ["PaperPreset", "RecommendedPreset"]
