"""rosbag2-style MCAP logs: schemas from the installed ``.msg`` files, a writer, ``metadata.yaml``, a reader.

A log is a directory ``logs/<run>/`` holding ``<run>_0.mcap`` and ``metadata.yaml`` (rosbag2
metadata version 9, storage ``mcap``). The MCAP uses profile ``ros2``, ``ros2msg`` schemas (the
type's ``.msg`` text followed by each dependency after a line of 80 ``=`` and ``MSG: pkg/msg/Type``)
and CDR messages, the layout that rosbags, mcap_ros2, Foxglove and ``ros2 bag`` read.

What rosbag2 (Jazzy) expects, checked against its sources (``rosbag2_storage/yaml.hpp``,
``qos.cpp``, ``rosbag2_storage_mcap/src/mcap_storage.cpp``):

- ``metadata.yaml`` version 9: per topic ``offered_qos_profiles`` as a YAML *list* of profiles whose
  policies are strings (``keep_last``, ``reliable``, ``transient_local``, ``automatic``) and
  durations ``{sec, nsec}``; ``type_description_hash``; ``files``, ``custom_data``, ``ros_distro``.
- Each MCAP channel carries ``offered_qos_profiles`` (the same list, serialised to a YAML string) and
  ``topic_type_hash``; schemas are named ``pkg/msg/Type`` with encoding ``ros2msg``.
- A ``rosbag2`` Metadata record holds ``serialized_metadata`` (the bag information as YAML) and
  ``ROS_DISTRO``, as the rosbag2 MCAP plugin writes on close.

Reading streams: a complete file through its chunk index (``mcap``'s reader, one chunk at a time),
a file without summary or footer (a recorder killed by SIGKILL) in one pass up to its last complete
chunk, which it says; memory does not grow with the log. A log directory may hold several files
(``<run>_0.mcap``, ``<run>_1.mcap``, ...), read in order.
"""

from __future__ import annotations

import json
import re
import struct
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable, Iterator, Optional, Sequence

import yaml

from ship_msgs.topics import Topic

PRIMITIVES = frozenset(
    "bool byte char float32 float64 int8 uint8 int16 uint16 int32 uint32 int64 uint64 string wstring".split()
)
SEPARATOR = "=" * 80
ROS_DISTRO = "jazzy"
METADATA_VERSION = 9
#: Name of the MCAP Metadata record rosbag2 writes, and its keys.
ROSBAG2_RECORD = "rosbag2"
MCAP_MAGIC = b"\x89MCAP0\r\n"


class LogError(ValueError):
    """A log that is missing, empty, truncated, not ros2, or inconsistent with its metadata."""


class TruncatedLogWarning(UserWarning):
    """A log read up to its last complete chunk: the file has no footer (the recorder was killed)."""


def _share_file(type_name: str, suffix: str) -> Path:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    pkg, kind, name = type_name.split("/")
    try:
        share = Path(get_package_share_directory(pkg))
    except PackageNotFoundError:
        raise LogError(f"message package {pkg!r} of type {type_name} is not installed") from None
    path = share / kind / f"{name}{suffix}"
    if not path.is_file():
        raise LogError(f"type {type_name} is not installed (no {path})")
    return path


def _dependencies(type_name: str, text: str) -> list[str]:
    pkg = type_name.split("/")[0]
    deps = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        if "=" in line.replace("<=", ""):
            continue  # a constant, "TYPE NAME=VALUE": no dependency
        # strip bounds and array suffixes: string<=5, float64[], int32[3], Foo[<=4]
        base = re.sub(r"<=\d+", "", line.split()[0]).split("[")[0]
        if base in PRIMITIVES:
            continue
        if base == "Header":
            deps.append("std_msgs/msg/Header")
        elif "/" in base:
            p, n = base.split("/")[0], base.split("/")[-1]
            deps.append(f"{p}/msg/{n}")
        else:
            deps.append(f"{pkg}/msg/{base}")
    return deps


def message_definition(type_name: str) -> str:
    """The ``ros2msg`` schema text of ``type_name`` with its dependencies, depth first, each once."""
    root = _share_file(type_name, ".msg").read_text()
    seen: list[str] = []
    pending = _dependencies(type_name, root)
    while pending:
        dep = pending.pop(0)
        if dep in seen or dep == type_name:
            continue
        seen.append(dep)
        pending.extend(_dependencies(dep, _share_file(dep, ".msg").read_text()))
    parts = [root.rstrip("\n")]
    for dep in seen:
        parts += [SEPARATOR, f"MSG: {dep}", _share_file(dep, ".msg").read_text().rstrip("\n")]
    return "\n".join(parts) + "\n"


def type_hash(type_name: str) -> str:
    """The RIHS01 type hash of ``type_name`` from the installed type description."""
    data = json.loads(_share_file(type_name, ".json").read_text())
    for entry in data["type_hashes"]:
        if entry["type_name"] == type_name:
            return entry["hash_string"]
    raise LogError(f"no type hash for {type_name}")


def _qos_yaml(topic: Topic) -> str:
    return yaml.safe_dump([topic.qos.to_rosbag2()], sort_keys=False).strip()


class _FlushingStream:
    """File wrapper that hands every write to the OS at once.

    The MCAP writer keeps messages in memory until a chunk is full and then writes the chunk, so
    flushing each write costs little and makes every finished chunk survive a SIGKILL. (An
    unbuffered file does not work: the writer relies on complete writes.)
    """

    def __init__(self, f):
        self._f = f

    def write(self, data) -> int:
        n = self._f.write(data)
        self._f.flush()
        return n

    def tell(self) -> int:
        return self._f.tell()

    def flush(self) -> None:
        self._f.flush()


@dataclass
class _Channel:
    topic: Topic
    channel_id: int
    count: int = 0


class BagWriter:
    """Write CDR messages of contract topics to ``<directory>/<name>_<index>.mcap`` and keep ``metadata.yaml`` current.

    Messages go into zstd-compressed chunks of ``chunk_size`` bytes, or of a second of wall time,
    whichever is first; a process killed mid-run leaves every finished chunk readable (and
    :func:`reindex` makes the file complete again).
    ``metadata.yaml`` is written at the start and every few seconds, listing every file of the
    bag; ``close`` writes the summary, the rosbag2 record and the final ``metadata.yaml``. A
    recorder restarted after a crash writes the next index into the same directory.
    """

    METADATA_EVERY = 2.0  # wall s between updates of metadata.yaml while recording
    CHUNK_EVERY = 1.0  # wall s after which an unfinished chunk is written anyway: a SIGKILL loses at most this much

    def __init__(self, directory: Path, topics: Sequence[Topic], chunk_size: int = 256 * 1024, index: int = 0):
        import time

        from mcap.writer import CompressionType, Writer

        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.directory / f"{self.directory.name}_{index}.mcap"
        if self.mcap_path.exists():
            raise LogError(f"{self.mcap_path}: a log is already there; expected a new run directory or the next file index")
        self._earlier = [_file_entry(p) for p in sorted(self.directory.glob("*.mcap"), key=_file_index) if _file_index(p)[0] < index]
        self._file = open(self.mcap_path, "wb")
        self._writer = Writer(_FlushingStream(self._file), chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="ship-bridge")
        self._channels: dict[str, _Channel] = {}
        self._first: int | None = None
        self._last: int | None = None
        self._clock = time.monotonic
        self._next_metadata = 0.0
        self._next_chunk = self._clock() + self.CHUNK_EVERY
        for topic in topics:
            schema_id = self._writer.register_schema(
                name=topic.type_name, encoding="ros2msg", data=message_definition(topic.type_name).encode()
            )
            channel_id = self._writer.register_channel(
                topic=topic.name,
                message_encoding="cdr",
                schema_id=schema_id,
                metadata={"offered_qos_profiles": _qos_yaml(topic), "topic_type_hash": type_hash(topic.type_name)},
            )
            self._channels[topic.name] = _Channel(topic, channel_id)
        self.write_metadata()

    def write(self, topic_name: str, cdr: bytes, log_time_ns: int) -> None:
        """Append one serialized message with its log time [ns]."""
        ch = self._channels[topic_name]
        self._writer.add_message(channel_id=ch.channel_id, log_time=log_time_ns, data=cdr, publish_time=log_time_ns, sequence=ch.count)
        ch.count += 1
        self._first = log_time_ns if self._first is None else min(self._first, log_time_ns)
        self._last = log_time_ns if self._last is None else max(self._last, log_time_ns)
        if ch.count % 64 == 0:
            self.tick()

    def tick(self) -> None:
        """Write the chunk in progress once it is ``CHUNK_EVERY`` old, and ``metadata.yaml`` every ``METADATA_EVERY``
        (the recorder also calls this from a timer, for quiet topics)."""
        now = self._clock()
        if now >= self._next_chunk:
            self._writer.flush()
            self._next_chunk = now + self.CHUNK_EVERY
        if now >= self._next_metadata:
            self.write_metadata()

    @property
    def counts(self) -> dict[str, int]:
        return {name: ch.count for name, ch in self._channels.items()}

    def _entry(self) -> dict[str, Any]:
        return {"path": self.mcap_path.name, "start": self._first, "end": self._last,
                "counts": self.counts, "topics": {name: _topic_metadata_of(ch.topic) for name, ch in self._channels.items()}}

    def write_metadata(self) -> None:
        """``metadata.yaml`` for the files so far (this one with what it holds now)."""
        _write_metadata(self.directory, [*self._earlier, self._entry()])
        self._next_metadata = self._clock() + self.METADATA_EVERY

    def close(self, custom_data: dict[str, str] | None = None) -> Path:
        """Finish the MCAP (rosbag2 metadata record, summary, footer) and write ``metadata.yaml``.

        Returns the log directory.
        """
        info = bag_information([*self._earlier, self._entry()], dict(custom_data or {}))
        serialized = yaml.safe_dump(info, sort_keys=False)
        self._writer.add_metadata(ROSBAG2_RECORD, {"serialized_metadata": serialized, "ROS_DISTRO": ROS_DISTRO})
        self._writer.finish()
        self._file.close()
        _write_metadata(self.directory, [*self._earlier, self._entry()], dict(custom_data or {}))
        return self.directory


def _topic_metadata_of(topic: Topic) -> dict[str, Any]:
    return {"name": topic.name, "type": topic.type_name, "serialization_format": "cdr",
            "offered_qos_profiles": [topic.qos.to_rosbag2()], "type_description_hash": type_hash(topic.type_name)}


def bag_information(entries: list[dict[str, Any]], custom_data: dict[str, str] | None = None) -> dict[str, Any]:
    """``rosbag2_bagfile_information`` (metadata version 9) of a bag's files.

    ``entries``: per file, ``path`` (name), ``start``/``end`` log times [ns] (None when empty),
    ``counts`` per topic and ``topics``: the rosbag2 ``topic_metadata`` of each topic.
    """
    starts = [e["start"] for e in entries if e["start"] is not None]
    ends = [e["end"] for e in entries if e["end"] is not None]
    start = min(starts) if starts else 0
    duration = (max(ends) if ends else 0) - start
    counts: dict[str, int] = {}
    topics: dict[str, dict[str, Any]] = {}
    for e in entries:
        for name, n in e["counts"].items():
            counts[name] = counts.get(name, 0) + n
        for name, meta in e["topics"].items():
            topics.setdefault(name, meta)
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(counts.values()),
        "topics_with_message_count": [
            {"topic_metadata": topics[name], "message_count": n}
            for name, n in counts.items() if n > 0  # rosbags skips a topic listed with 0 messages
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [e["path"] for e in entries],
        "files": [
            {
                "path": e["path"],
                "starting_time": {"nanoseconds_since_epoch": e["start"] or 0},
                "duration": {"nanoseconds": (e["end"] or 0) - (e["start"] or 0)},
                "message_count": sum(e["counts"].values()),
            }
            for e in entries
        ],
        "custom_data": dict(custom_data or {}),
        "ros_distro": ROS_DISTRO,
    }


def _write_metadata(directory: Path, entries: list[dict[str, Any]], custom_data: dict[str, str] | None = None) -> None:
    """Write ``metadata.yaml`` atomically (a reader never sees half a file)."""
    import os

    text = yaml.safe_dump({"rosbag2_bagfile_information": bag_information(entries, custom_data)}, sort_keys=False)
    tmp = directory / ".metadata.yaml.tmp"
    tmp.write_text(text)
    os.replace(tmp, directory / "metadata.yaml")


def _file_index(path: Path) -> tuple[int, str]:
    """Index of ``<run>_<index>.mcap`` (0 if the name has none), and the name, for ordering."""
    tail = path.stem.rsplit("_", 1)[-1]
    return (int(tail) if tail.isdigit() else 0, path.name)


def _file_entry(path: Path) -> dict[str, Any]:
    """A :func:`bag_information` entry for one complete ``.mcap`` file, from its summary."""
    f = _File(path)
    by_id = f.channels()
    per_id, start, end = f.counts()
    counts: dict[str, int] = {}
    topics: dict[str, dict[str, Any]] = {}
    for cid, ch in by_id.items():
        counts[ch.topic] = counts.get(ch.topic, 0) + per_id.get(cid, 0)
        topics.setdefault(ch.topic, {"name": ch.topic, "type": ch.type_name, "serialization_format": ch.message_encoding,
                                     "offered_qos_profiles": ch.offered_qos_profiles,
                                     "type_description_hash": ch.metadata.get("topic_type_hash", "")})
    return {"path": path.name, "start": start, "end": end, "counts": counts, "topics": topics}


def recover(path: Path) -> int:
    """Rewrite a truncated ``.mcap`` (no summary, no footer) as a complete file holding its readable prefix.

    What ``mcap recover`` does for the MCAP command line: every schema, channel, message and
    metadata record up to the first unreadable one, re-chunked, with a summary and a footer, so
    that every reader (rosbags, ``ros2 bag``, Foxglove) opens it. Returns the messages kept.

    Raises
    ------
    LogError
        The file is not an MCAP, or not a ROS 2 one.
    """
    import os

    from mcap.records import Channel, Message, Metadata, Schema
    from mcap.writer import CompressionType, Writer

    f = _File(path)
    if not f.truncated:
        return sum(f.counts()[0].values())
    tmp = path.with_suffix(".mcap.recovering")
    schemas: dict[int, int] = {}
    channels: dict[int, int] = {}
    n = 0
    with open(tmp, "wb") as out:
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start(profile=f.profile, library="ship-bridge recover")
        for record in f._records():
            if isinstance(record, Schema) and record.id not in schemas:
                schemas[record.id] = w.register_schema(record.name, record.encoding, record.data)
            elif isinstance(record, Channel) and record.id not in channels:
                channels[record.id] = w.register_channel(record.topic, record.message_encoding, schemas.get(record.schema_id, 0),
                                                         dict(record.metadata))
            elif isinstance(record, Message) and record.channel_id in channels:
                w.add_message(channels[record.channel_id], record.log_time, record.data, record.publish_time, record.sequence)
                n += 1
            elif isinstance(record, Metadata):
                w.add_metadata(record.name, dict(record.metadata))
        w.finish()
    os.replace(tmp, path)
    return n


def reindex(log_dir: str | Path) -> dict[str, int]:
    """Make a log directory whole again, the way ``ros2 bag reindex`` does: recover truncated files, rewrite ``metadata.yaml``.

    Returns the messages kept per file. A complete log is left as it is, except its metadata,
    which is rewritten from the files.

    Raises
    ------
    LogError
        Not a log directory, or a file that is not a ROS 2 MCAP.
    """
    directory = Path(log_dir)
    if not directory.is_dir():
        raise LogError(f"{directory}: not a log directory")
    files = mcap_files(directory)
    kept = {p.name: recover(p) for p in files}
    _write_metadata(directory, [_file_entry(p) for p in files])
    return kept


def mcap_files(log: str | Path) -> list[Path]:
    """The ``.mcap`` files of a log, in order (a directory may hold ``<run>_0.mcap``, ``<run>_1.mcap``, ...).

    Raises
    ------
    LogError
        If the path does not exist, the directory holds no ``.mcap``, or a file is empty.
    """
    p = Path(log)
    if p.is_dir():
        files = sorted(p.glob("*.mcap"), key=_file_index)
        if not files:
            raise LogError(f"{p}: no .mcap file in the log directory")
    elif p.is_file():
        files = [p]
    else:
        raise LogError(f"{p}: no such log")
    for f in files:
        if f.stat().st_size == 0:
            raise LogError(f"{f}: empty file")
    return files


def mcap_file(log: str | Path) -> Path:
    """The first ``.mcap`` file of a log directory (or the file itself); see :func:`mcap_files`."""
    return mcap_files(log)[0]


def message_class(type_name: str, topic: str = "") -> type:
    """The installed Python class of ``pkg/msg/Type``.

    Raises
    ------
    LogError
        If the package or the type is not installed (naming the topic that needs it).
    """
    import importlib

    where = f" of topic {topic}" if topic else ""
    parts = type_name.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise LogError(f"type {type_name!r}{where} is not a ROS 2 message type name (pkg/msg/Type)")
    pkg, _, name = parts
    try:
        module = importlib.import_module(f"{pkg}.msg")
    except ImportError:
        raise LogError(f"type {type_name}{where} is not installed (no Python package {pkg}.msg)") from None
    cls = getattr(module, name, None)
    if cls is None:
        raise LogError(f"type {type_name}{where} is not installed ({pkg}.msg has no {name})")
    return cls


@dataclass(frozen=True)
class LogChannel:
    """One MCAP channel: a topic, its type and what rosbag2 stores with it.

    Attributes
    ----------
    topic, type_name : str
    message_encoding : str
        ``cdr`` for ROS 2.
    metadata : dict
        Channel metadata (``offered_qos_profiles`` YAML string, ``topic_type_hash``).
    schema : mcap.records.Schema or None
        The schema record (``ros2msg`` text), for decoding without installed types.
    """

    topic: str
    type_name: str
    message_encoding: str
    metadata: dict[str, str]
    schema: Any = None

    @property
    def offered_qos_profiles(self) -> list[dict[str, Any]]:
        """The channel's QoS profiles (rosbag2 v9 dicts); empty if the channel has none."""
        text = self.metadata.get("offered_qos_profiles", "")
        return list(yaml.safe_load(text) or []) if text else []


@dataclass(frozen=True)
class RawMessage:
    """One message as stored: topic, log time [ns of sim time] and CDR bytes."""

    topic: str
    log_time: int
    data: bytes


@dataclass(frozen=True)
class LogInfo:
    """What a log holds, without its messages (:func:`scan_log`).

    Attributes
    ----------
    path : Path
        The first ``.mcap`` file.
    files : tuple of Path
        Every ``.mcap`` file, in order.
    channels : dict
        ``{topic: LogChannel}``.
    counts : dict
        Messages per topic (0 for a channel without messages).
    start, end : int or None
        First and last log time [ns]; None without messages.
    truncated : bool
        A file has no footer: it was read up to its last complete chunk.
    problem : str
        Why reading stopped before a footer ("" for complete files).
    records : dict
        MCAP Metadata records by name (``rosbag2``: ``serialized_metadata``, ``ROS_DISTRO``).
    """

    path: Path
    files: tuple[Path, ...]
    channels: dict[str, LogChannel]
    counts: dict[str, int]
    start: Optional[int]
    end: Optional[int]
    truncated: bool = False
    problem: str = ""
    records: dict[str, dict[str, str]] = field(default_factory=dict)

    @property
    def message_count(self) -> int:
        return sum(self.counts.values())


@dataclass(frozen=True)
class Log(LogInfo):
    """A log with its messages in memory (:func:`load_log`): for small logs and tests; use :func:`read_raw` to stream.

    Attributes
    ----------
    messages : tuple of RawMessage
        In log-time order; messages with equal log times keep the file (arrival) order, which in
        lockstep is the causal order (a setpoint before the state it applies to).
    """

    messages: tuple[RawMessage, ...] = ()

    def select(self, topics: Optional[Iterable[str]]) -> tuple[RawMessage, ...]:
        """Messages of ``topics`` (all if None), in log order."""
        if topics is None:
            return self.messages
        wanted = set(topics)
        return tuple(m for m in self.messages if m.topic in wanted)


#: Largest disorder of log times in a file read without its index (a truncated one) [ns]: the recorder
#: logs a message at most one step ahead of the graph's time, so 2 s of sim time is ample.
REORDER_WINDOW_NS = 2_000_000_000


class _File:
    """One ``.mcap`` file: its header checked, read with its index when complete, else streamed."""

    def __init__(self, path: Path):
        from mcap.exceptions import McapError
        from mcap.reader import make_reader

        self.path = path
        with open(path, "rb") as f:
            if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                raise LogError(f"{path}: not a readable MCAP file (it does not start with the MCAP magic bytes)")
            f.seek(-len(MCAP_MAGIC), 2)
            self.ends_with_magic = f.read() == MCAP_MAGIC and path.stat().st_size > 2 * len(MCAP_MAGIC)
        self.summary = None
        if self.ends_with_magic:
            try:
                with open(path, "rb") as f:
                    reader = make_reader(f, validate_crcs=True)
                    self.profile = reader.get_header().profile
                    self.summary = reader.get_summary()
                    self.metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
            except (McapError, struct.error, EOFError, ValueError) as exc:
                raise LogError(f"{path}: corrupt MCAP file: it has a footer but cannot be read ({type(exc).__name__}: {exc})") from None
        if self.summary is None or not self.summary.chunk_indexes:
            self.summary = None
            self.profile, self.metadata, self.problem = self._stream_header()
        else:
            self.problem = None
        if self.profile != "ros2":
            raise LogError(f"{path}: MCAP profile is {self.profile!r}, expected 'ros2' (not a ROS 2 log)")

    def _records(self):
        """Every record in file order and, at the end, why the stream stopped (None at the footer)."""
        from mcap.exceptions import McapError
        from mcap.records import Footer
        from mcap.stream_reader import StreamReader

        last = None
        with open(self.path, "rb") as f:
            try:
                for record in StreamReader(f, validate_crcs=True).records:
                    last = record
                    yield record
            except (McapError, struct.error, EOFError, ValueError) as exc:  # a record cut short or corrupt
                yield f"{type(exc).__name__}: {exc}".rstrip(": ")
                return
        if not isinstance(last, Footer):
            yield "end of file"

    def _stream_header(self) -> tuple[str, dict, Optional[str]]:
        from mcap.records import Header, Metadata

        profile, metadata, problem = None, {}, None
        for record in self._records():
            if isinstance(record, str):
                problem = record
            elif isinstance(record, Header):
                profile = record.profile
            elif isinstance(record, Metadata):
                metadata[record.name] = dict(record.metadata)
        if profile is None:
            raise LogError(f"{self.path}: truncated MCAP: the file ends before its header record ({problem})")
        return profile, metadata, problem

    @property
    def truncated(self) -> bool:
        return self.problem is not None

    def channels(self) -> dict[int, LogChannel]:
        if self.summary is not None:
            return {cid: _channel(ch, self.summary.schemas.get(ch.schema_id)) for cid, ch in self.summary.channels.items()}
        from mcap.records import Channel, Schema

        schemas: dict[int, Any] = {}
        out: dict[int, LogChannel] = {}
        for record in self._records():
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel) and record.id not in out:
                out[record.id] = _channel(record, schemas.get(record.schema_id))
        return out

    def messages(self, topics: Optional[set[str]]) -> Iterator[RawMessage]:
        """Messages in log-time order (equal times in file order), streamed."""
        if self.summary is not None:
            from mcap.reader import make_reader

            with open(self.path, "rb") as f:
                for _, channel, message in make_reader(f, validate_crcs=True).iter_messages(topics=topics, log_time_order=True):
                    yield RawMessage(channel.topic, message.log_time, bytes(message.data))
            return
        yield from self._reordered(topics)

    def _reordered(self, topics: Optional[set[str]]) -> Iterator[RawMessage]:
        """A file without its index, in one pass: a heap holds messages until 2 s of log time have passed them."""
        import heapq

        from mcap.records import Channel, Message

        by_id: dict[int, str] = {}
        heap: list[tuple[int, int, RawMessage]] = []
        newest, seq = None, 0
        for record in self._records():
            if isinstance(record, Channel):
                by_id.setdefault(record.id, record.topic)
            elif isinstance(record, Message):
                topic = by_id.get(record.channel_id)
                if topic is None:
                    raise LogError(f"{self.path}: corrupt MCAP file: a message refers to channel {record.channel_id}, which was never defined")
                newest = record.log_time if newest is None else max(newest, record.log_time)
                if topics is None or topic in topics:
                    heapq.heappush(heap, (record.log_time, seq, RawMessage(topic, record.log_time, bytes(record.data))))
                    seq += 1
                while heap and heap[0][0] < newest - REORDER_WINDOW_NS:
                    yield heapq.heappop(heap)[2]
        while heap:
            yield heapq.heappop(heap)[2]

    def counts(self) -> tuple[dict[int, int], Optional[int], Optional[int]]:
        """Messages per channel id, first and last log time."""
        if self.summary is not None and self.summary.statistics is not None:
            st = self.summary.statistics
            has = st.message_count > 0
            return dict(st.channel_message_counts), st.message_start_time if has else None, st.message_end_time if has else None
        from mcap.records import Message

        counts: dict[int, int] = {}
        start = end = None
        for record in self._records():
            if isinstance(record, Message):
                counts[record.channel_id] = counts.get(record.channel_id, 0) + 1
                start = record.log_time if start is None else min(start, record.log_time)
                end = record.log_time if end is None else max(end, record.log_time)
        return counts, start, end


def _channel(record, schema) -> LogChannel:
    return LogChannel(record.topic, schema.name if schema else "", record.message_encoding, dict(record.metadata), schema)


def _truncation_text(f: _File, n: int, end: Optional[int]) -> str:
    upto = f"up to log time {end * 1e-9:.3f} s" if end is not None else "with no complete chunk"
    return (f"{f.path}: truncated MCAP (no footer: was the recorder killed?); {n} messages readable {upto}; "
            f"reading stopped at: {f.problem}")


def _open(log: str | Path, allow_truncated: bool) -> list[_File]:
    files = [_File(p) for p in mcap_files(log)]
    for f in files:
        if f.truncated and not allow_truncated:
            counts, _, end = f.counts()
            raise LogError(_truncation_text(f, sum(counts.values()), end))
    return files


def scan_log(log: str | Path, allow_truncated: bool = True) -> LogInfo:
    """Channels, counts and time span of a log (directory or ``.mcap``) without keeping its messages.

    A complete file is read from its summary; a file without footer (a recorder killed by SIGKILL)
    is streamed up to its last complete chunk, with a :class:`TruncatedLogWarning`.

    Raises
    ------
    LogError
        Missing or empty log, not an MCAP file, a profile other than ``ros2``, a corrupt complete
        file, or (with ``allow_truncated=False``) a truncated one.
    """
    files = _open(log, allow_truncated)
    channels: dict[str, LogChannel] = {}
    counts: dict[str, int] = {}
    start = end = None
    records: dict[str, dict[str, str]] = {}
    for f in files:
        by_id = f.channels()
        per_id, s0, s1 = f.counts()
        for cid, ch in by_id.items():
            channels.setdefault(ch.topic, ch)
            counts[ch.topic] = counts.get(ch.topic, 0) + per_id.get(cid, 0)
        if s0 is not None:
            start = s0 if start is None else min(start, s0)
            end = s1 if end is None else max(end, s1)
        records.update(f.metadata)
        if f.truncated:
            warnings.warn(_truncation_text(f, sum(per_id.values()), s1), TruncatedLogWarning, stacklevel=2)
    problem = "; ".join(f"{f.path.name}: {f.problem}" for f in files if f.truncated)
    return LogInfo(files[0].path, tuple(f.path for f in files), channels, counts, start, end, any(f.truncated for f in files), problem, records)


def read_raw(log: str | Path, topics: Sequence[str] | None = None, allow_truncated: bool = True) -> Iterator[RawMessage]:
    """Yield the stored messages (CDR bytes) of ``topics`` in log-time order, streamed: memory does not grow with the log.

    A complete file is read chunk by chunk through its index (``mcap``'s own reader); a truncated
    one in one pass up to its last complete chunk (:class:`TruncatedLogWarning`). Equal log times
    keep the file (arrival) order.

    Raises
    ------
    LogError
        See :func:`scan_log`.
    """
    files = _open(log, allow_truncated)
    wanted = set(topics) if topics is not None else None
    for f in files:
        if f.truncated:
            counts, _, end = f.counts()
            warnings.warn(_truncation_text(f, sum(counts.values()), end), TruncatedLogWarning, stacklevel=2)
        yield from f.messages(wanted)


def load_log(log: str | Path, allow_truncated: bool = True) -> Log:
    """A log with all its messages in memory (tests and small logs); :func:`read_raw` streams instead.

    Raises
    ------
    LogError
        See :func:`scan_log`.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TruncatedLogWarning)  # said once, below
        info = scan_log(log, allow_truncated)
        messages = tuple(read_raw(log, None, allow_truncated))
    if info.truncated:
        warnings.warn(f"{info.path}: truncated MCAP (no footer: was the recorder killed?); {len(messages)} messages readable; "
                      f"reading stopped at: {info.problem}", TruncatedLogWarning, stacklevel=2)
    fields = {k: getattr(info, k) for k in LogInfo.__dataclass_fields__}
    return Log(**fields, messages=messages)


def read_messages(log: str | Path, topics: Sequence[str] | None = None, allow_truncated: bool = True) -> Iterator[tuple[str, int, Any]]:
    """Yield ``(topic, log_time_ns, decoded message)`` in log-time order, decoded with the log's own schemas, streamed.

    A truncated file (recorder killed) yields its readable prefix with a :class:`TruncatedLogWarning`.

    Raises
    ------
    LogError
        See :func:`scan_log`; also a message its schema cannot decode.
    """
    from mcap_ros2.decoder import DecoderFactory

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TruncatedLogWarning)  # read_raw says it
        info = scan_log(log, allow_truncated)
    factory = DecoderFactory()
    decoders = {}
    for m in read_raw(log, topics, allow_truncated):
        decode = decoders.get(m.topic)
        if decode is None:
            ch = info.channels[m.topic]
            decode = factory.decoder_for(ch.message_encoding, ch.schema)
            if decode is None:
                raise LogError(f"{info.path}: topic {m.topic} ({ch.type_name or 'no schema'}, encoding "
                               f"{ch.message_encoding!r}) has no ros2msg schema to decode it with")
            decoders[m.topic] = decode
        try:
            yield m.topic, m.log_time, decode(m.data)
        except Exception as exc:  # the CDR decoder raises assorted errors on bad bytes
            raise LogError(f"{info.path}: message on {m.topic} at log time {m.log_time} ns does not decode as "
                           f"{info.channels[m.topic].type_name}: {exc}") from None


def _metadata_yaml(directory: Path) -> dict[str, Any]:
    path = directory / "metadata.yaml"
    if not path.is_file():
        raise LogError(f"{directory}: no metadata.yaml (the recorder did not finish the log)")
    try:
        doc = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise LogError(f"{path}: not valid YAML ({exc})") from None
    if not isinstance(doc, dict) or not isinstance(doc.get("rosbag2_bagfile_information"), dict):
        raise LogError(f"{path}: expected a mapping 'rosbag2_bagfile_information'")
    return doc["rosbag2_bagfile_information"]


def check_metadata(log_dir: str | Path, contents: Optional[LogInfo] = None) -> LogInfo:
    """Check that a log directory's ``metadata.yaml`` agrees with its MCAP; return what the MCAP holds.

    Compared: version, storage, file list, total and per-topic counts, topics (every channel with
    messages must be listed, every listed topic must exist), types, QoS profiles and type hashes,
    start time and duration.

    Raises
    ------
    LogError
        Listing every disagreement (or the missing/unreadable metadata.yaml).
    """
    directory = Path(log_dir)
    contents = contents or scan_log(directory)
    info = _metadata_yaml(directory)
    meta_path = directory / "metadata.yaml"
    problems: list[str] = []
    try:
        if info["version"] > METADATA_VERSION:
            problems.append(f"version {info['version']} is newer than {METADATA_VERSION} (Jazzy)")
        if info["storage_identifier"] != "mcap":
            problems.append(f"storage_identifier is {info['storage_identifier']!r}, expected 'mcap'")
        listed_files = [Path(p).name for p in info["relative_file_paths"]]
        if listed_files != [f.name for f in contents.files]:
            problems.append(f"relative_file_paths {info['relative_file_paths']} does not name the log's files {[f.name for f in contents.files]}")
        counts = contents.counts
        total = sum(counts.values())
        if info["message_count"] != total:
            problems.append(f"message_count is {info['message_count']}, the MCAP holds {total}")
        if contents.start is not None:
            start = contents.start
            duration = contents.end - start
            if info["starting_time"]["nanoseconds_since_epoch"] != start:
                problems.append(f"starting_time is {info['starting_time']['nanoseconds_since_epoch']} ns, the MCAP starts at {start} ns")
            if info["duration"]["nanoseconds"] != duration:
                problems.append(f"duration is {info['duration']['nanoseconds']} ns, the MCAP spans {duration} ns")
        listed = set()
        for entry in info["topics_with_message_count"]:
            meta = entry["topic_metadata"]
            name = meta["name"]
            listed.add(name)
            ch = contents.channels.get(name)
            if ch is None:
                problems.append(f"topic {name} is listed but the MCAP has no such channel")
                continue
            if meta["type"] != ch.type_name:
                problems.append(f"topic {name} has type {meta['type']}, the MCAP says {ch.type_name}")
            if entry["message_count"] != counts[name]:
                problems.append(f"topic {name} has message_count {entry['message_count']}, the MCAP holds {counts[name]}")
            if meta.get("serialization_format") != ch.message_encoding:
                problems.append(f"topic {name} has serialization_format {meta.get('serialization_format')!r}, the MCAP says {ch.message_encoding!r}")
            if meta.get("offered_qos_profiles") != ch.offered_qos_profiles:
                problems.append(f"topic {name}: offered_qos_profiles differ from the MCAP channel's (rosbags would then read no messages)")
            if meta.get("type_description_hash", "") != ch.metadata.get("topic_type_hash", ""):
                problems.append(f"topic {name}: type_description_hash differs from the MCAP channel's topic_type_hash")
        unlisted = sorted(t for t, n in counts.items() if n > 0 and t not in listed)
        if unlisted:
            problems.append(f"topics {unlisted} have messages in the MCAP but are not listed")
    except (KeyError, TypeError) as exc:
        raise LogError(f"{meta_path}: malformed rosbag2 metadata (missing or wrong key {exc})") from None
    if problems:
        raise LogError(f"{meta_path} disagrees with {contents.path.name}: " + "; ".join(problems))
    return contents
