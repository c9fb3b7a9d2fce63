"""The simulator's version: part of every recording's provenance and of the dataset cache key.

Bump it whenever a change alters what the simulator produces for the same inputs (physics,
sensor models, scenarios, random-stream layout), so cached datasets are rebuilt.
"""

SIM_VERSION = "1.0.0"
