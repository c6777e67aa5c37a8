"""The Foxglove layout shipped in config/foxglove: its message paths, and their values in a message (test helper).

A path is ``/topic.field[index].@function`` as Foxglove's message path syntax writes it; only the
parts the layout uses are read here (fields, one index, ``@degrees``).
"""

from __future__ import annotations

import json
import math
import re

from ship_base.config import resolve

LAYOUT = resolve("ship_bridge", "foxglove", ".json")
_PATH = re.compile(r"^(?P<topic>/[\w/]+)\.(?P<field>\w+)(?:\[(?P<index>\d+)\])?(?P<fns>(?:\.@\w+)*)$")


def layout() -> dict:
    return json.loads(LAYOUT.read_text())


def paths() -> list[str]:
    """Every message path of the layout's plots, and each panel's topic."""
    out = []
    for panel in layout()["configById"].values():
        out += [p["value"] for p in panel.get("paths", [])]
        if "topicToRender" in panel:
            out.append(panel["topicToRender"])
    return out


def split(path: str) -> tuple[str, str, int | None, list[str]]:
    """``(topic, field, index or None, [functions])`` of a plot path."""
    m = _PATH.match(path)
    if m is None:
        raise ValueError(f"{path!r} is not a path of the form /topic.field[index].@function")
    fns = [f for f in m["fns"].split(".@") if f]
    return m["topic"], m["field"], None if m["index"] is None else int(m["index"]), fns


def value(path: str, msg) -> float:
    """The number Foxglove plots for ``path`` in ``msg`` (NaN where the message has no such element)."""
    _, field, index, fns = split(path)
    v = getattr(msg, field)
    if index is not None:
        if index >= len(v):
            return math.nan
        v = v[index]
    for fn in fns:
        if fn != "degrees":
            raise ValueError(f"{path}: the layout uses only @degrees, found @{fn}")
        v = math.degrees(v)
    return float(v)
