"""rosbag2-style MCAP logs on ``mcap`` and ``mcap_ros2``, plus what no library does: crash safety and recovery.

A log is a directory ``logs/<run>/`` of ``<run>_0.mcap`` (``<run>_1.mcap``, ... after a recorder restart) and a
``metadata.yaml`` (rosbag2 version 9, as ``ros2 bag`` of Jazzy needs it). The MCAP is laid out as rosbag2's MCAP
plugin writes it: profile ``ros2``, ``ros2msg`` schemas named ``pkg/msg/Type``, ``cdr`` messages, channel metadata
``offered_qos_profiles`` and ``topic_type_hash``, a ``rosbag2`` Metadata record. ``mcap`` writes and reads it
(summary, statistics, messages in log-time order chunk by chunk), ``mcap_ros2`` decodes. Own code only for what
they lack: each chunk handed to the OS at once and at least once a wall second, ``metadata.yaml`` kept current
(a SIGKILL loses about a second); a file without footer re-indexed (for reading, or in place by :func:`reindex`).
The schemas come from :mod:`ship_bridge.schemas`; :mod:`ship_bridge.log_check` checks ``metadata.yaml`` against the files.
"""

from __future__ import annotations

import io
import os
import struct
import tempfile
import time
import warnings
from contextlib import contextmanager
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import IO, Any, Iterator, Optional, Sequence

import yaml
from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Header, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from ship_bridge.schemas import message_definition, type_hash
from ship_msgs.topics import Topic

ROS_DISTRO = "jazzy"
METADATA_VERSION = 9
ROSBAG2_RECORD = "rosbag2"  #: the MCAP Metadata record rosbag2 writes on close
MCAP_MAGIC = b"\x89MCAP0\r\n"
CHUNK_SIZE = 256 * 1024  # bytes of messages per chunk, before compression
_READ_ERRORS = (McapError, struct.error, EOFError, ValueError)  # what mcap raises on a record cut short or corrupt


class LogError(ValueError):
    """A log that is missing, empty, truncated, not ros2, or inconsistent with its metadata."""


class TruncatedLogWarning(UserWarning):
    """A log read up to its last complete chunk: the file has no footer (the recorder was killed)."""


@dataclass(frozen=True)
class LogChannel:
    """One MCAP channel: topic, type, ``message_encoding`` (``cdr``), channel ``metadata`` (``offered_qos_profiles``
    YAML, ``topic_type_hash``) and the ``schema`` record (``ros2msg`` text, to decode without installed types)."""

    topic: str
    type_name: str
    message_encoding: str
    metadata: dict[str, str]
    schema: Any = None

    @property
    def offered_qos_profiles(self) -> list[dict[str, Any]]:
        """The channel's QoS profiles (rosbag2 v9 dicts); empty if the channel has none."""
        return list(yaml.safe_load(self.metadata.get("offered_qos_profiles") or "[]") or [])

    def rosbag2(self) -> dict[str, Any]:
        """The channel as a ``topic_metadata`` of ``metadata.yaml``."""
        return {"name": self.topic, "type": self.type_name, "serialization_format": self.message_encoding,
                "offered_qos_profiles": self.offered_qos_profiles, "type_description_hash": self.metadata.get("topic_type_hash", "")}


@dataclass(frozen=True)
class RawMessage:
    """One message as stored: topic, log time [ns of sim time] and CDR bytes."""

    topic: str
    log_time: int
    data: bytes


@dataclass(frozen=True)
class LogInfo:
    """What a log (or one of its files) holds, without its messages (:func:`scan_log`): ``path`` the first ``.mcap``,
    ``files`` all in order; ``channels`` ``{topic: LogChannel}``; ``counts`` per topic (0 for a channel without);
    ``start``/``end`` the first and last log time [ns] (None without messages); ``truncated``: a file had no footer
    and was read up to its last complete chunk, ``problem`` why; ``records`` the MCAP Metadata records by name."""

    path: Path
    files: tuple[Path, ...]
    channels: dict[str, LogChannel]
    counts: dict[str, int]
    start: Optional[int]
    end: Optional[int]
    truncated: bool = False
    problem: str = ""
    records: dict[str, dict[str, str]] = field(default_factory=dict)


@dataclass(frozen=True)
class Log(LogInfo):
    """A log with its ``messages`` in memory (:func:`load_log`), for small logs and tests: in log-time order, equal
    log times in file (arrival) order, which in lockstep is the causal order (a setpoint before its state)."""

    messages: tuple[RawMessage, ...] = ()


def _merge(parts: Sequence[LogInfo]) -> LogInfo:
    """One :class:`LogInfo` for a log's files."""
    channels, counts, records = {}, {}, {}
    for part in parts:
        for topic, ch in part.channels.items():
            channels.setdefault(topic, ch)
            counts[topic] = counts.get(topic, 0) + part.counts[topic]
        records.update(part.records)
    starts, ends = [p.start for p in parts if p.start is not None], [p.end for p in parts if p.end is not None]
    problem = "; ".join(p.problem for p in parts if p.truncated)
    return LogInfo(parts[0].path, tuple(f for p in parts for f in p.files), channels, counts, min(starts, default=None),
                   max(ends, default=None), bool(problem), problem, records)


def bag_information(files: Sequence[LogInfo], custom_data: dict[str, str] | None = None) -> dict[str, Any]:
    """``rosbag2_bagfile_information`` (metadata version 9) of a bag's files."""
    bag = _merge(files)
    return {"version": METADATA_VERSION, "storage_identifier": "mcap", "duration": {"nanoseconds": (bag.end or 0) - (bag.start or 0)},
            "starting_time": {"nanoseconds_since_epoch": bag.start or 0}, "message_count": sum(bag.counts.values()),
            "topics_with_message_count": [{"topic_metadata": bag.channels[t].rosbag2(), "message_count": n}
                                          for t, n in bag.counts.items() if n > 0],  # rosbags skips a topic listed with 0
            "compression_format": "", "compression_mode": "", "relative_file_paths": [f.path.name for f in files],
            "files": [{"path": f.path.name, "starting_time": {"nanoseconds_since_epoch": f.start or 0},
                       "duration": {"nanoseconds": (f.end or 0) - (f.start or 0)}, "message_count": sum(f.counts.values())} for f in files],
            "custom_data": dict(custom_data or {}), "ros_distro": ROS_DISTRO}


def _write_metadata(directory: Path, files: Sequence[LogInfo], custom_data: dict[str, str] | None = None) -> None:
    """Write ``metadata.yaml`` atomically (a reader never sees half a file)."""
    tmp = directory / ".metadata.yaml.tmp"
    tmp.write_text(yaml.safe_dump({"rosbag2_bagfile_information": bag_information(files, custom_data)}, sort_keys=False))
    os.replace(tmp, directory / "metadata.yaml")


class _FlushingFile(io.BufferedWriter):
    """Hands every write to the OS at once, so each chunk the MCAP writer finishes survives a SIGKILL (an unbuffered
    file would not do: the writer relies on complete writes)."""

    def write(self, data) -> int:
        n = super().write(data)
        self.flush()
        return n


class BagWriter:
    """Write CDR messages of contract topics to ``<directory>/<name>_<index>.mcap`` and keep ``metadata.yaml`` current.

    Messages go into zstd chunks of ``chunk_size`` bytes or of ``CHUNK_EVERY`` of wall time, whichever is first: a
    process killed mid-run leaves every finished chunk readable (:func:`reindex` completes the file). ``metadata.yaml``
    lists every file of the bag, rewritten every ``METADATA_EVERY``; ``close`` adds the rosbag2 record and the summary.
    """

    METADATA_EVERY = 2.0  # wall s between updates of metadata.yaml while recording
    CHUNK_EVERY = 1.0  # wall s after which an unfinished chunk is written anyway: a SIGKILL loses at most this much

    def __init__(self, directory: Path, topics: Sequence[Topic], chunk_size: int = CHUNK_SIZE, index: int = 0):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.mcap_path = self.directory / f"{self.directory.name}_{index}.mcap"
        if self.mcap_path.exists():
            raise LogError(f"{self.mcap_path}: a log is already there; expected a new run directory or the next file index")
        self._earlier = [_File(p).info for p in sorted(self.directory.glob("*.mcap"), key=_file_index) if _file_index(p)[0] < index]
        self._file = _FlushingFile(io.FileIO(self.mcap_path, "wb"))
        self._writer = Writer(self._file, chunk_size=chunk_size, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros2", library="ship-bridge")
        self._channels, self._ids = {}, {}
        for t in topics:
            qos = yaml.safe_dump([t.qos.to_rosbag2()], sort_keys=False).strip()
            meta = {"offered_qos_profiles": qos, "topic_type_hash": type_hash(t.type_name)}
            self._channels[t.name] = LogChannel(t.name, t.type_name, "cdr", meta)
            schema_id = self._writer.register_schema(t.type_name, "ros2msg", message_definition(t.type_name).encode())
            self._ids[t.name] = self._writer.register_channel(t.name, "cdr", schema_id, meta)
        self._counts = dict.fromkeys(self._channels, 0)
        self._span: list[int] = []  # first and last log time [ns]
        self._next_chunk = time.monotonic() + self.CHUNK_EVERY
        self.write_metadata()

    def write(self, topic_name: str, cdr: bytes, log_time_ns: int) -> None:
        """Append one serialized message with its log time [ns]."""
        n = self._counts[topic_name]
        self._writer.add_message(self._ids[topic_name], log_time_ns, cdr, log_time_ns, sequence=n)
        self._counts[topic_name] = n + 1
        self._span = [min(self._span[0], log_time_ns), max(self._span[1], log_time_ns)] if self._span else [log_time_ns] * 2
        if (n + 1) % 64 == 0:
            self.tick()

    def tick(self) -> None:
        """Write the chunk in progress once it is ``CHUNK_EVERY`` old, and ``metadata.yaml`` every ``METADATA_EVERY``
        (the recorder also calls this from a timer, for quiet topics)."""
        now = time.monotonic()
        if now >= self._next_chunk:
            self._writer.flush()
            self._next_chunk = now + self.CHUNK_EVERY
        if now >= self._next_metadata:
            self.write_metadata()

    @property
    def counts(self) -> dict[str, int]:
        """Messages written so far per topic (a copy)."""
        return dict(self._counts)

    def _files(self) -> list[LogInfo]:
        start, end = self._span or (None, None)
        return [*self._earlier, LogInfo(self.mcap_path, (self.mcap_path,), self._channels, self.counts, start, end)]

    def write_metadata(self) -> None:
        """``metadata.yaml`` for the files so far (this one with what it holds now)."""
        _write_metadata(self.directory, self._files())
        self._next_metadata = time.monotonic() + self.METADATA_EVERY

    def close(self, custom_data: dict[str, str] | None = None) -> Path:
        """Finish the MCAP (rosbag2 metadata record, summary, footer), write ``metadata.yaml``; return the directory."""
        serialized = yaml.safe_dump(bag_information(self._files(), custom_data), sort_keys=False)
        self._writer.add_metadata(ROSBAG2_RECORD, {"serialized_metadata": serialized, "ROS_DISTRO": ROS_DISTRO})
        self._writer.finish()
        self._file.close()
        _write_metadata(self.directory, self._files(), custom_data)
        return self.directory


def _rewrite(path: Path, out: IO[bytes]) -> Optional[str]:
    """Write the readable prefix of an MCAP file into ``out`` as a complete, indexed file; return why reading
    stopped (None at the footer). What ``mcap recover`` of the MCAP command line does: every schema, channel,
    message and metadata record up to the first unreadable one (a recorder killed mid-write leaves one), re-chunked,
    with a summary and a footer.
    """
    w, schemas, channels, problem = None, {}, {}, None
    with open(path, "rb") as f:
        try:
            for r in StreamReader(f, validate_crcs=True).records:
                if w is None:
                    if not isinstance(r, Header):
                        break  # an MCAP starts with its header
                    w = Writer(out, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD)
                    w.start(profile=r.profile, library="ship-bridge recover")
                elif isinstance(r, Schema) and r.id not in schemas:
                    schemas[r.id] = w.register_schema(r.name, r.encoding, r.data)
                elif isinstance(r, Channel) and r.id not in channels:
                    channels[r.id] = w.register_channel(r.topic, r.message_encoding, schemas.get(r.schema_id, 0), dict(r.metadata))
                elif isinstance(r, Message):
                    if r.channel_id not in channels:
                        problem = f"a message on channel {r.channel_id}, which was never defined"
                        break
                    w.add_message(channels[r.channel_id], r.log_time, r.data, r.publish_time, r.sequence)
                elif isinstance(r, Metadata):
                    w.add_metadata(r.name, dict(r.metadata))
        except _READ_ERRORS as exc:
            problem = f"{type(exc).__name__}: {exc}".rstrip(": ")
    if w is None:
        raise LogError(f"{path}: truncated MCAP: the file ends before its header record ({problem})")
    w.finish()
    return problem


class _File:
    """One ``.mcap`` file, read by ``mcap``'s reader: directly when complete, else (no footer: the recorder was killed)
    through a re-indexed copy of its readable prefix in a temporary file. ``info`` is what its summary says."""

    def __init__(self, path: Path):
        self.path, self.summary = path, None
        with open(path, "rb") as f:
            if f.read(len(MCAP_MAGIC)) != MCAP_MAGIC:
                raise LogError(f"{path}: not a readable MCAP file (it does not start with the MCAP magic bytes)")
            f.seek(-len(MCAP_MAGIC), 2)
            if f.read() == MCAP_MAGIC and path.stat().st_size > 2 * len(MCAP_MAGIC):
                try:
                    self._read_summary(f)
                except _READ_ERRORS as exc:
                    raise LogError(f"{path}: corrupt MCAP file: it has a footer but cannot be read ({type(exc).__name__}: {exc})") from None
        self.indexed, self.problem = self.summary is not None and self.summary.statistics is not None, None
        if not self.indexed:
            with self.stream() as f:
                self._read_summary(f)
        if self.profile != "ros2":
            raise LogError(f"{path}: MCAP profile is {self.profile!r}, expected 'ros2' (not a ROS 2 log)")
        st, channels, counts = self.summary.statistics, {}, {}
        for i, ch in self.summary.channels.items():
            schema = self.summary.schemas.get(ch.schema_id)
            name = schema.name if schema else ""
            channels.setdefault(ch.topic, LogChannel(ch.topic, name, ch.message_encoding, dict(ch.metadata), schema))
            counts[ch.topic] = counts.get(ch.topic, 0) + st.channel_message_counts.get(i, 0)
        span = (st.message_start_time, st.message_end_time) if st.message_count else (None, None)
        problem = f"{path.name}: {self.problem}" if self.problem else ""
        self.info = LogInfo(path, (path,), channels, counts, *span, bool(problem), problem, self._records)

    def _read_summary(self, f: IO[bytes]) -> None:
        f.seek(0)
        reader = make_reader(f, validate_crcs=True)
        self.profile, self.summary = reader.get_header().profile, reader.get_summary()
        self._records = {m.name: dict(m.metadata) for m in reader.iter_metadata()}

    @contextmanager
    def stream(self) -> Iterator[IO[bytes]]:
        """The file opened for ``mcap``'s reader, or a re-indexed copy of its readable prefix."""
        if self.indexed:
            with open(self.path, "rb") as f:
                yield f
        else:
            with tempfile.TemporaryFile() as f:
                self.problem = _rewrite(self.path, f)
                f.seek(0)
                yield f

    def messages(self, topics: Optional[set[str]]) -> Iterator[RawMessage]:
        """Messages in log-time order (equal times in file order), chunk by chunk."""
        with self.stream() as f:
            for _, channel, m in make_reader(f, validate_crcs=True).iter_messages(topics=topics, log_time_order=True):
                yield RawMessage(channel.topic, m.log_time, bytes(m.data))

    def truncation(self) -> str:
        upto = f"up to log time {self.info.end * 1e-9:.3f} s" if self.info.end is not None else "with no complete chunk"
        return (f"{self.path}: truncated MCAP (no footer: was the recorder killed?); {sum(self.info.counts.values())} "
                f"messages readable {upto}; reading stopped at: {self.problem}")


def _file_index(path: Path) -> tuple[int, str]:
    """Index of ``<run>_<index>.mcap`` (0 if the name has none), and the name, for ordering."""
    tail = path.stem.rsplit("_", 1)[-1]
    return (int(tail) if tail.isdigit() else 0, path.name)


def mcap_files(log: str | Path) -> list[Path]:
    """The ``.mcap`` files of a log, in order (``<run>_0.mcap``, ``<run>_1.mcap``, ...); :class:`LogError` if the path
    does not exist, the directory holds no ``.mcap``, or a file is empty."""
    p = Path(log)
    if not p.exists():
        raise LogError(f"{p}: no such log")
    files = sorted(p.glob("*.mcap"), key=_file_index) if p.is_dir() else [p]
    if not files:
        raise LogError(f"{p}: no .mcap file in the log directory")
    for f in files:
        if f.stat().st_size == 0:
            raise LogError(f"{f}: empty file")
    return files


def mcap_file(log: str | Path) -> Path:
    """The first ``.mcap`` file of a log directory (or the file itself); see :func:`mcap_files`."""
    return mcap_files(log)[0]


def reindex(log_dir: str | Path) -> dict[str, int]:
    """Make a log directory whole again, as ``ros2 bag reindex`` does: rewrite each truncated file as a complete one
    holding its readable prefix, then ``metadata.yaml`` from the files; return the messages kept per file.
    :class:`LogError` if it is not a log directory, or a file is not a ROS 2 MCAP."""
    directory = Path(log_dir)
    if not directory.is_dir():
        raise LogError(f"{directory}: not a log directory")
    files = [_File(p) for p in mcap_files(directory)]
    for f in files:
        if f.info.truncated:
            with open(f.path.with_suffix(".mcap.recovering"), "wb") as out:
                _rewrite(f.path, out)
            os.replace(out.name, f.path)
    infos = [replace(f.info, truncated=False, problem="") for f in files]  # a rewritten file holds what was read of it
    _write_metadata(directory, infos)
    return {i.path.name: sum(i.counts.values()) for i in infos}


def _open(log: str | Path, allow_truncated: bool) -> tuple[LogInfo, list[_File]]:
    """Every file of a log, and what they hold; a truncated one refused or warned about."""
    files = [_File(p) for p in mcap_files(log)]
    for f in files:
        if f.info.truncated and not allow_truncated:
            raise LogError(f.truncation())
        if f.info.truncated:
            warnings.warn(f.truncation(), TruncatedLogWarning, stacklevel=3)
    return _merge([f.info for f in files]), files


def scan_log(log: str | Path, allow_truncated: bool = True) -> LogInfo:
    """Channels, counts and time span of a log (directory or ``.mcap``) from the files' summaries; a file without
    footer (a recorder killed by SIGKILL) is read up to its last complete chunk, with a :class:`TruncatedLogWarning`.

    Raises
    ------
    LogError
        Missing or empty log, not an MCAP file, a profile other than ``ros2``, a corrupt complete file, or (with
        ``allow_truncated=False``) a truncated one.
    """
    return _open(log, allow_truncated)[0]


def read_raw(log: str | Path, topics: Sequence[str] | None = None, allow_truncated: bool = True) -> Iterator[RawMessage]:
    """Yield the stored messages (CDR bytes) of ``topics`` in log-time order, equal log times in file (arrival) order,
    chunk by chunk: memory does not grow with the log. Truncated files and errors as in :func:`scan_log`."""
    wanted = set(topics) if topics is not None else None
    for f in _open(log, allow_truncated)[1]:
        yield from f.messages(wanted)


def load_log(log: str | Path, allow_truncated: bool = True) -> Log:
    """A log with all its messages in memory (tests and small logs; :func:`read_raw` streams). Raises as :func:`scan_log`."""
    info, files = _open(log, allow_truncated)
    return Log(**vars(info), messages=tuple(m for f in files for m in f.messages(None)))


def read_messages(log: str | Path, topics: Sequence[str] | None = None, allow_truncated: bool = True) -> Iterator[tuple[str, int, Any]]:
    """Yield ``(topic, log_time_ns, decoded message)`` as :func:`read_raw` orders them, decoded by ``mcap_ros2`` with the
    log's own schemas; :class:`LogError` as :func:`scan_log`, and for a message its schema cannot decode."""
    from mcap_ros2.decoder import DecoderFactory

    (info, files), factory, decoders = _open(log, allow_truncated), DecoderFactory(), {}
    for m in (m for f in files for m in f.messages(set(topics) if topics is not None else None)):
        ch = info.channels[m.topic]
        if m.topic not in decoders:
            decoders[m.topic] = factory.decoder_for(ch.message_encoding, ch.schema)
            if decoders[m.topic] is None:
                raise LogError(f"{info.path}: topic {m.topic} ({ch.type_name or 'no schema'}, encoding {ch.message_encoding!r}) "
                               "has no ros2msg schema to decode it with")
        try:
            yield m.topic, m.log_time, decoders[m.topic](m.data)
        except Exception as exc:  # the CDR decoder raises assorted errors on bad bytes
            raise LogError(f"{info.path}: message on {m.topic} at log time {m.log_time} ns does not decode as "
                           f"{ch.type_name}: {exc}") from None
