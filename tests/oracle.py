"""An exact oracle for the survey problem, written from the spec alone.

It shares no code with the mission model, its tables or its evaluator: the
geometry and arithmetic of ../shared/spec/survey-mission.md are re-implemented
here (with this project's extensions: obstacle clearance, the report task).
Two methods, which the tests also compare with each other:

- ``enumerate``: every plan (sequences of distinct areas with patterns, then
  optionally the report and the rendezvous), depth first, pruned only where
  energy runs out (a move that cannot start ends the branch; nothing else).
- ``dp``: dynamic programming over (set of surveyed areas, position), keeping
  for each the Pareto front of (energy left, Λ): what happens next depends
  only on that set, the position and the energy left, and more energy never
  hurts, so a dominated label can never lead to a better plan.

Use: ``oracle(mission, level) -> (status, lambda, plan)`` where status is
``"optimal"`` or ``"infeasible"`` and plan a tuple of
:class:`gravitas_smt.mission.plan.PlanStep` (None when infeasible).
"""

from __future__ import annotations

import math
from fractions import Fraction

from gravitas_smt.mission.plan import RENDEZVOUS_STEP, REPORT_STEP, PlanStep, survey

_ORIENT = ("EW", "NS")


def _dist(p, q):
    return math.floor(math.sqrt((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2) + 0.5)


class _Rules:
    """The spec's arithmetic for one mission, from first principles."""

    def __init__(self, m, level):
        self.m, self.level = m, level
        self.energy_cache = {}

    def energy(self, d):
        m = self.m
        num = d * m.energy_per_meter * m.consumption_scale_percent
        return num // 100 + (1 if num % 100 else 0)

    def cost(self, c):
        return math.floor(self.m.r_energy * c ** self.m.e_energy)

    def seg_ok(self, a, b):
        cl = self.m.obstacle_clearance
        if cl == 0:
            return True
        for o in self.m.obstacles:
            dx, dy = b[0] - a[0], b[1] - a[1]
            ll = dx * dx + dy * dy
            t = Fraction(0) if ll == 0 else Fraction((o[0] - a[0]) * dx + (o[1] - a[1]) * dy, ll)
            t = max(Fraction(0), min(Fraction(1), t))
            qx, qy = a[0] + t * dx, a[1] + t * dy
            if (o[0] - qx) ** 2 + (o[1] - qy) ** 2 < cl * cl:
                return False
        return True

    def rect_ok(self, area):
        cl = self.m.obstacle_clearance
        (x, y), w, h = area.origin, area.width, area.height
        for o in self.m.obstacles:
            cx = min(max(o[0], x), x + w)
            cy = min(max(o[1], y), y + h)
            if (o[0] - cx) ** 2 + (o[1] - cy) ** 2 < cl * cl:
                return False
        return True

    def can_surface(self, p):
        r = self.m.hostile_radius
        return all((h[0] - p[0]) ** 2 + (h[1] - p[1]) ** 2 > r * r for h in self.m.hostiles)

    def options(self, area):
        """(step, entry point, internal distance, exit point) of each way to survey ``area``."""
        (x, y), w, h = area.origin, area.width, area.height
        s = self.m.lane_spacing
        if self.level == 1:
            c = (x + w // 2, y + h // 2)
            lanes_ew = math.ceil(h / s) + 1
            lanes_ns = math.ceil(w / s) + 1
            return [(survey(area.name), c, min(lanes_ew * w + h, lanes_ns * h + w), c)]
        out = []
        pts = {(0, 0): (x, y), (1, 0): (x + w, y), (1, 1): (x + w, y + h), (0, 1): (x, y + h)}
        order = [(0, 0), (1, 0), (1, 1), (0, 1)]
        for entry, (sx, sy) in enumerate(order):
            # EW: lanes along x, stacked up the y side
            n = -(-h // s) + 1
            ex = (1 - sx) if n % 2 else sx
            out.append((survey(area.name, entry, "EW"), pts[(sx, sy)], n * w + h, pts[(ex, 1 - sy)]))
            n = -(-w // s) + 1
            ey = (1 - sy) if n % 2 else sy
            out.append((survey(area.name, entry, "NS"), pts[(sx, sy)], n * h + w, pts[(1 - sx, ey)]))
        return out

    def move(self, pos, energy, lam, target):
        """(energy, lam) after a transit, or None when it cannot start."""
        c = self.energy(_dist(pos, target))
        if energy < c or not self.seg_ok(pos, target):
            return None
        return energy - c, lam - self.cost(c)

    def survey(self, area, opt, pos, energy, lam):
        step, entry, internal, exit_ = opt
        r = self.move(pos, energy, lam, entry)
        if r is None:
            return None
        energy, lam = r
        c = self.energy(internal)
        if energy < c or not self.rect_ok(area):
            return None
        return exit_, energy - c, lam - self.cost(c) + area.reward

    def endings(self, done, pos, energy, lam):
        """Every way to finish from here that reaches the goal: (lam, extra steps)."""
        m = self.m
        if any(a.critical and i not in done for i, a in enumerate(m.areas)):
            return
        reports = [()]
        if m.report != "none" and self.can_surface(pos):
            reports.append((REPORT_STEP,))
        if m.report == "required":
            reports = reports[1:]
        for rep in reports:
            if m.rendezvous == "optional":
                yield lam, rep
            r = self.move(pos, energy, lam, m.final)
            if r is not None:
                yield r[1] + m.reward_rendezvous, (*rep, RENDEZVOUS_STEP)


def _better(best, cand):
    return best is None or cand[0] > best[0]


def oracle_enumerate(mission, level):
    R = _Rules(mission, level)
    opts = [R.options(a) for a in mission.areas]
    best = None

    def dfs(done, pos, energy, lam, plan):
        nonlocal best
        for val, tail in R.endings(done, pos, energy, lam):
            if _better(best, (val,)):
                best = (val, (*plan, *tail))
        for i, a in enumerate(mission.areas):
            if i in done:
                continue
            for opt in opts[i]:
                r = R.survey(a, opt, pos, energy, lam)
                if r is not None:
                    dfs(done | {i}, r[0], r[1], r[2], (*plan, opt[0]))

    dfs(frozenset(), mission.start, mission.energy, 0, ())
    return ("infeasible", None, None) if best is None else ("optimal", best[0], best[1])


def oracle_dp(mission, level):
    R = _Rules(mission, level)
    opts = [R.options(a) for a in mission.areas]
    n = len(mission.areas)
    layers = {(frozenset(), mission.start): [(mission.energy, 0, ())]}
    best = None
    for _size in range(n + 1):
        nxt: dict = {}
        for (done, pos), labels in layers.items():
            for energy, lam, plan in labels:
                for val, tail in R.endings(done, pos, energy, lam):
                    if _better(best, (val,)):
                        best = (val, (*plan, *tail))
                for i, a in enumerate(mission.areas):
                    if i in done:
                        continue
                    for opt in opts[i]:
                        r = R.survey(a, opt, pos, energy, lam)
                        if r is not None:
                            nxt.setdefault((done | {i}, r[0]), []).append((r[1], r[2], (*plan, opt[0])))
        layers = {k: _pareto(v) for k, v in nxt.items()}
    return ("infeasible", None, None) if best is None else ("optimal", best[0], best[1])


def _pareto(labels):
    labels.sort(key=lambda x: (-x[0], -x[1]))
    out, top = [], None
    for lab in labels:
        if top is None or lab[1] > top:
            out.append(lab)
            top = lab[1]
    return out


def oracle(mission, level, method: str = "auto") -> tuple[str, int | None, tuple[PlanStep, ...] | None]:
    """The exact optimum of ``mission`` at ``level``: (status, lambda, plan)."""
    if method == "auto":
        method = "enumerate" if (level == 1 and len(mission.areas) <= 5) or len(mission.areas) <= 2 else "dp"
    return oracle_enumerate(mission, level) if method == "enumerate" else oracle_dp(mission, level)
