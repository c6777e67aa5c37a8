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

Reading is a streaming pass over the records in file order, so a file without summary or footer
(a recorder killed by SIGKILL) is readable up to its last complete chunk, and says so.
"""

from __future__ import annotations

import io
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


@dataclass
class _Channel:
    topic: Topic
    channel_id: int
    count: int = 0


class BagWriter:
    """Write CDR messages of contract topics to ``<directory>/<name>_0.mcap`` and ``metadata.yaml``.

    Messages go into zstd-compressed chunks of ``chunk_size`` bytes; a process killed mid-run
    leaves every finished chunk readable. ``close`` writes the summary and ``metadata.yaml``.
    """

    def __init__(self, directory: Path, topics: Sequence[Topic], chunk_size: int = 256 * 1024):
        from mcap.writer import CompressionType, Writer

        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.directory / f"{self.directory.name}_0.mcap"
        if self.mcap_path.exists():
            raise LogError(f"{self.mcap_path}: a log is already there; expected a new run directory")
        self._file = open(self.mcap_path, "wb")
        self._writer = Writer(_FlushingStream(self._file), chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="ship-bridge")
        self._channels: dict[str, _Channel] = {}
        self._first: int | None = None
        self._last: int | None = None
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

    def write(self, topic_name: str, cdr: bytes, log_time_ns: int) -> None:
        """Append one serialized message with its log time [ns]."""
        ch = self._channels[topic_name]
        self._writer.add_message(channel_id=ch.channel_id, log_time=log_time_ns, data=cdr, publish_time=log_time_ns, sequence=ch.count)
        ch.count += 1
        self._first = log_time_ns if self._first is None else min(self._first, log_time_ns)
        self._last = log_time_ns if self._last is None else max(self._last, log_time_ns)

    @property
    def counts(self) -> dict[str, int]:
        return {name: ch.count for name, ch in self._channels.items()}

    def close(self, custom_data: dict[str, str] | None = None) -> Path:
        """Finish the MCAP (rosbag2 metadata record, summary, footer) and write ``metadata.yaml``.

        Returns the log directory.
        """
        info = self._bag_information(dict(custom_data or {}))
        serialized = yaml.safe_dump(info, sort_keys=False)
        self._writer.add_metadata(ROSBAG2_RECORD, {"serialized_metadata": serialized, "ROS_DISTRO": ROS_DISTRO})
        self._writer.finish()
        self._file.close()
        (self.directory / "metadata.yaml").write_text(yaml.safe_dump({"rosbag2_bagfile_information": info}, sort_keys=False))
        return self.directory

    def _bag_information(self, custom_data: dict[str, str]) -> dict[str, Any]:
        """``rosbag2_bagfile_information`` (metadata version 9) of what was written."""
        start = self._first or 0
        duration = (self._last or 0) - start
        total = sum(ch.count for ch in self._channels.values())
        return {
            "version": METADATA_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {
                    "topic_metadata": {
                        "name": ch.topic.name,
                        "type": ch.topic.type_name,
                        "serialization_format": "cdr",
                        "offered_qos_profiles": [ch.topic.qos.to_rosbag2()],
                        "type_description_hash": type_hash(ch.topic.type_name),
                    },
                    "message_count": ch.count,
                }
                for ch in self._channels.values()
                if ch.count > 0  # rosbags skips a topic listed with 0 messages
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.mcap_path.name],
            "files": [
                {
                    "path": self.mcap_path.name,
                    "starting_time": {"nanoseconds_since_epoch": start},
                    "duration": {"nanoseconds": duration},
                    "message_count": total,
                }
            ],
            "custom_data": custom_data,
            "ros_distro": ROS_DISTRO,
        }


def mcap_file(log: str | Path) -> Path:
    """The ``.mcap`` file of a log directory (or the file itself).

    Raises
    ------
    LogError
        If the path does not exist, the directory holds no ``.mcap``, or the file is empty.
    """
    p = Path(log)
    if p.is_dir():
        files = sorted(p.glob("*.mcap"))
        if not files:
            raise LogError(f"{p}: no .mcap file in the log directory")
        p = files[0]
    if not p.is_file():
        raise LogError(f"{p}: no such log")
    if p.stat().st_size == 0:
        raise LogError(f"{p}: empty file")
    return p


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
class Log:
    """The readable content of an MCAP log.

    Attributes
    ----------
    path : Path
        The ``.mcap`` file.
    channels : dict
        ``{topic: LogChannel}``.
    messages : tuple of RawMessage
        In log-time order; messages with equal log times keep the file (arrival) order, which in
        lockstep is the causal order (a setpoint before the state it applies to).
    truncated : bool
        The file has no footer: it was read up to its last complete chunk.
    problem : str
        Why reading stopped before a footer ("" for a complete file).
    records : dict
        MCAP Metadata records by name (``rosbag2``: ``serialized_metadata``, ``ROS_DISTRO``).
    """

    path: Path
    channels: dict[str, LogChannel]
    messages: tuple[RawMessage, ...]
    truncated: bool = False
    problem: str = ""
    records: dict[str, dict[str, str]] = field(default_factory=dict)

    def counts(self) -> dict[str, int]:
        """Messages per topic (every channel, 0 for a channel without messages)."""
        out = {t: 0 for t in self.channels}
        for m in self.messages:
            out[m.topic] += 1
        return out

    def select(self, topics: Optional[Iterable[str]]) -> tuple[RawMessage, ...]:
        """Messages of ``topics`` (all if None), in log order."""
        if topics is None:
            return self.messages
        wanted = set(topics)
        return tuple(m for m in self.messages if m.topic in wanted)


def _read_records(path: Path, data: bytes) -> tuple[list, Optional[str]]:
    """Every record of an MCAP in file order, and why the stream ended early (None at the footer)."""
    from mcap.exceptions import McapError
    from mcap.stream_reader import StreamReader

    records: list = []
    try:
        for record in StreamReader(io.BytesIO(data), validate_crcs=True).records:
            records.append(record)
    except (McapError, struct.error, EOFError) as exc:  # a record cut short or corrupt
        return records, f"{type(exc).__name__}: {exc}".rstrip(": ")
    return records, None


def load_log(log: str | Path, allow_truncated: bool = True) -> Log:
    """Read an MCAP log (directory or ``.mcap``) in one streaming pass over its records.

    No summary or index is needed, so a file whose writer was killed (no summary, no footer) is read
    up to its last complete chunk; a :class:`TruncatedLogWarning` says so.

    Parameters
    ----------
    log : str or Path
    allow_truncated : bool
        If False, a truncated file raises instead of warning.

    Raises
    ------
    LogError
        Missing or empty log, not an MCAP file, a profile other than ``ros2``, a corrupt complete
        file, or (with ``allow_truncated=False``) a truncated one.
    """
    from mcap.records import Channel, Footer, Header, Message, Metadata, Schema

    path = mcap_file(log)
    data = path.read_bytes()
    if not data.startswith(MCAP_MAGIC):
        raise LogError(f"{path}: not a readable MCAP file (it does not start with the MCAP magic bytes)")
    records, problem = _read_records(path, data)
    if not records or not isinstance(records[0], Header):
        raise LogError(f"{path}: truncated MCAP: the file ends before its header record ({problem})")
    profile = records[0].profile
    if profile != "ros2":
        raise LogError(f"{path}: MCAP profile is {profile!r}, expected 'ros2' (not a ROS 2 log)")
    complete = problem is None and isinstance(records[-1], Footer)
    if problem is not None and data.endswith(MCAP_MAGIC):
        raise LogError(f"{path}: corrupt MCAP file: it has a footer but a record cannot be read ({problem})")
    schemas: dict[int, Any] = {}
    by_id: dict[int, LogChannel] = {}
    messages: list[RawMessage] = []
    metadata: dict[str, dict[str, str]] = {}
    for record in records:
        if isinstance(record, Schema):
            schemas[record.id] = record
        elif isinstance(record, Channel) and record.id not in by_id:
            schema = schemas.get(record.schema_id)
            by_id[record.id] = LogChannel(record.topic, schema.name if schema else "", record.message_encoding,
                                          dict(record.metadata), schema)
        elif isinstance(record, Message):
            channel = by_id.get(record.channel_id)
            if channel is None:
                raise LogError(f"{path}: corrupt MCAP file: a message refers to channel {record.channel_id}, which was never defined")
            messages.append(RawMessage(channel.topic, record.log_time, bytes(record.data)))
        elif isinstance(record, Metadata):
            metadata[record.name] = dict(record.metadata)
    messages.sort(key=lambda m: m.log_time)  # stable: file order within one log time
    result = Log(path, {c.topic: c for c in by_id.values()}, tuple(messages), not complete, problem or "", metadata)
    if not complete:
        end = f"up to log time {messages[-1].log_time * 1e-9:.3f} s" if messages else "with no complete chunk"
        text = (f"{path}: truncated MCAP (no footer: was the recorder killed?); {len(messages)} messages readable "
                f"{end}; reading stopped at: {problem or 'end of file'}")
        if not allow_truncated:
            raise LogError(text)
        warnings.warn(text, TruncatedLogWarning, stacklevel=2)
    return result


def read_raw(log: str | Path, topics: Sequence[str] | None = None, allow_truncated: bool = True) -> Iterator[RawMessage]:
    """Yield the stored messages (CDR bytes) of ``topics`` in log-time order; see :func:`load_log`."""
    yield from load_log(log, allow_truncated).select(topics)


def read_messages(log: str | Path, topics: Sequence[str] | None = None, allow_truncated: bool = True) -> Iterator[tuple[str, int, Any]]:
    """Yield ``(topic, log_time_ns, decoded message)`` in log-time order, decoded with the log's own schemas.

    A truncated file (recorder killed) yields its readable prefix with a :class:`TruncatedLogWarning`.

    Raises
    ------
    LogError
        See :func:`load_log`; also a message its schema cannot decode.
    """
    from mcap_ros2.decoder import DecoderFactory

    contents = load_log(log, allow_truncated)
    factory = DecoderFactory()
    decoders = {}
    for m in contents.select(topics):
        decode = decoders.get(m.topic)
        if decode is None:
            ch = contents.channels[m.topic]
            decode = factory.decoder_for(ch.message_encoding, ch.schema)
            if decode is None:
                raise LogError(f"{contents.path}: topic {m.topic} ({ch.type_name or 'no schema'}, encoding "
                               f"{ch.message_encoding!r}) has no ros2msg schema to decode it with")
            decoders[m.topic] = decode
        try:
            yield m.topic, m.log_time, decode(m.data)
        except Exception as exc:  # the CDR decoder raises assorted errors on bad bytes
            raise LogError(f"{contents.path}: message on {m.topic} at log time {m.log_time} ns does not decode as "
                           f"{contents.channels[m.topic].type_name}: {exc}") from None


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


def check_metadata(log_dir: str | Path, contents: Optional[Log] = None) -> Log:
    """Check that a log directory's ``metadata.yaml`` agrees with its MCAP; return the MCAP's content.

    Compared: version, storage, file list, total and per-topic counts, topics (every channel with
    messages must be listed, every listed topic must exist), types, QoS profiles and type hashes,
    start time and duration.

    Raises
    ------
    LogError
        Listing every disagreement (or the missing/unreadable metadata.yaml).
    """
    directory = Path(log_dir)
    contents = contents or load_log(directory)
    info = _metadata_yaml(directory)
    meta_path = directory / "metadata.yaml"
    problems: list[str] = []
    try:
        if info["version"] > METADATA_VERSION:
            problems.append(f"version {info['version']} is newer than {METADATA_VERSION} (Jazzy)")
        if info["storage_identifier"] != "mcap":
            problems.append(f"storage_identifier is {info['storage_identifier']!r}, expected 'mcap'")
        if contents.path.name not in [Path(p).name for p in info["relative_file_paths"]]:
            problems.append(f"relative_file_paths {info['relative_file_paths']} does not name {contents.path.name}")
        counts = contents.counts()
        total = sum(counts.values())
        if info["message_count"] != total:
            problems.append(f"message_count is {info['message_count']}, the MCAP holds {total}")
        if contents.messages:
            start = contents.messages[0].log_time
            duration = max(m.log_time for m in contents.messages) - start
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
