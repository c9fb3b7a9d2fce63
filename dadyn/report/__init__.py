"""Run-folder outputs: tables, manifest and report files."""
