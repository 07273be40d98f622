"""The sweep's table on disk: one Parquet part per finished chunk (written atomically, so an
interrupted sweep resumes from the parts it has), combined into ``results.parquet`` in run
order; the same plan gives the same table bit for bit, whatever order the chunks finished in."""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from robotctl_ros.params import ParameterError

PARTS = "parts"
RESULTS = "results.parquet"
SPEC = "sweep.json"
#: columns first in the table, in this order; the metrics follow sorted by name
LEADING = ("run", "seed", "error")


class SweepDir:
    """A sweep's output directory: ``sweep.json`` (what was asked), ``parts/``, the table."""

    def __init__(self, path: str | Path, spec: dict[str, Any]):
        self.path = Path(path)
        self.spec = spec
        self.parts = self.path / PARTS
        spec_file = self.path / SPEC
        if spec_file.exists():
            if json.loads(spec_file.read_text()) != spec:
                raise ParameterError("--out", f"{self.path} holds another sweep (its {SPEC} "
                                     f"differs); choose another --out or remove it")
        elif self.path.exists() and any(self.path.iterdir()):
            raise ParameterError("--out", f"{self.path} exists and is not a sweep directory; "
                                 f"refusing to write into it")
        self.parts.mkdir(parents=True, exist_ok=True)
        if not spec_file.exists():
            spec_file.write_text(json.dumps(spec, indent=2) + "\n")

    def part(self, chunk: int) -> Path:
        return self.parts / f"chunk-{chunk:06d}.parquet"

    def done(self, chunk: int) -> bool:
        return self.part(chunk).exists()

    def write_part(self, chunk: int, rows: list[dict[str, Any]]) -> None:
        path = self.part(chunk)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        columns = list(dict.fromkeys(k for row in rows for k in row))   # (a failed run has
        # no metrics: every row gets every column, None where it has none)
        pq.write_table(pa.Table.from_pylist([{k: row.get(k) for k in columns} for row in rows]),
                       tmp)
        os.replace(tmp, path)

    def combine(self, chunks: int) -> pa.Table:
        """All parts as one table in run order, written to ``results.parquet``."""
        tables = [pq.read_table(self.part(c)) for c in range(chunks)]
        table = pa.concat_tables(tables, promote_options="default").sort_by("run")
        rest = sorted(c for c in table.column_names if c not in LEADING)
        metrics = [c for c in rest if c not in self.spec["columns"]]
        table = table.select([*LEADING[:2], *self.spec["columns"], LEADING[2], *metrics])
        tmp = self.path / (RESULTS + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, self.path / RESULTS)
        return table
