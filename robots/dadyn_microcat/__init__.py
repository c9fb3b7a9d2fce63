"""Micro-CAT, the 1.5 kg target robot of the paper, as a dadyn robot plugin."""

from dadyn_microcat.descriptor import MICROCAT_DESCRIPTOR
from dadyn_microcat.robot import MicroCat

__all__ = ["MICROCAT_DESCRIPTOR", "MicroCat"]
