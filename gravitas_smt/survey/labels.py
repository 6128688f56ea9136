"""The survey as label setting: depth-first branch and bound over (surveyed set, position, energy, Λ).

Contract: :func:`plan_labels` returns ``optimal`` only when the search has
finished, ``infeasible`` only when it finished without a plan, and otherwise
(``timeout`` reached) ``feasible`` with the best plan found or ``unknown``.
Every plan is scored again by the spec's arithmetic here and replayed on the
model by :func:`gravitas_smt.planning.plan` like any engine's.

Why: a survey plan is a sequence of distinct decisions of :mod:`.decisions`
(area, at Level 2 its pattern) and Λ is a sum of per-decision constants, so
what a plan can still do depends only on the set of areas surveyed, the
position and the energy used. A *label* is that state with its Λ. The search
extends labels depth first (every label is also a finished plan when its
surveyed set holds the critical areas and an ending is allowed from it) and
drops a label when

* another label with the same set and position used no more energy and has
  no less Λ (*dominance*: every continuation of the dropped label is open to
  the other, with the same gains and costs), or
* its upper bound is no better than the incumbent. The bound
  (:meth:`LabelSearch.upper`) is a fractional knapsack over the areas not
  yet surveyed: area ``a`` adds at most ``g_a`` (its best gain less the
  cheapest leg into it from any point the vehicle can be at) and uses at
  least ``w_a`` energy (its cheapest survey plus the cheapest leg in), the
  critical ones are forced in, the rendezvous is an item of its own; every
  area of a plan has exactly one leg in, so this relaxes every
  continuation: admissible. When a first search of :data:`FIRST_LABELS`
  labels has not finished, its plan is improved by local search
  (:mod:`.local_search`) and the Lagrangian walk bound of :mod:`.walk_bound`
  (exact routes, "each area once" relaxed) is added: one lookup a label, in a
  column of walk values kept with each move. In a search that has grown past
  :data:`SHARED_AFTER` labels a third bound is added
  (:meth:`LabelSearch.child_upper`): the same knapsack with each area's way in
  only from the label's position or an area not yet surveyed, tighter deep in
  the tree where an area's near neighbours are surveyed. The walk stage's
  last round adds the LP bound of :mod:`.lp_bound` (the route's linear
  relaxation with subtour cuts, as reduced costs: a path bound, a child bound
  over the areas left, both two subtractions a child); before it, the moves and
  areas the LP shows no plan better than the incumbent can use are dropped or
  made critical (reduced-cost fixing, probing), so that round looks only for
  plans better than the incumbent, which it keeps otherwise (with node LPs the dropped
  moves' columns leave the LP too: :data:`NODE_LP_KEPT`). Where an area has
  one option (Level 1) the LP comes in the second round, and that round
  solves it again (warm, :meth:`.lp_bound.LPBound.node`) for each label of at
  most :data:`NODE_DEPTH` moves about to be expanded, with the label's path
  fixed: a label whose node LP is below the incumbent is dropped with its
  subtree, the others' subtrees use that LP's penalties (node LPs; at Level 2
  their LPs cost more than the labels they save). From :data:`NODE_SURE`
  moves on a label gets its node LP only after a *trial* of its subtree under its
  parent's bounds outgrew :data:`NODE_TRIAL` labels: the node LP then bounds
  the rest of the subtree, each frame of it taking its bounds when it next
  moves (:data:`TRIAL_RESUME`; nothing is searched twice): a node LP costs as
  much as ~60 labels, most deep subtrees are smaller. In a large
  search a label whose bound is far above the incumbent (:data:`TRIAL_SKIP`)
  gets its node LP without a trial: such subtrees outgrow it. A search with node LPs
  that grows past :data:`REWALK_AFTER` labels optimises the walk bound again on
  its own moves, towards its incumbent; the node LPs' subtrees from then on
  use that walk (any walk of the search's moves bounds its plans).

Both rules keep some optimal plan, so a finished search is a proof. The
numbers behind the choice of this engine, and what was tried:
``docs/decisions/2026-12-17-survey-label-setting.md``.
"""

from __future__ import annotations

import gc
import math
import time
import weakref
from bisect import bisect_right, insort
from dataclasses import dataclass, replace
from itertools import accumulate
from typing import NamedTuple

from ..deadline import Deadline, TimeUp
from ..mission.spec import Mission
from ..mission.tables import FINAL, START
from ..result import PlanResult, Stats, Status, peak_rss_bytes
from .decisions import DecisionProblem, decision_problem, plan_of, result_of
from .local_search import local_search
from .lp_bound import LPBound, first_per_source
from .walk_bound import WalkBound

NO = -(1 << 62)  # "no plan": below every Λ


@dataclass(frozen=True, slots=True)
class Outcome:
    """The search's answer: the best option sequence and ending, its Λ, whether it is proven."""

    options: tuple[int, ...] | None  # indices into the problem's options
    rendezvous: bool
    lambda_: int | None
    proven: bool
    labels: int  # labels expanded
    pruned_bound: int
    pruned_dominance: int
    root_bound: int | None
    child_bound: bool = False  # the search grew past :data:`SHARED_AFTER` labels and added the child bound
    lp_bound: int | None = None  # the LP's bound (:mod:`.lp_bound`) when the search used it
    node_lps: int = 0  # node LPs solved (:meth:`.lp_bound.LPBound.node`)
    trials: int = 0  # trials stopped for a node LP (:meth:`LabelSearch.run`)
    walk_again: bool = False  # the walk bound was optimised again in the search (:data:`REWALK_AFTER`)


class Items(NamedTuple):
    """The knapsack of the children of one label (:meth:`LabelSearch.shared`)."""

    fw: int  # energy of the critical areas not surveyed
    fg: int  # their gain
    lost: int  # critical areas with no way in left
    forced: dict[int, tuple[int, int, int, int]]  # critical area bit -> (energy, gain, their sources' bits)
    weights: list[int]  # prefix sums of the other items' energy, best gain per energy first
    gains: list[int]  # prefix sums of their gains
    rows: list[tuple]  # (-gain / energy, gain, energy, area bit, its sources' bits) in that order
    at: dict[int, int]  # area bit -> its item's index


class LabelSearch:
    """The tables of one decision problem laid out for the search; :meth:`run` searches."""

    def __init__(self, prob: DecisionProblem, keep=None, must: int = 0) -> None:
        """``keep(point, option)``: the moves to keep (all when ``None``): :meth:`LPBound.fixed` drops those no
        plan better than the incumbent takes; ``must``: areas taken as critical (every such plan surveys them)."""
        self.prob = prob
        self.child = True  # add :meth:`child_upper` past :data:`SHARED_AFTER` labels
        m = prob.mission
        opts = prob.options
        self.energy = m.energy
        areas = sorted({o.area for o in opts})
        self.bit = {a: 1 << k for k, a in enumerate(areas)}
        self.areas = areas
        crit = 0
        self.impossible = False  # a critical area no option can survey
        for i in m.critical:
            if i in self.bit:
                crit |= self.bit[i]
            else:
                self.impossible = True
        crit |= must  # areas every plan the search looks for surveys (a better one than an incumbent)
        self.critical = crit
        # the points a plan can be at: the start and the exit of every option
        points = sorted({START} | {o.exit for o in opts})
        owner = prob.owner
        # moves[p]: (area bit, option, exit, energy of leg + survey, Λ of leg + survey)
        self.moves: dict[int, list[tuple[int, int, int, int, int]]] = {}
        for p in points:
            row = []
            for n, o in enumerate(opts):
                if owner[p] == o.area or not prob.leg_ok(p, o.entry) or (keep is not None and not keep(p, n)):
                    continue
                de = prob.leg_cons[p][o.entry] + o.cons
                if de <= self.energy:
                    row.append((self.bit[o.area], n, o.exit, de, o.gain - prob.leg_cost[p][o.entry]))
            self.moves[p] = row
        # endings from each point: stop there (report or not) and/or the rendezvous
        report, rend = m.report, m.rendezvous
        self.stop: dict[int, bool] = {}
        self.rend: dict[int, tuple[int, int] | None] = {}
        for p in points:
            surfaced_ok = not prob.near[p]
            self.stop[p] = rend == "optional" and (report != "required" or surfaced_ok)
            can = prob.leg_ok(p, FINAL) and (report != "required" or surfaced_ok)
            self.rend[p] = (
                (prob.leg_cons[p][FINAL], m.reward_rendezvous - prob.leg_cost[p][FINAL]) if can else None
            )
        ends = [r for r in self.rend.values() if r is not None]
        if rend == "required":
            self.reserve = min((c for c, _ in ends), default=0)
            self.end_gain = max((g for _, g in ends), default=NO)
        else:
            self.reserve = 0
            self.end_gain = max([0, *(g for _, g in ends)])
        if not any(self.stop.values()) and not ends:
            self.impossible = True
        # knapsack items: per area the best gain and least energy over its options and ways in
        gain: dict[int, int] = {}
        weight: dict[int, int] = {}
        for p in points:
            for _b, n, _, de, dl in self.moves[p]:
                a = opts[n].area
                gain[a] = max(gain.get(a, NO), dl)
                weight[a] = min(weight.get(a, de), de)
        self.item_gain, self.item_weight = gain, weight
        reachable = 0
        for a in gain:
            reachable |= self.bit[a]
        if crit & ~reachable:
            self.impossible = True
        # per area the moves into it from another area's exit, as (energy, that area's bit) and (Λ, bit), best
        # first: the items of :meth:`shared`
        into: dict[int, list[tuple[int, int, int]]] = {b: [] for b in self.bit.values()}
        for p in points:
            if owner[p] is not None:
                for b, _n, _q, de, dl in self.moves[p]:
                    into.setdefault(b, []).append((de, dl, self.bit[owner[p]]))
        self.into = [(b, b & crit, first_per_source(sorted((de, ob) for de, _dl, ob in ms)),
                      first_per_source(sorted(((dl, ob) for _de, dl, ob in ms), reverse=True)))
                     for b, ms in sorted(into.items())]
        self.into_of = {b: rest for b, *rest in self.into}
        self.forced = [(self.bit[a], gain[a], weight[a]) for a in areas if self.bit[a] & crit and a in gain]
        free = [(gain[a], weight[a], self.bit[a]) for a in areas if not self.bit[a] & crit and gain.get(a, NO) > 0]
        # by gain per energy, best first (an item of no energy first of all)
        free.sort(key=lambda t: (-(t[0] / t[1]) if t[1] else float("-inf")))
        self.free = [(b, g, w) for g, w, b in free]

    def restricted(self, keep, must: int = 0) -> LabelSearch:
        """The same search with only the moves ``keep(point, option)`` allows and the areas of ``must`` critical."""
        out = LabelSearch(self.prob, keep, must | self.critical)
        out.child = self.child
        return out

    def upper(self, done: int, q: int, used: int, lam: int) -> int:
        """An upper bound on the Λ of every plan that extends the label (``NO`` when none can exist).

        ``done``: bit set of the areas surveyed, ``used``: energy used, ``lam``: Λ so far.
        """
        cap = self.energy - used - self.reserve
        val = lam + self.end_gain
        for b, g, w in self.forced:
            if not done & b:
                cap -= w
                val += g
        if cap < 0:
            return NO
        for b, g, w in self.free:
            if done & b:
                continue
            if w <= cap:
                cap -= w
                val += g
            else:
                return val + g * cap // w
        return val

    def shared(self, done: int) -> Items:
        """The knapsack items of every child of a label with set ``done``, each area's way in only from
        the exit of an area outside ``done`` (:meth:`child_upper` bounds a child with them).

        Every leg of a continuation of a child (set ``done`` plus the area ``b`` it surveyed, at an exit
        ``q`` of ``b``) into an area ``a`` starts at ``q`` or at the exit of the area before ``a``, which
        is not in ``done``: so ``a``'s gain and energy are bounded by the best over those sources alone,
        a subset of :meth:`upper`'s (the start is never a source again). Deep in the search most of
        an area's near neighbours are surveyed, and its cheapest way in with them.
        """
        lost = 0  # critical areas with no way in left: only the child that surveys one can be feasible
        forced: dict[int, tuple[int, int, int, int]] = {}
        rows = []
        for b, crit, by_energy, by_gain in self.into:
            if not done & b:
                lost = self._item(b, crit, by_energy, by_gain, done, forced, rows, lost)
        rows.sort()
        return self._items(lost, forced, rows)

    def derived(self, it: Items, b: int, done: int) -> Items:
        """:meth:`shared` of ``done``, from ``it``, the items of ``done`` less the area ``b``: only the areas whose
        best way in was from ``b`` are looked at again (the others keep theirs)."""
        forced: dict[int, tuple[int, int, int, int]] = {}
        rows, redo = [], []
        for r in it.rows:
            if r[3] != b:
                if r[4] == b or r[5] == b:
                    redo.append(r[3])
                else:
                    rows.append(r)
        for c, f in it.forced.items():
            if c != b:
                if f[2] == b or f[3] == b:
                    redo.append(c)
                else:
                    forced[c] = f
        lost = it.lost & ~b
        into = self.into_of
        for c in redo:
            crit, by_energy, by_gain = into[c]
            lost = self._item(c, crit, by_energy, by_gain, done, forced, rows, lost, insort)
        return self._items(lost, forced, rows)

    @staticmethod
    def _item(b, crit, by_energy, by_gain, done, forced, rows, lost, put=None) -> int:
        """Area ``b``'s item over the ways in from areas outside ``done``, into ``forced`` or ``rows`` (with
        ``put(rows, row)``, else appended); returns ``lost`` with ``b`` in it when no way in is left."""
        for de, oe in by_energy:  # noqa: B007 (the first open way in is used after the loop)
            if not done & oe:
                break
        else:
            return lost | crit
        for dl, og in by_gain:  # noqa: B007 (a way in by energy is one by gain too: this one breaks)
            if not done & og:
                break
        if crit:
            forced[b] = (de, dl, oe, og)
        elif dl > 0:
            row = (-dl / de if de else -math.inf, dl, de, b, oe, og)
            if put is None:
                rows.append(row)
            else:
                put(rows, row)
        return lost

    @staticmethod
    def _items(lost: int, forced: dict, rows: list) -> Items:
        fw = fg = 0
        for f in forced.values():
            fw, fg = fw + f[0], fg + f[1]
        return Items(fw, fg, lost, forced, [0, *accumulate([r[2] for r in rows])],
                     [0, *accumulate([r[1] for r in rows])], rows, {r[3]: k for k, r in enumerate(rows)})

    def child_upper(self, it: Items, b: int, used: int, lam: int) -> int:
        """The bound of the child that surveyed ``b`` (energy ``used``, Λ ``lam``) with the items ``it`` of its
        parent (:meth:`shared`): the fractional knapsack over them without ``b``'s own item."""
        if it.lost & ~b:
            return NO
        cap = self.energy - used - self.reserve - it.fw
        val = lam + self.end_gain + it.fg
        f = it.forced.get(b)
        if f is not None:
            cap, val = cap + f[0], val - f[1]
        if cap < 0:
            return NO
        weights, gains, rows = it.weights, it.gains, it.rows
        k = it.at.get(b, -1)
        if k < 0 or cap < weights[k]:  # the greedy stops before b's item (or b has none)
            j = bisect_right(weights, cap) - 1
            if j == len(rows):
                return val + gains[j]
            r = rows[j]
            return val + gains[j] + r[1] * (cap - weights[j]) // r[2]
        gk, wk = rows[k][1], rows[k][2]
        j = bisect_right(weights, cap + wk) - 1  # >= k + 1: b's item taken out of the whole ones
        if j == len(rows):
            return val + gains[j] - gk
        r = rows[j]
        return val + gains[j] - gk + r[1] * (cap + wk - weights[j]) // r[2]

    def ending(self, p: int, used: int) -> tuple[int, bool] | None:
        """The best way to finish at ``p`` having used ``used``: (Λ it adds, with the rendezvous)."""
        best = (0, False) if self.stop[p] else None
        r = self.rend[p]
        if r is not None and used + r[0] <= self.energy and (best is None or r[1] > best[0]):
            best = (r[1], True)
        return best

    def run(self, deadline: Deadline, incumbent: Outcome | None = None, use_bound: bool = True,
            use_dominance: bool = True, bound_fn=None, walk: WalkBound | None = None,
            limit: int | None = None, lp: LPBound | None = None, node_depth: int = 0,
            node_energy: float | None = None, node_sure: int | None = None,
            node_trial: int | None = None) -> Outcome:
        """Search every label not pruned; ``proven`` unless a limit stopped it (see the module docstring).

        ``incumbent``: an earlier outcome whose plan is valid; only better plans are looked for.
        ``bound_fn`` replaces the knapsack bound (tests); ``walk`` adds its bound to it;
        ``limit``: stop (unproven) after that many labels; ``lp`` adds its reduced-cost bound;
        ``node_depth``: the LP is solved again (:meth:`.lp_bound.LPBound.node`) for every label of at most
        that many moves about to be expanded, with its path fixed, and its subtree uses that LP's bounds,
        when it has at least ``node_energy`` (:data:`NODE_ENERGY` unless given) of the budget left; below
        ``node_sure`` moves (:data:`NODE_SURE` unless given) always, deeper only after a *trial*: the label's
        subtree is searched with its parent's bounds, and only when that grows past ``node_trial`` labels
        (:data:`NODE_TRIAL`) does the label get its node LP (a small subtree is not worth an LP). With
        :data:`TRIAL_RESUME` that LP drops the subtree or bounds the rest of it: every frame of the subtree on the
        stack takes its bounds (path value, moves, child bound) when it next moves, and values its children not yet
        expanded again; the labels expanded so far stay expanded. Otherwise the trial is stopped, its labels are
        taken out of the dominance fronts, and the subtree is searched again under the node LP.

        Dominance stays exact either way: a label that a trial's label dominated stays dropped, and may, as every
        continuation of it is one of the dominating label's with no less Λ, which the search covers (expanded, or
        dropped by a sound bound, the node LP's included, or by another dominating label). Searched again, the
        subtree's labels would meet their own copies in the fronts: hence the forgetting there.
        """
        best = [NO, None, False]  # Λ, options, rendezvous
        if incumbent is not None and incumbent.options is not None:
            best = [incumbent.lambda_, incumbent.options, incumbent.rendezvous]
        counts = [0, 0, 0, 0, 0]  # expanded, pruned by a bound (but the walk's), by dominance; trials stopped; walk
        if self.impossible:  # no plan (better than the incumbent: with ``keep``) exists
            found = best[1] is not None
            return Outcome(best[1], best[2], best[0] if found else None, True, 0, 0, 0, None)
        root = self.upper(0, START, 0, 0)
        fronts: dict[tuple[int, int], list[list[int]]] = {}
        path: list[int] = []
        critical, energy = self.critical, self.energy
        upper, ending = bound_fn or self.upper, self.ending
        if walk is not None:
            # per move: Λ less its area's penalty, and the walk values of its end point by the
            # buckets left (the penalties' total in), so that a child's walk bound is one lookup
            cols, wstep = _walk_columns(walk), walk.step
            wrow, wpi = walk.row, walk.pi_bit
            moves = {p: [(b, n, q, de, dl, dl - wpi[b], cols[wrow[q], walk.parea[wrow[p]]])
                         for b, n, q, de, dl in row] for p, row in self.moves.items()}
            root = min(root, walk.upper(0.0, START, 0, 0))
        else:
            wstep, never = energy + 1, [-NO]  # every walk bound +inf: the knapsack's alone
            moves = {p: [(b, n, q, de, dl, 0, never) for b, n, q, de, dl in row] for p, row in self.moves.items()}
        wmoves = moves
        if lp is not None and lp.ok:
            # per move: its penalty, and its penalty with the least penalty from its end to an ending
            pen, col, tail = lp.pen.tolist(), lp.col, lp.tail
            moves = {p: [(*m, pen[col[(p, m[1])]], pen[col[(p, m[1])]] + tail[m[2]]) for m in row]
                     for p, row in moves.items()}
            lz0 = lp.value + LP_MARGIN  # the bounds below are lz less penalties: the margin is in all of them
            root = min(root, math.floor(lz0 - tail[START]))
            lf0 = lp.left_of(self)
        else:
            moves = {p: [(*m, 0.0, 0.0) for m in row] for p, row in moves.items()}
            lz0, lf0, node_depth = math.inf, None, 0
        # the walk's moves the node tables are built from (``wmoves``, or once the walk is optimised again its moves,
        # :data:`REWALK_AFTER`) and that walk's penalties (``None``: the first walk's); the labels to expand before that
        # (-NO: never again) and whether it was done
        wcur = [wmoves, None]
        rewalk = [-NO if walk is None or node_depth <= 0 or REWALK_AFTER is None else REWALK_AFTER, False]

        def node_table(nlp: LPBound, done: int, q: int, need: float, ok: list | None = None, wm=None) -> dict:
            """The moves of the labels below a node LP's label (set ``done``, at ``q``) with that LP's penalties,
            those no plan of Λ >= ``need`` takes dropped (:meth:`.lp_bound.LPBound.open_moves`; ``ok``: its answer);
            the walk's part from ``wm`` (the current walk's moves unless given), kept as the table's ``w``."""
            if ok is None:
                ok = nlp.open_moves(q, done, need - LP_MARGIN).tolist()
            pen, col, tail = nlp.pen.tolist(), nlp.col, nlp.tail
            if wm is None:
                wm = wcur[0]

            def row(p: int) -> list:
                return [(*m, pen[j], pen[j] + tail[m[2]]) for m in wm[p]
                        if not done & m[0] and ok[j := col[(p, m[1])]]]

            out = _Lazy(row)  # a point's row when a label of the subtree is there (most are never)
            out.w = wm
            return out

        def _rewalk() -> None:
            """The walk bound optimised again on this search's moves, from the walk's penalties towards the
            incumbent: the node tables made from now on use it (a frame's walk part ``z`` is its Λ less its set's
            penalties under the walk of its move table: recomputed where a node LP's subtree starts on the new one).
            Any walk of the same buckets bounds this search's plans, so each frame may use either. Not when the walk
            bound has dropped at most :data:`REWALK_SHARE` times the children the other bounds dropped so far."""
            rewalk[0] = -NO  # once
            if counts[4] <= REWALK_SHARE * counts[1]:
                return
            w2 = WalkBound(self)
            if not w2.ok or w2.step != walk.step or w2.nb != walk.nb:  # the moves' bucket lookups are the same
                return
            w2.warm(walk, best[0], REWALK_STEPS, deadline, REWALK_THETA)
            if w2.table is None or w2.root >= walk.root:
                return
            cols2, wrow2, wpi2, parea2 = _walk_columns(w2), w2.row, w2.pi_bit, w2.parea
            wcur[0] = _Lazy(lambda p: [(b, n, q, de, dl, dl - wpi2[b], cols2[wrow2[q], parea2[wrow2[p]]])
                                       for b, n, q, de, dl in self.moves[p]])
            wcur[1], rewalk[1] = wpi2, True

        # no trial (the node LP at once) for a label whose bound is this far above the incumbent: its subtree is
        # seldom small
        skip, skip_after = TRIAL_SKIP * max(1, root - best[0]), TRIAL_SKIP_AFTER
        # the knapsack bound's budget left below which it is asked, its calls and the children it dropped: in a search
        # with the LP it is asked no more once it dropped fewer than KNAP_RATE of its first KNAP_TEST children
        knap = [KNAP_REM * energy if lp is not None and lp.ok else energy, 0, 0]
        knap_test = KNAP_TEST if lp is not None and lp.ok else -1
        most_end = max([0, *(r[1] for r in self.rend.values() if r is not None)])  # no ending adds more
        stop_at = limit if limit is not None else -1
        use_lpc = lf0 is not None and LP_CHILD
        steps: list[int] = []  # the points of the path's moves (with node LPs)
        track = node_depth > 0
        sure = NODE_SURE if node_sure is None else node_sure
        budget = NODE_TRIAL if node_trial is None else node_trial
        # while a trial runs: the label count that stops it, its root (path length, set, point, the LP above it) and
        # (re-search mode) the labels it put in the fronts
        trial = [-NO, None, None]
        resume = TRIAL_RESUME
        # node LPs that took over a trial's subtree while it was searched (:func:`_switch`): (the root's path length,
        # the LP, its move table, its child bound, its Z with the margin, its open moves, its penalties as a list)
        ovs: list[tuple] = []
        tried = [0, 0]  # node LPs after a trial, and how many of them dropped their label
        node_left = (NODE_ENERGY if node_energy is None else node_energy) * energy  # node LPs only for labels with at least this much energy left
        shared, derived, child_upper = self.shared, self.derived, self.child_upper
        shared_after = (SHARED_AFTER if self.child else -NO) if use_bound and bound_fn is None else -NO  # -NO: never

        def expand(done: int, p: int, used: int, lam: int, z: float, lz: float, up: Items | None = None,
                   last: int = 0, pls: tuple | None = None, mv: dict = moves, lf: tuple | None = lf0,
                   depth: int = 0, at: LPBound | None = lp) -> None:
            """Expand the label; ``z``: its Λ less the penalties of its set (the walk bound's part);
            ``lz``: the LP's ``Z`` less the penalties of its path;
            ``up``: the parent's items for :meth:`child_upper` if it built them, ``last``: the area surveyed last;
            ``mv``, ``lf``: the moves with the penalties of the LP that bounds this subtree and its child bound
            (``pls`` its answer for the parent); ``depth``: the moves on the path; ``at``: that LP (a node LP's
            view, or the root's)."""
            # only a frame that starts inside a trial can be taken over (:func:`_switch`): it watches ``ovs``
            gen = -1 if trial[2] is None else len(ovs)
            c = counts[0] = counts[0] + 1
            if c & 255 == 0:
                deadline.check()
            if c == stop_at:
                raise _Limit
            if c >= trial[0]:
                if not resume:
                    raise _Trial
                _switch()
            if gen >= 0 and len(ovs) != gen:  # a node LP took over the subtree this label is in: its bounds now
                o = _taken(ovs, gen, depth)
                gen = len(ovs)
                if o is not None:
                    lz, mv, lf, at, pls = _lz(o, depth, steps, path), o[2], o[3], o[1], None
            if done & critical == critical and lam + most_end > best[0]:
                end = ending(p, used)
                if end is not None and lam + end[0] > best[0]:
                    best[0], best[1], best[2] = lam + end[0], tuple(path), end[1]
            children, items, ls = [], None, None
            rem, thr = energy - used, best[0] + 1
            for b, n, q, de, dl, dz, col, lpen, lpt in mv[p]:
                if done & b or de > rem:
                    continue
                if lz - lpt < thr:
                    counts[1] += 1
                    continue
                z2 = z + dz
                wub = z2 + col[(rem - de) // wstep]
                if wub < thr:  # the walk bound (a lookup) before the LP's child bound (its items built once a label)
                    counts[4] += 1
                    continue
                if use_lpc:
                    if ls is None:
                        ls = lf[0](done) if pls is None else lf[1](pls, last, done)
                        tot, mb = ls[0], ls[1]
                    lub = lz - lpen - (tot - mb[b.bit_length() - 1])
                    if lub < thr:
                        counts[1] += 1
                        continue
                else:
                    lub = lz - lpt
                d2, u, l2 = done | b, used + de, lam + dl
                if use_bound and rem - de <= knap[0]:
                    ub = upper(d2, q, u, l2)
                    knap[1] += 1
                    if ub < thr:
                        knap[2] += 1
                    if knap[1] == knap_test and knap[2] < KNAP_RATE * knap_test:
                        knap[0] = -1  # no child has less than nothing left: never asked again
                else:
                    ub = -NO
                if wub < ub:
                    ub = wub
                if lub < ub:  # the LP's bounds too: children in the order of the least bound, checked again below
                    ub = lub
                if ub >= thr and counts[0] > shared_after:
                    if items is None:
                        items = shared(done) if up is None else derived(up, last, done)
                    ub2 = child_upper(items, b, u, l2)
                    if ub2 < ub:
                        ub = ub2
                if ub < thr:
                    counts[1] += 1
                    continue
                label = [u, l2, 1]
                if use_dominance:
                    key = (d2, q)
                    front = fronts.get(key)
                    if trial[1] is not None:
                        trial[1].append((key, label))
                    if front is None:
                        fronts[key] = [label]
                    else:
                        for f in front:
                            if f[0] <= u and f[1] >= l2:
                                break
                        else:
                            f = None
                        if f is not None:  # dominated by a label of the front
                            counts[2] += 1
                            continue
                        gone = False
                        for f in front:
                            if f[0] >= u and f[1] <= l2:
                                f[2], gone = 0, True  # dominated by the new label: not expanded any more
                        if gone:
                            front[:] = [f for f in front if f[2]]
                        front.append(label)
                children.append((ub, n, d2, q, u, l2, z2, lz - lpen, label))
            children.sort(key=_first, reverse=True)
            redo = None
            for ub, n, d2, q, u, l2, z2, lz2, label in children:
                if not label[2]:
                    counts[2] += 1
                    continue
                if gen >= 0:
                    if len(ovs) != gen:  # as at the top: this frame's children valued again with the new LP
                        o = _taken(ovs, gen, depth)
                        gen = len(ovs)
                        if o is not None:
                            redo, lz, mv, lf, at = o, _lz(o, depth, steps, path), o[2], o[3], o[1]
                            ls = lf[0](done) if use_lpc else None
                    if redo is not None:
                        j = redo[1].col[(p, n)]
                        if not redo[5][j]:
                            counts[1] += 1
                            continue
                        lpen = redo[6][j]
                        lz2 = lz - lpen
                        lub = lz2 - redo[1].tail[q]
                        if use_lpc:
                            lub = min(lub, lz2 - (ls[0] - ls[1][(d2 & ~done).bit_length() - 1]))
                        if lub < ub:
                            ub = lub
                if ub < best[0] + 1:
                    counts[1] += 1
                    continue
                path.append(n)
                if track:
                    steps.append(p)
                if depth < node_depth and energy - u >= node_left and trial[1] is None and (
                        depth < sure or tried[0] < TRIAL_RATE_AFTER or tried[1] >= TRIAL_RATE * tried[0]):
                    trying = depth >= sure and (ub - best[0] < skip or counts[0] < skip_after)
                    if trying and _tried(d2, q, u, l2, z2, lz2, items, d2 & ~done, ls, mv, lf, depth + 1, at):
                        pass  # the subtree ended within the trial (or under the node LP that took it over)
                    else:
                        if counts[0] >= rewalk[0]:
                            _rewalk()
                        nlp = lp.node([lp.col[pn] for pn in zip(steps, path, strict=True)], d2, NODE_ROUNDS,
                                      best[0] + 1 - LP_MARGIN, at)
                        tried[0] += depth >= sure
                        if nlp is None:  # no optimal LP: the subtree keeps this LP's bounds
                            expand(d2, q, u, l2, z2, lz2, items, d2 & ~done, ls, mv, lf, depth + 1, at)
                        elif nlp.tail is None or nlp.value + LP_MARGIN - nlp.tail[q] < best[0] + 1:
                            counts[1] += 1
                            tried[1] += depth >= sure
                        else:
                            wm = wcur[0]
                            if wm is not getattr(mv, "w", wmoves):  # this frame's z is under the first walk
                                z2 = _walk_z(l2, d2, wcur[1])
                            expand(d2, q, u, l2, z2, nlp.value + LP_MARGIN, items, d2 & ~done, None,
                                   node_table(nlp, d2, q, best[0] + 1, wm=wm), nlp.left_of(self, d2), depth + 1,
                                   nlp)
                else:
                    expand(d2, q, u, l2, z2, lz2, items, d2 & ~done, ls, mv, lf, depth + 1, at)
                if track:
                    steps.pop()
                path.pop()

        def _tried(*args) -> bool:
            """Expand the label (``args`` as :func:`expand`'s) as a trial: ``True`` when its subtree ended within
            the trial's budget or (:data:`TRIAL_RESUME`) under the node LP that took it over (:func:`_switch`),
            or that node LP dropped it; else (re-search mode) ``False`` with the trial's labels taken out of the
            dominance fronts."""
            trial[0], trial[1], trial[2] = counts[0] + budget, [], (len(path), args[0], args[1], args[-1],
                                                                    getattr(args[9], "w", wmoves))
            at, at_steps = len(path), len(steps)
            try:
                expand(*args)
                return True
            except _Trial:
                del path[at:], steps[at_steps:]  # the trial's labels left theirs on
                if resume:  # the node LP dropped the subtree (:func:`_switch`)
                    return True
                _forget(fronts, trial[1])
                counts[3] += 1
                return False
            finally:
                trial[0], trial[1], trial[2] = -NO, None, None

        def _switch() -> None:
            """A trial outgrew its budget: the node LP of its root, which then bounds the rest of the subtree (each
            frame of it takes its bounds when it next moves, :func:`_taken`), or drops it (``_Trial``). Nothing is
            searched again, so the trial's labels stay in the fronts: a label they dominate is dropped rightly, its
            continuations being theirs with no less Λ, which the search covers (expanded, or dropped by a sound
            bound: by this node LP too, which bounds every plan through the root's path)."""
            r, d_root, q_root, start, wm = trial[2]  # wm: the walk of the trial's frames (their z is under it)
            trial[0], trial[1], trial[2] = -NO, None, None  # the trial is over: node LPs and trials below again
            counts[3] += 1
            if counts[0] >= rewalk[0]:
                _rewalk()
            nlp = lp.node([lp.col[pn] for pn in zip(steps[:r], path[:r], strict=True)], d_root, NODE_ROUNDS,
                          best[0] + 1 - LP_MARGIN, start)
            tried[0] += 1
            if nlp is None:  # no optimal LP: the subtree keeps the bounds it has
                return
            if nlp.tail is None or nlp.value + LP_MARGIN - nlp.tail[q_root] < best[0] + 1:
                counts[1] += 1
                tried[1] += 1
                raise _Trial
            ok = nlp.open_moves(q_root, d_root, best[0] + 1 - LP_MARGIN).tolist()
            ovs.append((r, nlp, node_table(nlp, d_root, q_root, best[0] + 1, ok, wm), nlp.left_of(self, d_root),
                        float(nlp.value) + LP_MARGIN, ok, nlp.pen.tolist()))

        proven = True
        collecting = gc.isenabled()
        gc.disable()  # labels hold no cycles; the collector's passes over them cost ~20 % of a long search
        try:
            expand(0, START, 0, 0, 0.0, lz0)
        except (TimeUp, _Limit):
            proven = False
        finally:
            if collecting:
                gc.enable()
        found = best[1] is not None
        return Outcome(
            best[1] if found else None, best[2], best[0] if found else None, proven,
            counts[0], counts[1] + counts[4], counts[2], None if root == NO else int(root), counts[0] > shared_after,
            trials=counts[3], walk_again=rewalk[1],
        )


def _improved(search: LabelSearch, first: Outcome) -> Outcome:
    """``first`` with the best plan local search finds from its plan or from scratch, if that is better."""
    best = first
    for start in (first.options, None):
        found = local_search(search, start)
        if found is not None and (best.lambda_ is None or found[2] > best.lambda_):
            best = replace(best, options=found[0], rendezvous=found[1], lambda_=found[2])
    return best


def _added(out: Outcome, before: Outcome) -> Outcome:
    """``out`` with the labels counted in ``before`` (an earlier search) added."""
    return replace(out, labels=out.labels + before.labels, pruned_bound=out.pruned_bound + before.pruned_bound,
                   pruned_dominance=out.pruned_dominance + before.pruned_dominance, trials=out.trials + before.trials)


def _walk_stage(search: LabelSearch, wb: WalkBound, inc: Outcome, deadline: Deadline, dominance: bool,
                use_lp: bool = False, node_depth: int = 0, node_energy: float | None = None) -> Outcome:
    """Search with the walk bound in rounds of :data:`WALK_ROUNDS`: a few subgradient steps, a search of
    a few labels (it ends there when the bound is already tight), more steps, a longer search, ...
    the last round unlimited, with ``use_lp`` the LP bound (:mod:`.lp_bound`) added to it and the moves
    no better plan than the incumbent takes dropped. Each round starts from the best plan found so far.
    With ``node_depth`` (node LPs, :meth:`LabelSearch.run`) the LP comes in round :data:`NODE_LP_ROUND`
    already, and that round is the last (no more subgradient steps: the node LPs bound better)."""
    lp_round = NODE_LP_ROUND if use_lp and node_depth else LP_ROUND
    for k, (steps, limit) in enumerate(WALK_ROUNDS):
        if k == 0:
            wb.optimise(inc.lambda_, iters=steps, deadline=deadline, theta=WALK_THETA)
        elif not (node_depth and k >= lp_round):
            wb.more(inc.lambda_, steps - wb.steps, deadline)
        # settled (the steps reached the incumbent or found no direction): no more steps, but the searches keep
        # their limits, so that a search that grows large still gets the LP round
        last = k == len(WALK_ROUNDS) - 1 or (wb.settled and not use_lp) or (node_depth > 0 and k >= lp_round)
        lp = None
        if use_lp and k >= lp_round:
            lp = LPBound(search)
            lp.solve(deadline=deadline)
            if not lp.ok:
                lp = None
            elif inc.lambda_ is not None:
                search, lp = better_only(search, lp, inc.lambda_, deadline, node_depth > 0)
            if lp is not None and node_depth:
                prepare_node_lps(lp)
        out = _added(search.run(deadline, inc, use_dominance=dominance, walk=wb, limit=None if last else limit,
                                lp=lp, node_depth=node_depth if lp is not None else 0, node_energy=node_energy), inc)
        if lp is not None:
            out = replace(out, lp_bound=math.floor(lp.value + LP_MARGIN), node_lps=lp.nodes)
        if out.proven or last:
            return out
        inc = out
    raise AssertionError("the last round is unlimited")


def better_only(search: LabelSearch, lp: LPBound, incumbent: int, deadline: Deadline,
                node_lps: bool) -> tuple[LabelSearch, LPBound | None]:
    """The search for plans better than ``incumbent`` only, by the solved LP ``lp``: probing (:func:`_probed`) makes
    critical the areas every such plan surveys, reduced-cost fixing (:meth:`.lp_bound.LPBound.fixed`) drops the moves
    none takes; with ``node_lps`` the LP restricted to the moves kept (:data:`NODE_LP_KEPT`). Returns the restricted
    search (:meth:`LabelSearch.restricted`; ``impossible`` when no plan can beat ``incumbent``) and the LP (``None``
    when a solve failed). Any plan above ``incumbent`` is a plan of the restricted search, so a bound or a proof
    there holds for the plans above ``incumbent`` of the whole problem."""
    lp, must = _probed(lp, incumbent, deadline)
    search = search.restricted(None if lp is None else lp.fixed(incumbent, LP_MARGIN), must)
    if lp is not None and node_lps and NODE_LP_KEPT and not search.impossible:
        lp.restrict(search, deadline)
        if not lp.ok:
            lp = None
    return search, lp


def prepare_node_lps(lp: LPBound) -> None:
    """The LP made ready for node LPs (:meth:`.lp_bound.LPBound.node`): its slack cuts dropped
    (:data:`DROP_SLACK_CUTS`), its basis kept as each node LP's start."""
    if DROP_SLACK_CUTS:
        lp.drop_slack_cuts()
    lp.keep_basis()


def _probed(lp: LPBound, incumbent: int, deadline: Deadline) -> tuple[LPBound | None, int]:
    """Probing: an area whose LP with it left out bounds below ``incumbent + 1`` is in every better plan. Tried on
    the :data:`PROBES` areas the LP surveys least, but more than never, in place and warm (:meth:`LPBound.fix_area`);
    returns the LP with those areas in (solved; ``None`` if that solve failed) and their bits."""
    must = 0
    order = sorted((y, b) for b, y in lp.y.items() if 0.01 < y < 0.99 and lp.area_row(b) is not None)
    for _y, b in order[:PROBES]:
        lp.fix_area(b, 0)
        lp.solve(rounds=PROBE_ROUNDS, deadline=deadline)  # any round's Z bounds: a few suffice for a probe
        out = lp.ok and math.floor(lp.value + LP_MARGIN) < incumbent + 1
        lp.fix_area(b, 1 if out else None)
        must |= b if out else 0
    lp.solve(deadline=deadline)
    return (lp if lp.ok else None), must


_COLUMNS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _walk_columns(walk: WalkBound) -> dict:
    """``(row, x) -> [bucket]``: :meth:`.walk_bound.WalkBound.columns` as a lazy dict, each column made a list when
    a move first asks for it (the moves ask for ~1/3 of the ~460 at Level 1 with 20 areas: the whole table as lists
    cost 2-5 ms a search), kept while the walk's table is the same (the walk stage's rounds after the last
    subgradient step search with one table)."""
    got = _COLUMNS.get(walk)
    if got is None or got[0] is not walk.table or got[1] != walk.total:
        t = walk.table.transpose(1, 2, 0) + (walk.total + 1e-6)  # as columns() computes it, one copy
        got = _COLUMNS[walk] = (walk.table, walk.total, _Lazy(lambda k: t[k].tolist()))
    return got[2]


def _taken(ovs: list, gen: int, depth: int) -> tuple | None:
    """The last node LP of ``ovs`` after its first ``gen`` that took over a subtree (:meth:`LabelSearch.run`) holding
    the frame of a label of ``depth`` moves (its root at most that deep: the frames above it are not in it), or
    ``None``."""
    for k in range(len(ovs) - 1, gen - 1, -1):
        if ovs[k][0] <= depth:
            return ovs[k]
    return None


def _walk_z(lam: int, done: int, pi_bit: dict) -> float:
    """A label's walk part (:meth:`LabelSearch.run`): its Λ ``lam`` less the penalties ``pi_bit`` of its set
    ``done``."""
    z = float(lam)
    while done:
        z -= pi_bit[done & -done]
        done &= done - 1
    return z


def _lz(o: tuple, depth: int, steps: list, path: list) -> float:
    """The LP path value, under the node LP ``o`` of :func:`_taken`, of the label of ``depth`` moves on the search's
    path (``steps``: the moves' points, ``path``: their options): its Z less the penalties of the moves below its
    root (those above it are fixed in that LP, their reduced costs in its Z)."""
    pen, col = o[6], o[1].col
    v = o[4]
    for k in range(o[0], depth):
        v -= pen[col[(steps[k], path[k])]]
    return v


def _forget(fronts: dict, added: list) -> None:
    """Take the labels ``added`` (``(key, label)``, a stopped trial's) out of the dominance ``fronts``."""
    for key, label in added:
        front = fronts[key]
        for k, f in enumerate(front):
            if f is label:
                del front[k]
                break


def _first(child: tuple) -> float:
    return child[0]


class _Lazy(dict):
    """A dict whose value for a missing key is ``make(key)``, kept."""

    def __init__(self, make) -> None:
        super().__init__()
        self.make = make

    def __missing__(self, key):
        value = self[key] = self.make(key)
        return value


class _Limit(Exception):
    """The label limit of :meth:`LabelSearch.run` was reached."""


class _Trial(Exception):
    """A trial of :meth:`LabelSearch.run` (a subtree searched before its node LP) grew past its budget."""


#: labels searched with the knapsack bound alone before the walk bound is built (small missions end here)
FIRST_LABELS = 300
#: the walk stage's rounds: subgradient steps on the penalties by then, labels that round's search may take
WALK_ROUNDS: tuple[tuple[int, int | None], ...] = ((6, 500), (13, 2000), (20, 8000), (20, None))
#: the first subgradient step's factor (Polyak's rule: 0 < theta <= 2)
WALK_THETA = 2.0
#: labels a search expands before it adds :meth:`LabelSearch.child_upper` (ways in only from areas not
#: surveyed) to a child's bounds: ~20 µs a label, it pays only in large searches (the decision record)
SHARED_AFTER = 100_000
#: the LP bound (:mod:`.lp_bound`) in the walk stage
LP_BOUND = True
#: the first round of :data:`WALK_ROUNDS` that adds it (the last always does): its LP costs 10-70 ms at Level 1
#: with 20 areas and more at Level 2, more than searches of up to ~10 000 labels, which the rounds before end
LP_ROUND = 3
#: added to the LP's Z: its bounds are sums of floats (penalties of ~1e3, Z of ~1e5)
LP_MARGIN = 1e-3
#: the LP's child bound (:meth:`.lp_bound.LPBound.left_of`) on top of its path bound
LP_CHILD = True
#: node LPs (:meth:`.lp_bound.LPBound.node`): the LP re-solved, its label's path fixed, for the labels of at most
#: this many moves in the searches that use the LP
NODE_DEPTH = 8
#: node LPs for the labels of fewer moves than this always, deeper ones only when a trial of their subtree with
#: their parent's bounds grows past NODE_TRIAL labels (:meth:`LabelSearch.run`)
NODE_SURE = 4
NODE_TRIAL = 35
#: ... and no trial, the node LP at once, for a label whose bound is above the incumbent by at least this fraction
#: of the root's gap (the search's root bound less its first incumbent): such subtrees outgrow a trial
TRIAL_SKIP = 0.3
#: ... once the search has expanded this many labels (in smaller searches most subtrees end within a trial)
TRIAL_SKIP_AFTER = 2000
#: no more trials once at least TRIAL_RATE_AFTER node LPs after one have dropped their label in fewer than this
#: fraction of them (the node LPs do not pay for the trials)
TRIAL_RATE = 0.3
TRIAL_RATE_AFTER = 8
#: in the searches with the LP bound, the knapsack bound only for children with at most this fraction of the
#: budget left: above it (15-25 % of its calls at Level 1 with 20 areas) it seldom drops a child that the other
#: bounds do not drop a move later (seeds 1-5: 10 labels more in 35k)
KNAP_REM = 0.5
#: ... and no more once it has dropped fewer than KNAP_RATE of its first KNAP_TEST children (a call costs ~2.5 µs, a
#: label ~13: below ~0.2 it costs more than the labels it saves; L1/20 seed 2: 0.05 of 11k calls, 20 more labels
#: without it; the other seeds of L1/16-20 0.2-0.5)
KNAP_TEST = 2000
KNAP_RATE = 0.1
#: a node LP's solves: its violated cuts added, solved again
NODE_ROUNDS = 1
#: ... and with at least this fraction of the budget left (a label's subtree shrinks with its energy)
NODE_ENERGY = 0.0
#: before the node LPs, the cuts slack at the root LP's solution with a zero dual leave the solver (they cost
#: about half of a node LP's time and seldom bind there)
DROP_SLACK_CUTS = True
#: the round of :data:`WALK_ROUNDS` that adds the LP, with node LPs, and is the last
NODE_LP_ROUND = 1
#: probing: the LP's fractional areas tried (each one LP of at most PROBE_ROUNDS rounds of cuts)
PROBES = 4
PROBE_ROUNDS = 2
#: a trial that outgrows NODE_TRIAL is not searched again: its root's node LP takes over the rest of its subtree
TRIAL_RESUME = True
#: with node LPs, the LP restricted to the moves reduced-cost fixing kept (:meth:`.lp_bound.LPBound.restrict`, ~40 %
#: at Level 1 with 20 areas) before the search: a node LP's solve costs ~20 % less, its bounds are no weaker
NODE_LP_KEPT = True
#: with node LPs, at the first node LP after this many labels (``None``: never), the walk bound is optimised again on
#: the search's own moves (:meth:`.walk_bound.WalkBound.warm`: REWALK_STEPS subgradient steps of factor REWALK_THETA
#: from its penalties towards the incumbent) and the node LPs' subtrees from then on use it, if by then the walk bound
#: has dropped more than REWALK_SHARE times the children the other bounds dropped (where the LP's bounds do the
#: pruning a new walk drops no label: L1/20 seed 5). ~10 ms: L1/20 seed 2 10194 -> 6754 labels, seed 3 7042 -> 6636;
#: the L1/16 searches end before it
REWALK_AFTER: int | None = 500
REWALK_STEPS = 3
REWALK_THETA = 1.0
REWALK_SHARE = 0.3
#: improve the first search's plan by local search (:mod:`.local_search`) before the walk stage
LOCAL_SEARCH = True


def plan_labels(mission: Mission, level: int, *, timeout: float | None = None, bound: bool = True,
                dominance: bool = True, walk: bool = True, child: bool = True, lp: bool = True,
                node_depth: int | None = None, node_energy: float | None = None) -> PlanResult:
    """Plan ``mission`` at ``level`` by label setting (see the module docstring).

    ``bound``/``dominance``/``walk``/``child``: the pruning rules (all sound; off only to measure them);
    ``node_depth``, ``node_energy``: the node LPs of :meth:`LabelSearch.run` (:data:`NODE_DEPTH` where an area
    has one option, else none; 0: the LP of the root alone).
    A first search of :data:`FIRST_LABELS` labels with the knapsack bound gives the
    incumbent; when it has not finished, local search improves that plan, the walk bound
    (:mod:`.walk_bound`) is optimised against it and the search runs again
    with both bounds.

    >>> from gravitas_smt.mission.spec import Area, Mission
    >>> m = Mission((0, 0), (100, 0), 1000, (Area("A", (10, 0), 30, 30, 500),), reward_rendezvous=7)
    >>> r = plan_labels(m, 1)
    >>> r.status.value, r.lambda_, [str(s) for s in r.plan]
    ('optimal', 381, ['A'])
    """
    t0 = time.process_time()
    deadline = Deadline(timeout)
    prob = decision_problem(mission, level)
    t1 = time.process_time()
    search = LabelSearch(prob)
    search.child = child
    t2 = time.process_time()
    first = search.run(deadline, use_bound=bound, use_dominance=dominance,
                       limit=FIRST_LABELS if walk and bound else None)
    out, walk_root, t_walk = first, None, 0.0
    if not first.proven and not deadline.expired():
        tw = time.process_time()
        if LOCAL_SEARCH:
            first = _improved(search, first)
        wb = WalkBound(search)
        out = first
        # node LPs where an area has one option (Level 1): the LP is the route's arcs and a node LP costs ~1 ms;
        # at Level 2 (~6 patterns an area) they cost more than the labels they save (the decision record)
        if node_depth is None:
            node_depth = NODE_DEPTH if len(prob.options) == len(search.areas) else 0
        try:
            if wb.ok:
                out = _walk_stage(search, wb, first, deadline, dominance, lp and LP_BOUND, node_depth, node_energy)
                walk_root = wb.root
            else:
                out = _added(search.run(deadline, first, use_dominance=dominance), first)
        except TimeUp:
            pass
        t_walk = time.process_time() - tw
    t3 = time.process_time()
    stats = Stats(
        engine="labels",
        seconds=t3 - t0,
        states=out.labels,
        encode_seconds=t2 - t0,
        solve_seconds=t3 - t2,
        peak_memory_bytes=peak_rss_bytes(),
        search="depth-first label setting" + (", knapsack bound" if bound else "")
        + (", walk bound" if walk_root is not None else "") + (", dominance" if dominance else "")
        + (f", child bound (past {SHARED_AFTER} labels)" if out.child_bound else "")
        + (", LP bound" if out.lp_bound is not None else "")
        + (f", {out.node_lps} node LPs" if out.node_lps else "")
        + (", walk bound optimised again" if out.walk_again else ""),
        extra={
            "tables_seconds": round(t1 - t0, 6),
            "walk_seconds": round(t_walk, 6),
            "walk_root_bound": None if walk_root is None or walk_root == -math.inf else math.floor(walk_root + 1e-6),
            "lp_bound": out.lp_bound,
            "node_lps": out.node_lps,
            "node_trials_stopped": out.trials,
            "walk_again": out.walk_again,
            "pruned_by_bound": out.pruned_bound,
            "pruned_by_dominance": out.pruned_dominance,
            "lambda_upper_bound": out.lambda_ if out.proven else out.root_bound,
        },
    )
    best = None
    if out.options is not None:
        chosen = [prob.options[n] for n in out.options]
        report = mission.report == "required"
        best = (plan_of(prob, chosen, report, out.rendezvous), out.lambda_)
    if best is None and out.proven:
        return PlanResult(Status.INFEASIBLE, "labels", level, stats=stats,
                          reason="exhaustive label search: no plan reaches the goal")
    result = result_of(prob, best, out.proven, stats, "labels")
    if not out.proven:
        why = f"time limit of {timeout:g} s"
        reason = (f"{why}: the best plan found, optimality not proven" if best is not None
                  else f"{why} before any plan")
        result = replace(result, reason=reason)
    return result

