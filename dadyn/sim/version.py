"""The simulator's version: part of every recording's provenance and of the dataset cache key.

Bump it whenever a change alters what the simulator produces for the same inputs (physics,
sensor models, scenarios, random-stream layout, columns), so cached datasets are rebuilt.
1.1.0: recordings carry the clean labels ``clean_vx, clean_vy, clean_wz``.
"""

SIM_VERSION = "1.1.0"
