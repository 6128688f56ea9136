"""How long the survey's replay model takes to build: the floor of every survey ``--timeout``.

Run: ``python experiments/bench_build.py [--cells 1/20,2/14] [--seeds 1,2,3,4,5] [--base DIR]``.
For each cell (level/areas) and seed, a fresh Python process generates the mission of
``gravitas mission generate --areas A --seed S`` and builds
:func:`gravitas_smt.mission.validate.model_system` five times (its caches, the GTN's model by
text included, cleared in between); it reports the first build's wall and CPU seconds and the
least CPU of the five (the least disturbed on a shared machine). With ``--base DIR`` (another
tree, e.g. ``git archive REV | tar -x -C DIR``) DIR's code runs beside this one, alternating per
seed, and the ratio new / base of the least CPU is printed per cell (median and worst over the
seeds). A benchmark, not a test.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import importlib, sys, time
from gravitas_smt.mission import generate_mission
V = importlib.import_module("gravitas_smt.mission.validate")  # the package exports a function of that name
P = importlib.import_module("gravitas_smt.gtn.pipeline")
level, areas, seed = map(int, sys.argv[1:4])
m = generate_mission(areas, seed)
cpus, first = [], None
for _ in range(5):
    for f in (getattr(V, "_compiled", None), getattr(P, "_parse", None), getattr(V, "_built", None)):
        if hasattr(f, "cache_clear"):
            f.cache_clear()
    getattr(P, "_BY_TEXT", {}).clear()  # the GTN's model by its text (each build makes a new GTN object)
    c, t = time.process_time(), time.perf_counter()
    V.model_system(m, level)
    w, c = time.perf_counter() - t, time.process_time() - c
    first = first or (w, c)
    cpus.append(c)
print(first[0], first[1], min(cpus))
"""


def _run(tree: Path, level: int, areas: int, seed: int) -> tuple[float, float, float]:
    # cwd too: ``python -c`` puts the working folder first on sys.path, ahead of PYTHONPATH (the base ran this tree)
    out = subprocess.run([sys.executable, "-c", CHILD, str(level), str(areas), str(seed)], check=True, cwd=tree,
                         capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(tree)})
    wall, cpu, least = map(float, out.stdout.split())
    return wall, cpu, least


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cells", default="1/20,2/14", help="LEVEL/AREAS, comma-separated")
    ap.add_argument("--seeds", default="1,2,3,4,5")
    ap.add_argument("--base", type=Path, help="a source tree to run beside this one")
    a = ap.parse_args()
    trees = {"new": ROOT} | ({"base": a.base.resolve()} if a.base else {})
    print(f"{'cell':>6} {'tree':>5}  first wall s (med / worst)  first CPU s  least CPU s  new/base least CPU")
    for cell in a.cells.split(","):
        level, areas = map(int, cell.split("/"))
        rows: dict[str, list[tuple[float, float, float]]] = {t: [] for t in trees}
        for seed in map(int, a.seeds.split(",")):
            for name, tree in trees.items():  # alternating per seed: a drifting load falls on both alike
                rows[name].append(_run(tree, level, areas, seed))
        for name, rs in rows.items():
            cols = [" / ".join(f"{f(x[i] for x in rs):.3f}" for f in (statistics.median, max)) for i in range(3)]
            ratio = ""
            if name == "new" and "base" in rows:
                rat = [n[2] / b[2] for n, b in zip(rs, rows["base"], strict=True)]
                ratio = f"{statistics.median(rat):.2f} median, {max(rat):.2f} worst"
            print(f"L{level}/{areas:<3} {name:>5}  {cols[0]:>24}  {cols[1]:>11}  {cols[2]:>11}  {ratio}")


if __name__ == "__main__":
    main()
