"""``python -m dadyn``: the command line."""

from dadyn.cli import main

main()
