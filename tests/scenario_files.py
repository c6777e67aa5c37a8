"""The tests' scenario files, written from a dict of the scenario's YAML keys (test helper)."""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import yaml


def write_scenario(directory: Path, body: Mapping[str, Any], name: str = "scenario") -> Path:
    """``body`` as the scenario file ``directory/<name>.yaml`` (its name is the scenario's unless it says one); the path."""
    path = Path(directory) / f"{name}.yaml"
    path.write_text(yaml.safe_dump(dict(body), sort_keys=False))
    return path
