"""The built-in input formats: ``csv``, ``parquet``, ``rosbag`` and ``mcap``.

Each registers under the ``dadyn.formats`` entry-point group, as a third party's format does;
each reader imports its heavy modules (pandas, pyarrow, rosbags) when it reads.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from dadyn.importers.format import InputFormat

if TYPE_CHECKING:
    from dadyn.importers.mapping import ImportMapping
    from dadyn.importers.signals import SourceData

__all__ = ["CsvFormat", "McapFormat", "ParquetFormat", "RosbagFormat"]


class CsvFormat(InputFormat):
    """A CSV log: one row per time stamp, one column per signal."""

    name = "csv"
    mapping_kind = "tabular"
    help = "Import a CSV log."

    def read(self, path: Path, mapping: ImportMapping) -> SourceData:
        from dadyn.importers.tabular import read_tabular

        return read_tabular(path, "csv", mapping)


class ParquetFormat(InputFormat):
    """A Parquet log, laid out as a CSV one."""

    name = "parquet"
    mapping_kind = "tabular"
    help = "Import a Parquet log."

    def read(self, path: Path, mapping: ImportMapping) -> SourceData:
        from dadyn.importers.tabular import read_tabular

        return read_tabular(path, "parquet", mapping)


class RosbagFormat(InputFormat):
    """A ROS 1 ``.bag`` file, a ROS 2 bag folder, or a bare ``.mcap`` file."""

    name = "rosbag"
    mapping_kind = "rosbag"
    help = "Import a ROS 1 or ROS 2 bag, or a bare MCAP file."
    argument = "BAG"
    argument_help = "A ROS 1 .bag file, a ROS 2 bag folder, or a bare .mcap file."

    def read(self, path: Path, mapping: ImportMapping) -> SourceData:
        from dadyn.importers.rosbag import read_rosbag

        return read_rosbag(path, mapping)


class McapFormat(RosbagFormat):
    """A bare MCAP file of ROS 2 messages, read as a bag is."""

    name = "mcap"
    help = "Import a bare MCAP file of ROS 2 messages (Foxglove, the mcap CLI, any logger)."
    argument = "MCAP"
    argument_help = "An .mcap file (with or without a ROS 2 bag's metadata.yaml beside it)."
