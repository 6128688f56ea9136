"""The walk bound's prefix tree as clauses: a branch-and-bound tree that Z3 checks for the survey smt.

Contract: if some plan has a Λ above ``lower`` (the incumbent's), then one
with no smaller Λ either satisfies every clause of :func:`prefix_tree` (its
node literals read as the prefixes they name) or starts with one of its
frontier prefixes. So if Z3 finds the clauses with the step structure of
:func:`skeleton_text` unsatisfiable, every plan better than ``lower`` is
matched by one below a frontier prefix, and with no frontier none exists.
The bound clauses are implied by ``Λ > lower``; the dominance clauses only
keep one of two prefixes, as the label search does, so the clauses are not
asserted beside the pair dominance of the encoding (the two rules could
choose differently).

Why: on the hard seeds Z3 spent its time below the walk cuts
(``prefix -> Λ <= bound``) in the arithmetic of the decision encoding (1-3 ms
a conflict), though the prefix tree the cuts came from was already closed.
Here the tree is written as propositional clauses over the encoding's
decision literals (``x{j}_{n}``: option ``n`` at step ``j``; ``used{j}``),
one node at a time, depth first (children by bound, best first), for the
label ``(set, position, energy, Λ)`` each prefix fixes exactly:

* an open node, where stopping there (the best ending, the critical areas
  surveyed) is no better than ``lower``, continues, with one of its open
  children (``t -> used{k} ∧ (x{k}_{n1} ∨ …)``, one clause: with the
  encoding's one option a step this rules out every other child; written as
  two, ``t -> used{k}`` and ``t ∧ used{k} -> …``, the structure check took up
  to a quarter longer on trees of 100-1 000 clauses); a node whose stop beats ``lower`` is left to
  the frontier (``not t``), or, with ``improve``, raises ``lower`` to that
  plan (every rule below that closed a child for the old ``lower`` closes it
  for a higher one, so the clauses hold for the last ``lower``); every child
  past the ``budget`` is a frontier prefix;
* a child is closed, left out of its parent's clause, when its bound (the
  smallest of the knapsack bound, the walk bound, admissible for any
  penalties, optionally the label search's child bound, and with an LP of
  :mod:`.lp_bound` its path bound ``Z - Σ pen - tail`` and child bound, by
  weak duality whatever the LP solver returned, from the root's LP or from a
  node LP re-solved with the prefix fixed) is at most ``lower``, or when
  another prefix with the same surveyed set and position (so of the same
  length) dominates it (no more energy, no less Λ: every continuation of it
  is open to the other with the same gains; the first of equals kept, a
  prefix not yet expanded dropped when a later one dominates it: the label
  search's rule); a node whose node LP bounds it at most ``lower`` is
  closed (``not t``).

The search for a better plan below a frontier prefix is Z3's, on the whole
encoding, under the prefix as assumptions (:func:`~.smt.plan_smt`'s ``split``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..deadline import NEVER, Deadline, TimeUp
from ..mission.tables import START
from .labels import LP_MARGIN, NODE_ROUNDS  # the LP's margin on its sums of floats, a node LP's solves
from .smtlib import _or
from .walk_bound import NO, WalkBound

if TYPE_CHECKING:
    from .labels import LabelSearch
    from .lp_bound import LPBound


@dataclass
class PrefixTree:
    """The clauses of one tree and what it left open (prefixes as option indices, one per step)."""

    clauses: list[str] = field(default_factory=list)
    decls: list[str] = field(default_factory=list)  # the node literals' declarations
    frontier: list[tuple[int, ...]] = field(default_factory=list)
    nodes: int = 0  # prefixes looked at
    by_bound: int = 0  # closed by the bound
    by_dominance: int = 0  # closed by dominance
    node_lps: int = 0  # node LPs solved
    lower: int = NO  # the ``lower`` its clauses hold for (with ``improve``: its best plan's Λ, if that is higher)
    best: tuple[tuple[int, ...], bool, int] | None = None  # with ``improve``: its best plan (options, rendezvous, Λ)
    expanded: int = 0  # nodes expanded (one deadline check each)
    raised: list[tuple[int, int]] = field(default_factory=list)  # with ``improve``: (nodes expanded, Λ) per raise
    lits: set[tuple[int, int]] = field(default_factory=set)  # the decision literals ``x{j}_{n}`` the clauses name
    depth: int = 0  # the deepest ``used{k}`` the clauses name


class TreeStopped(TimeUp):
    """The deadline fell while :func:`prefix_tree` grew its tree: :attr:`tree` is what it had (its
    :attr:`~PrefixTree.best` a real plan, its clauses incomplete: they prove nothing)."""

    def __init__(self, tree: PrefixTree, why: str) -> None:
        super().__init__(why)
        self.tree = tree


def _lit(j: int, n: int) -> str:
    return f"x{j}_{n}"


def prefix_tree(s: LabelSearch, wb: WalkBound | None, lower: int, horizon: int, budget: int,
                dominance: bool = True, deadline: Deadline = NEVER, child: bool = False,
                lp: LPBound | None = None, node_depth: int = 0, improve: bool = False,
                node_need: bool = False) -> PrefixTree:
    """The tree below the start, depth first (children by bound, best first), at most ``budget`` prefixes
    (see the module docstring).

    A prefix is named by a node literal ``t{i}`` (the empty prefix: ``true``) defined as
    ``t{i} = t{parent} ∧ x{k}_{n}``: a definition, so ``t{i}`` is the prefix itself. ``wb``
    ``None``: the knapsack bound alone; ``child``: the label search's child bound
    (:meth:`~.labels.LabelSearch.child_upper`, admissible too) as well; ``lp``: an LP of
    :mod:`.lp_bound`, solved, whose path bound and child bound close children too, re-solved with
    the path fixed at each node of at most ``node_depth`` decisions (a node LP: that node and its
    subtree then use its bounds). ``improve``: a node whose stop beats ``lower`` raises it (the
    tree's :attr:`~PrefixTree.best`) instead of going to the frontier: every closing rule holds
    for a higher ``lower`` too, so the clauses hold for the last, :attr:`~PrefixTree.lower`.
    ``node_need``: a node LP that closes its node stops before its tails (:meth:`~.lp_bound.LPBound.node`'s
    ``need``). The deadline, checked once a node, raises :class:`TreeStopped` with the tree so far.
    """
    out = PrefixTree(lower=lower)
    cl, decls = out.clauses, out.decls
    cut = [lower + 1]  # the least Λ a plan must have to stay open (``lower`` + 1, rising with ``improve``)
    fronts: dict[tuple[int, int], list[list[int]]] = {}  # (set, position) -> [energy, Λ, not dominated]
    critical, energy = s.critical, s.energy
    ctx0 = _lp_context(s, lp, 0) if lp is not None and lp.ok else None

    def expand(t: str, p: tuple[int, ...], at: tuple[int, ...], done: int, pi: float, q: int, used: int,
               lam: int, lz: float, ctx: tuple | None, pls: tuple | None, last: int, up=None) -> None:
        """The node ``t`` (prefix ``p`` through the points ``at``; set, Σ π, position, energy, Λ; the LP's
        ``Z`` less the path's penalties, the LP of the subtree, its child bound's answer for the parent
        and the area surveyed last; ``up``: the parent's child-bound items, if it built them)."""
        deadline.check()
        out.expanded += 1
        k = len(p)
        end = s.ending(q, used)
        if (done & critical) == critical and end is not None and lam + end[0] >= cut[0]:
            if not improve:
                out.frontier.append(p)  # a plan better than ``lower`` stops here: Z3's to find
                cl.append(f"(not {t})")
                return
            # the tree's own plan: ``lower`` rises to it (what was closed below the old one stays closed)
            out.lower, out.best = lam + end[0], (p, end[1], lam + end[0])
            out.raised.append((out.expanded, out.lower))
            cut[0] = out.lower + 1
        if k >= horizon:
            cl.append(f"(not {t})")
            return
        out.depth = max(out.depth, k)
        if ctx is not None and 0 < k <= node_depth:  # the node's own LP, its path fixed
            nlp = lp.node([lp.col[an] for an in zip(at, p, strict=True)], done, NODE_ROUNDS,
                          cut[0] - LP_MARGIN if node_need else -math.inf)
            out.node_lps += 1
            if nlp is not None:
                if nlp.tail is None or nlp.value + LP_MARGIN - nlp.tail[q] < cut[0]:
                    out.by_bound += 1
                    cl.append(f"(not {t})")
                    return
                ctx, pls = _lp_context(s, nlp, done), None
                lz = ctx[0]
        # stopping here is no better: it goes on (``used{k}``, in the node's one clause below, with its open children)
        items = None  # the child bound's items, built for the first child that bound is asked for (from the parent's)
        ls, kids, thr = None, [], cut[0]
        for bit, n, q2, de, dl in s.moves[q]:
            if bit & done or used + de > energy:
                continue
            out.nodes += 1
            d2, u2, l2 = done | bit, used + de, lam + dl
            b = s.upper(d2, q2, u2, l2)
            lz2 = pi2 = 0.0
            if ctx is not None and b >= thr:
                lz2 = lz - ctx[1][ctx[2][(q, n)]]
                if lz2 - ctx[3][q2] < thr:
                    b = NO
                else:
                    if ls is None:
                        ls = ctx[4](done) if pls is None else ctx[5](pls, last, done)
                    if lz2 - (ls[0] - ls[1][bit.bit_length() - 1]) < thr:
                        b = NO
            if wb is not None and b >= thr:
                pi2 = pi + wb.pi_bit[bit]
                b = min(b, wb.upper(pi2, q2, u2, l2, q))
            if child and b >= thr:
                if items is None:
                    items = s.shared(done) if up is None else s.derived(up, last, done)
                b = min(b, s.child_upper(items, bit, u2, l2))
            if b < thr or b <= NO:
                out.by_bound += 1
                continue
            label = [u2, l2, 1]
            if dominance:
                front = fronts.setdefault((d2, q2), [])
                if any(f[0] <= u2 and f[1] >= l2 for f in front):
                    out.by_dominance += 1
                    continue
                for f in front:
                    if f[0] >= u2 and f[1] <= l2:
                        f[2] = 0  # dominated by this one: not expanded any more (if it has not been)
                front[:] = [f for f in front if f[2]]
                front.append(label)
            kids.append((b, n, d2, pi2, q2, u2, l2, lz2, label, bit))
        kids.sort(key=_first, reverse=True)
        lits = []
        for b, n, d2, pi2, q2, u2, l2, lz2, label, bit in kids:
            if not label[2]:
                out.by_dominance += 1
                continue
            if b < cut[0]:
                out.by_bound += 1
                continue
            x = _lit(k, n)
            lits.append(x)
            out.lits.add((k, n))
            c = f"t{len(decls)}"
            decls.append(f"(declare-const {c} Bool)")
            cl.append(f"(= {c} (and {t} {x}))" if t != "true" else f"(= {c} {x})")
            if out.nodes >= budget:
                out.frontier.append((*p, n))
                cl.append(f"(not {c})")
            else:
                expand(c, (*p, n), (*at, q), d2, pi2, q2, u2, l2, lz2, ctx, ls, bit, items)
        cl.append(f"(=> {t} (and used{k} {_or(lits)}))" if t != "true" else f"(and used{k} {_or(lits)})")

    try:
        expand("true", (), (), 0, 0.0, START, 0, 0, 0.0 if ctx0 is None else ctx0[0], ctx0, None, 0)
    except TimeUp as exc:
        raise TreeStopped(out, str(exc)) from None
    return out


def _first(kid: tuple) -> int:
    return kid[0]


def _lp_context(s: LabelSearch, lp: LPBound, done: int) -> tuple:
    """What the tree reads of an LP (the root's, or a node's with its path fixed and the set ``done``): its
    ``Z`` with :data:`~.labels.LP_MARGIN`, the penalties by column, the columns, the tails, and its child
    bound's ``left``/``derive`` (:meth:`~.lp_bound.LPBound.left_of`)."""
    return (lp.value + LP_MARGIN, lp.pen.tolist(), lp.col, lp.tail, *lp.left_of(s, done))


def skeleton_text(horizon: int, options: int, tree: PrefixTree) -> str:
    """SMT-LIB: the decision literals with the encoding's step structure (at most one option a step, a
    step used iff it has an option, no used step after an unused one), the tree's clauses, and ``not f``
    for every frontier prefix ``f``: unsatisfiable iff the tree leaves no plan better than its ``lower``
    outside the frontier."""
    decls, A = [], []
    for j in range(horizon):
        xs = [_lit(j, n) for n in range(options)]
        decls += [f"(declare-const {v} Bool)" for v in xs] + [f"(declare-const used{j} Bool)"]
        A.append(f"(= used{j} {_or(xs)})")
        if len(xs) > 1:
            A.append(f"((_ at-most 1) {' '.join(xs)})")
        if j > 0:
            A.append(f"(=> used{j} used{j - 1})")
    A += tree.clauses
    return "\n".join(decls + tree.decls) + "\n" + "\n".join(f"(assert {a})" for a in A)
