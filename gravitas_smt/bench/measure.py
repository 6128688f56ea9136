"""Run one planning job in a fresh Python process and measure it.

Each measurement starts a new interpreter (``python -m gravitas_smt.bench.cell``),
so no cache, warm solver or heap left by an earlier job distorts the figures,
as in the paper's Table 1 (five runs per configuration). The child reports the
CPU seconds of the planning call itself (``time.process_time`` around
``planning.plan``, which includes encoding, solving and replay validation), the
CPU seconds of the whole process, and its peak resident set
(``ru_maxrss``), which is what a vehicle's computer must have free.
"""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import dataclass
from typing import Any

from ..errors import InternalError


@dataclass(frozen=True, slots=True)
class Measurement:
    """One planning run: its answer and what it cost."""

    status: str
    value: int | None
    plan: list[dict[str, Any]]
    cpu_seconds: float  # the planning call, in the child
    process_cpu_seconds: float  # the whole child process, start-up and imports included
    peak_rss_mb: float
    timed_out: bool = False
    solver_seconds: float | None = None  # a peer's own solver time, where it reports one
    engine_seconds: float | None = None  # a project engine's own CPU: the planning call less the replay

    def as_dict(self) -> dict[str, Any]:
        return {
            "status": self.status,
            "lambda": self.value,
            "plan": self.plan,
            "cpu_seconds": self.cpu_seconds,
            "process_cpu_seconds": self.process_cpu_seconds,
            "peak_rss_mb": self.peak_rss_mb,
            "timed_out": self.timed_out,
            "solver_seconds": self.solver_seconds,
            "engine_seconds": self.engine_seconds,
        }


def measure_plan(mission_path: str, level: int, engine: str, timeout: float) -> Measurement:
    """Plan ``mission_path`` at ``level`` with ``engine`` in a fresh process.

    The engine gets ``timeout`` seconds; the process is killed 30 s after that
    (a hung solver), which counts as a timed-out run with no answer.
    """
    job = json.dumps({"mission": mission_path, "level": level, "engine": engine, "timeout": timeout})
    try:
        done = subprocess.run(
            [sys.executable, "-m", "gravitas_smt.bench.cell", job],
            capture_output=True,
            text=True,
            timeout=timeout + 30,
        )
    except subprocess.TimeoutExpired:
        return Measurement("unknown", None, [], timeout, timeout, 0.0, timed_out=True)
    if done.returncode != 0:
        raise InternalError(
            f"benchmark cell {engine} level {level} on {mission_path} failed "
            f"(exit {done.returncode}): {done.stderr.strip()[-2000:]}"
        )
    out = json.loads(done.stdout.strip().splitlines()[-1])
    return Measurement(
        status=out["status"],
        value=out["lambda"],
        plan=out["plan"],
        cpu_seconds=out["cpu_seconds"],
        process_cpu_seconds=out["process_cpu_seconds"],
        peak_rss_mb=out["peak_rss_mb"],
        solver_seconds=out.get("solver_seconds"),
        engine_seconds=out.get("engine_seconds"),
    )
