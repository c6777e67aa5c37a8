"""The schema of a ROS 2 message type as rosbag2 writes it into MCAP, from the type description rosidl installs.

``ros2msg`` text: the type's ``.msg``, comments included, then each dependency's after 80 ``=`` and
``MSG: pkg/msg/Type``; and the type's RIHS01 hash (``topic_type_hash``). The log's writer and the Foxglove view
serve them, so a log decodes without the types installed.
"""

from __future__ import annotations

import json
from pathlib import Path

from ship_msgs.topics import TypeNotInstalled


def _share_file(type_name: str, suffix: str) -> Path:
    from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

    pkg, kind, name = type_name.split("/")
    try:
        path = Path(get_package_share_directory(pkg)) / kind / f"{name}{suffix}"
    except PackageNotFoundError:
        raise TypeNotInstalled(f"message package {pkg!r} of type {type_name} is not installed") from None
    if not path.is_file():
        raise TypeNotInstalled(f"type {type_name} is not installed (no {path})")
    return path


def message_definition(type_name: str) -> str:
    """The ``ros2msg`` schema of ``type_name``: its ``.msg`` text, then after 80 ``=`` and ``MSG: pkg/msg/Type`` each
    dependency's once, breadth first (the dependencies from the type description rosidl installs, ``.json``)."""
    desc = json.loads(_share_file(type_name, ".json").read_text())["type_description_msg"]
    fields = {d["type_name"]: d["fields"] for d in (desc["type_description"], *desc["referenced_type_descriptions"])}
    order, pending = [], [type_name]
    while pending:
        name = pending.pop(0)
        if name not in order:
            order.append(name)
            pending += [f["type"]["nested_type_name"] for f in fields[name] if f["type"]["nested_type_name"]]
    texts = [_share_file(name, ".msg").read_text().rstrip("\n") for name in order]
    return "\n".join([texts[0], *(f"{'=' * 80}\nMSG: {n}\n{text}" for n, text in zip(order[1:], texts[1:]))]) + "\n"


def type_hash(type_name: str) -> str:
    """The RIHS01 type hash of ``type_name`` from the installed type description."""
    hashes = {h["type_name"]: h["hash_string"] for h in json.loads(_share_file(type_name, ".json").read_text())["type_hashes"]}
    if type_name not in hashes:
        raise TypeNotInstalled(f"no type hash for {type_name}")
    return hashes[type_name]
