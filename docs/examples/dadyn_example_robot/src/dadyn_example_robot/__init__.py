"""SeaBee: an example third-party robot plugin for dadyn (and a moment-matching aligner).

The robot lives here, the aligner in :mod:`dadyn_example_robot.aligner`, so that listing or
loading the robot never imports the aligner's code.
"""

from dadyn_example_robot.robot import SEABEE, SeaBee, SeaBeeConfig

__all__ = ["SEABEE", "SeaBee", "SeaBeeConfig"]
