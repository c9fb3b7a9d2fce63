"""Model interfaces (Encoder, Aligner, Probe) and their built-in implementations."""
