"""Bare MCAP files (as Foxglove, the ``mcap`` CLI or a non-ROS logger writes them): read like a
ROS 2 bag, without the bag's ``metadata.yaml``.

The file's channels are the topics and its ``ros2msg`` schemas define the message types;
rosbags' type store deserializes the CDR messages, as it does a bag's, so a bare file and the
same file inside a bag folder give the same signals.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO, Any

from dadyn.importers.errors import Issue, SourceError
from dadyn.importers.mapping import normalize_msgtype

__all__ = ["McapConnection", "McapFile", "McapTopic"]

_ROS2MSG = "ros2msg"
_CDR = "cdr"


@dataclass(frozen=True)
class McapTopic:
    """A topic's message type and message count (as rosbags' ``TopicInfo``)."""

    msgtype: str
    msgcount: int


@dataclass(frozen=True)
class McapConnection:
    """One channel of the file (as rosbags' ``Connection``)."""

    topic: str
    msgtype: str
    channel_id: int
    problem: str | None
    """Why dadyn cannot decode its messages (``None`` if it can)."""


class McapFile:
    """The part of rosbags' ``AnyReader`` that :func:`~dadyn.importers.rosbag.read_rosbag`
    uses, over one bare MCAP file: ``topics``, ``connections``, ``typestore``, ``messages``
    and ``deserialize``.

    Parameters
    ----------
    path
        The ``.mcap`` file.
    default_typestore
        The types to use when the file has no schemas (as ``AnyReader``: a file's own
        schemas replace it).
    """

    def __init__(self, path: Path, default_typestore: Any) -> None:
        self.path = path
        self.typestore = default_typestore
        self.topics: dict[str, McapTopic] = {}
        self.connections: list[McapConnection] = []
        self._handle: IO[bytes] | None = None
        self._reader: Any = None

    def __enter__(self) -> McapFile:
        from mcap.exceptions import McapError
        from mcap.reader import make_reader

        self._handle = self.path.open("rb")
        try:
            self._reader = make_reader(self._handle)
            self._index()
        except (McapError, ValueError, EOFError) as exc:
            self._handle.close()
            raise SourceError(
                Issue(str(self.path), None, f"cannot read the MCAP file: {_describe(exc)}")
            ) from exc
        return self

    def __exit__(self, *exc_info: object) -> None:
        if self._handle is not None:
            self._handle.close()

    def _index(self) -> None:
        """Channels, schemas and message counts: from the summary, else from one scan."""
        summary = self._reader.get_summary()
        if summary is not None and summary.statistics is not None:
            counts = dict(summary.statistics.channel_message_counts)
            channels, schemas = summary.channels, summary.schemas
        else:
            counts, channels, schemas = {}, {}, {}
            for schema, channel, _ in self._reader.iter_messages():
                counts[channel.id] = counts.get(channel.id, 0) + 1
                channels[channel.id] = channel
                if schema is not None:
                    schemas[schema.id] = schema
        types: dict[str, Any] = {}
        for cid, channel in sorted(channels.items()):
            schema = schemas.get(channel.schema_id)
            msgtype = normalize_msgtype(schema.name) if schema is not None else ""
            problem = _problem(channel.message_encoding, schema)
            if problem is None:
                problem = _parse(schema.data, msgtype, types)
            self.connections.append(McapConnection(channel.topic, msgtype, cid, problem))
            n = counts.get(cid, 0)
            seen = self.topics.get(channel.topic)
            self.topics[channel.topic] = McapTopic(msgtype, n + (seen.msgcount if seen else 0))
        if types:
            from rosbags.typesys import Stores, get_typestore

            self.typestore = get_typestore(Stores.EMPTY)
            self.typestore.register(types)

    def check_decodable(self, topics: Iterable[str]) -> None:
        """Refuse the mapped topics whose messages dadyn cannot decode, one line each."""
        mapped = set(topics)
        issues = [
            Issue(str(self.path), f"topic {c.topic!r}", c.problem)
            for c in self.connections
            if c.topic in mapped and c.problem is not None
        ]
        if issues:
            raise SourceError(issues)

    def messages(
        self, connections: Iterable[McapConnection]
    ) -> Iterator[tuple[McapConnection, int, bytes]]:
        """The messages of ``connections`` in log-time order: (connection, log time [ns],
        CDR bytes)."""
        by_id = {c.channel_id: c for c in connections}
        topics = sorted({c.topic for c in by_id.values()})
        for _, channel, message in self._reader.iter_messages(topics=topics):
            if channel.id in by_id:
                yield by_id[channel.id], message.log_time, message.data

    def deserialize(self, raw: bytes, msgtype: str) -> object:
        """One CDR message as rosbags' message object."""
        from rosbags.serde import SerdeError

        try:
            return self.typestore.deserialize_cdr(raw, msgtype)
        except SerdeError as exc:
            raise ValueError(f"cannot deserialize a {msgtype} message: {exc}") from exc


def _describe(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}" if str(exc) else type(exc).__name__


def _problem(message_encoding: str, schema: Any) -> str | None:
    """Why a channel's messages are not ROS 2 messages dadyn decodes (``None`` if they are)."""
    if message_encoding == _CDR and schema is not None and schema.encoding == _ROS2MSG:
        return None
    what = (
        "no schema"
        if schema is None
        else f"schema {schema.name!r} ({schema.encoding or 'no'} encoding)"
    )
    return (
        f"cannot decode its messages: {message_encoding or 'unknown'}-encoded with {what}; "
        f"dadyn reads ROS 2 messages ({_CDR} with a {_ROS2MSG} schema)"
    )


def _parse(data: bytes, msgtype: str, types: dict[str, Any]) -> str | None:
    """Add a ``ros2msg`` schema's types to ``types``; why it does not parse, if it does not."""
    from rosbags.typesys import TypesysError, get_types_from_msg

    try:
        types.update(get_types_from_msg(data.decode(), msgtype))
    except (TypesysError, UnicodeDecodeError) as exc:
        return f"cannot decode its messages: schema {msgtype!r} does not parse: {exc}"
    return None
