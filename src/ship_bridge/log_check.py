"""A log directory's ``metadata.yaml`` checked against its MCAP files: the validator replay and the tests use, apart
from the log's reader and writer (:mod:`ship_bridge.bag`)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import yaml

from ship_bridge.bag import METADATA_VERSION, LogError, LogInfo, bag_information, scan_log


def check_metadata(log_dir: str | Path, contents: Optional[LogInfo] = None) -> LogInfo:
    """Check that a log directory's ``metadata.yaml`` agrees with its MCAP; return what the MCAP holds.

    Compared with what :func:`ship_bridge.bag.bag_information` makes of the files: version, storage, file names, start time,
    duration, total and per-topic counts, and each topic's ``topic_metadata`` (type, format, QoS profiles, type
    hash: rosbags reads no messages of a topic whose QoS differ); every channel with messages must be listed.
    Raises :class:`~ship_bridge.bag.LogError` listing every disagreement (or for a missing, unreadable or malformed metadata.yaml).
    """
    path, contents = Path(log_dir) / "metadata.yaml", contents or scan_log(log_dir)
    if not path.is_file():
        raise LogError(f"{log_dir}: no metadata.yaml (the recorder did not finish the log)")
    want = {**bag_information([contents]), "relative_file_paths": [f.name for f in contents.files]}
    try:
        info = yaml.safe_load(path.read_text())["rosbag2_bagfile_information"]
        problems = [f"version {info['version']} is newer than {METADATA_VERSION} (Jazzy)"] if info["version"] > METADATA_VERSION else []
        got = {**info, "relative_file_paths": [Path(p).name for p in info["relative_file_paths"]]}
        problems += [f"{key} is {got[key]}, the MCAP says {want[key]}" for key in
                     ("storage_identifier", "relative_file_paths", "message_count", "starting_time", "duration") if got[key] != want[key]]
        listed = {e["topic_metadata"]["name"]: {"message_count": e["message_count"], **e["topic_metadata"]}
                  for e in info["topics_with_message_count"]}
    except yaml.YAMLError as exc:
        raise LogError(f"{path}: not valid YAML ({exc})") from None
    except (KeyError, TypeError) as exc:
        raise LogError(f"{path}: malformed rosbag2 metadata (missing or wrong key {exc})") from None
    for name, entry in listed.items():
        if name not in contents.channels:
            problems.append(f"topic {name} is listed but the MCAP has no such channel")
            continue
        expected = {"message_count": contents.counts[name], **contents.channels[name].rosbag2()}
        problems += [f"topic {name} has {key} {entry.get(key)}, the MCAP says {value}"
                     for key, value in expected.items() if entry.get(key, "") != value]
    unlisted = sorted(t for t, n in contents.counts.items() if n > 0 and t not in listed)
    problems += [f"topics {unlisted} have messages in the MCAP but are not listed"] if unlisted else []
    if problems:
        raise LogError(f"{path} disagrees with {contents.path.name}: " + "; ".join(problems))
    return contents
