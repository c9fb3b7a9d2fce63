"""U-CAT, the 22 kg source robot of the paper, as a dadyn robot plugin."""

from dadyn_ucat.descriptor import UCAT_DESCRIPTOR
from dadyn_ucat.robot import UCat

__all__ = ["UCAT_DESCRIPTOR", "UCat"]
