"""Input formats: a plugin group (``dadyn.formats``) like the others; ``dadyn import <name>``
exists for each installed format.

A format is a reader: :meth:`InputFormat.read` turns a log and its mapping into signals
(:class:`~dadyn.importers.signals.SourceData`); the import pipeline does the rest (checks,
resampling, labels, the recording, its sidecar and report). The class declares what the command
line shows before anything is read, so this module and a format's own module import nothing
heavy: a reader imports numpy, pandas or its log library inside :meth:`~InputFormat.read`. The
built-in formats (``csv``, ``parquet``, ``rosbag``, ``mcap``, :mod:`dadyn.importers.formats`)
register through the same entry points as a third party's.
"""

from __future__ import annotations

from abc import abstractmethod
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

from dadyn.plugin import Plugin, PluginConfig

if TYPE_CHECKING:
    from dadyn.importers.mapping import ImportMapping, SourceKind
    from dadyn.importers.signals import SourceData

__all__ = ["InputFormat"]


class InputFormat(Plugin):
    """One input format: the mapping it takes, what ``dadyn import <name>`` says, its reader.

    Attributes
    ----------
    mapping_kind
        The mapping the format reads (``"tabular"``: ``[time]`` and ``[columns]`` name file
        columns; ``"rosbag"``: ``[rosbag]`` names topics and message fields).
    help
        The command's one-line help.
    argument
        The command's metavar for the log (``INPUT``, ``BAG``).
    argument_help
        What the log argument is, for ``dadyn import <name> --help``.
    """

    mapping_kind: ClassVar[SourceKind]
    help: ClassVar[str]
    argument: ClassVar[str] = "INPUT"
    argument_help: ClassVar[str] = "The log to import."

    def __init__(self, config: PluginConfig | None = None) -> None:
        self.config = self.Config() if config is None else config

    @abstractmethod
    def read(self, path: Path, mapping: ImportMapping) -> SourceData:
        """Read the log at ``path`` into one SI signal per mapped canonical column.

        Raises
        ------
        SourceError
            The log cannot be read, or a mapped column, topic or field is not in it; every
            problem named by file and place.
        """
