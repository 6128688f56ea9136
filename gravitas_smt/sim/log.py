"""The run's log: JSON Lines of every published variable and every decision.

Each line is one JSON object. A variable the database accepted is
``{"t": time, "var": name, "val": value, "src": source}``; a GRAVITAS decision
is ``{"t": time, "decision": kind, ...}`` (why it re-planned, the plan,
planner status and time, the Λ expected, the model it was checked on, ...).
Wall-clock measurements (planner seconds) sit under the key ``"wall"``; they
are the only part of a log that differs between two runs of the same world
and seed, and :func:`digest` leaves them out.

Lines go to a file as they come (``path``; written under a temporary name and
renamed when the run closes it, so a reader never sees half a log) or only into
the running digest (``path=None``, what campaigns use), so a long run never
holds its log in memory.

>>> log = RunLog(None)
>>> log.decision({"decision": "plan", "time": 0.0, "wall": {"planner_seconds": 0.1}})
>>> log.lines, len(log.hexdigest())
(1, 64)
"""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path
from typing import IO, Any

from .community import Variable


def _line(obj: dict[str, Any]) -> str:
    return json.dumps(obj, separators=(",", ":"), allow_nan=False)


def strip_wall(obj: dict[str, Any]) -> dict[str, Any]:
    """The record without its wall-clock part."""
    return {k: v for k, v in obj.items() if k != "wall"}


class RunLog:
    """Writes log lines to ``path`` (or nowhere) and keeps a digest of their deterministic part."""

    def __init__(self, path: str | os.PathLike | None) -> None:
        self.path = Path(path) if path is not None else None
        self._fh: IO[str] | None = None
        self._tmp: Path | None = None
        if self.path is not None:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._tmp = self.path.with_name(f".{self.path.name}.tmp")
            self._fh = open(self._tmp, "w", encoding="utf-8")  # noqa: SIM115 (closed in close())
        self._hash = hashlib.sha256()
        self.lines = 0
        self.decisions: list[dict[str, Any]] = []
        self._heads: dict[tuple[str, str], tuple[str, str]] = {}

    def _emit(self, deterministic: str, full: str) -> None:
        self.lines += 1
        self._hash.update(deterministic.encode())
        self._hash.update(b"\n")
        if self._fh is not None:
            self._fh.write(full)
            self._fh.write("\n")

    def _write(self, obj: dict[str, Any]) -> None:
        self._emit(_line(strip_wall(obj)), _line(obj))

    def variable(self, var: Variable) -> None:
        # the hot path: the same text json.dumps would give, without its per-call set-up
        key = (var.name, var.source)
        head = self._heads.get(key)
        if head is None:
            head = self._heads[key] = (json.dumps(var.name), json.dumps(var.source))
        val = json.dumps(var.value) if isinstance(var.value, str) else repr(var.value)
        line = f'{{"t":{round(var.time, 6)!r},"var":{head[0]},"val":{val},"src":{head[1]}}}'
        self._emit(line, line)

    def decision(self, record: dict[str, Any]) -> None:
        rec = {"t": record.get("time", 0.0), **record}
        self.decisions.append(rec)
        self._write(rec)

    def hexdigest(self) -> str:
        return self._hash.hexdigest()

    def close(self, keep: bool = True) -> None:
        """Finish the file: only now does it appear under its name, whole (renamed into place)."""
        if self._fh is not None:
            self._fh.flush()
            os.fsync(self._fh.fileno())
            self._fh.close()
            self._fh = None
            assert self._tmp is not None and self.path is not None
            if keep:
                os.replace(self._tmp, self.path)
            else:
                self._tmp.unlink(missing_ok=True)


def read_log(path: str | os.PathLike) -> list[dict[str, Any]]:
    """The records of a log file, in order; a line that is not UTF-8 or not JSON (or nested past
    :data:`~gravitas_smt.io.MAX_JSON_DEPTH`) is an :class:`~gravitas_smt.errors.InputError` naming the file's
    line (``json.loads`` alone named the line within the line, and undecodable bytes were a traceback)."""
    from ..errors import InputError
    from ..io import MAX_JSON_DEPTH, _nesting

    records = []
    with open(path, "rb") as fh:
        for number, raw in enumerate(fh, 1):
            try:
                line = raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise InputError(f"{path}: line {number}: not UTF-8 text (byte {exc.start} of the line)") from None
            if not line.strip():
                continue
            if line.count("[") + line.count("{") > MAX_JSON_DEPTH and _nesting(line) > MAX_JSON_DEPTH:
                raise InputError(f"{path}: line {number}: nested deeper than {MAX_JSON_DEPTH} levels")
            try:
                records.append(json.loads(line.rstrip("\r\n")))
            except json.JSONDecodeError as exc:
                raise InputError(f"{path}: line {number}: not JSON: {exc.msg} at column {exc.colno}") from None
    return records


def digest(path: str | os.PathLike) -> str:
    """The digest of a log file's deterministic part (equal to :meth:`RunLog.hexdigest`)."""
    h = hashlib.sha256()
    for rec in read_log(path):
        h.update(_line(strip_wall(rec)).encode())
        h.update(b"\n")
    return h.hexdigest()
