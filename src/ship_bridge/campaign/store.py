"""The campaign's table: a Parquet dataset directory that grows one part file per finished case.

Layout: ``OUT/part-<case hash>.parquet``, one row each (all inputs, metrics, status, error, wall
time, worker), written to a temporary name and renamed (atomic on one filesystem): an interrupted
campaign leaves only whole part files, and :func:`done_hashes` reads what to skip from the names.
Reading the directory as one table is pyarrow's (``pyarrow.parquet.read_table(OUT)``), against
:data:`SCHEMA`, so that failed rows (metrics null) and good rows share one set of columns.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any, Mapping

import pyarrow as pa
import pyarrow.parquet as pq

PREFIX, SUFFIX = "part-", ".parquet"

#: Every column of a campaign table, in order.
SCHEMA = pa.schema([
    ("case_hash", pa.string()), ("campaign", pa.string()), ("scenario", pa.string()), ("engine", pa.string()),
    ("speed_kn", pa.float64()), ("significant_height_m", pa.float64()), ("modal_period_s", pa.float64()), ("heading_deg", pa.float64()),
    ("seed", pa.int64()), ("design", pa.string()), ("stabilizer", pa.string()), ("gains", pa.string()),
    ("duration_s", pa.float64()), ("window_start_s", pa.float64()),
    ("status", pa.string()), ("error", pa.string()),
    ("roll_rms_deg", pa.float64()), ("roll_max_deg", pa.float64()), ("heading_error_rms_deg", pa.float64()),
    ("heading_error_max_deg", pa.float64()), ("fin_rms_deg", pa.float64()), ("pod_rms_deg", pa.float64()), ("samples", pa.int64()),
    ("wall_s", pa.float64()), ("worker", pa.string()),
])

OK, FAILED = "ok", "failed"


def write_row(out: Path, row: Mapping[str, Any]) -> Path:
    """Write one case's row as ``out/part-<hash>.parquet`` (atomically); missing columns are null.

    Raises
    ------
    KeyError
        A column that :data:`SCHEMA` does not have (a misspelt metric would otherwise vanish).
    """
    unknown = set(row) - set(SCHEMA.names)
    if unknown:
        raise KeyError(f"columns not in the campaign schema: {sorted(unknown)}")
    out.mkdir(parents=True, exist_ok=True)
    table = pa.Table.from_pylist([{name: row.get(name) for name in SCHEMA.names}], schema=SCHEMA)
    final = out / f"{PREFIX}{row['case_hash']}{SUFFIX}"
    tmp = out / f".{final.name}.{os.getpid()}.tmp"
    pq.write_table(table, tmp)
    os.replace(tmp, final)
    return final


def done_hashes(out: Path) -> set[str]:
    """Hashes of the cases that have a row in ``out`` (finished or recorded as failed)."""
    if not out.is_dir():
        return set()
    return {p.name[len(PREFIX):-len(SUFFIX)] for p in out.glob(f"{PREFIX}*{SUFFIX}")}


def read_table(out: Path) -> pa.Table:
    """Every row of the campaign in ``out`` as one table (:data:`SCHEMA`); empty if none."""
    if not done_hashes(out):
        return SCHEMA.empty_table()
    return pq.read_table(out, schema=SCHEMA)  # the dataset reader skips the '.'-prefixed temporary files
