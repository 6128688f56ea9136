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
one node at a time, breadth first, for the label ``(set, position, energy,
Λ)`` each prefix fixes exactly:

* an open node continues with one of its open children
  (``t ∧ used{k} -> x{k}_{n1} ∨ …``; with the encoding's one option a step
  this rules out every other child), and, where stopping there (the best
  ending, the critical areas surveyed) is no better than ``lower``, it
  continues (``t -> used{k}``); a node whose stop beats ``lower`` is left to
  the frontier (``not t``), as is every child past the ``budget``;
* a child is closed, left out of its parent's clause, when its bound (the
  smallest of the knapsack bound, the walk bound, admissible for any
  penalties, and optionally the label search's child bound) is at most
  ``lower``, or when another prefix of the same level dominates it (same
  surveyed set and position, no more energy, no less Λ: every continuation
  of it is open to the other with the same gains; the first of equals kept:
  the label search's rule).

The search for a better plan below a frontier prefix is Z3's, on the whole
encoding, under the prefix as assumptions (:func:`~.smt.plan_smt`'s ``split``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from ..deadline import NEVER, Deadline
from ..mission.tables import START
from .smt import _or  # the encoding's own SMT-LIB term helper (smt imports this module only when it runs)
from .walk_bound import NO, WalkBound

if TYPE_CHECKING:
    from .labels import LabelSearch


@dataclass
class PrefixTree:
    """The clauses of one tree and what it left open (prefixes as option indices, one per step)."""

    clauses: list[str] = field(default_factory=list)
    decls: list[str] = field(default_factory=list)  # the node literals' declarations
    frontier: list[tuple[int, ...]] = field(default_factory=list)
    nodes: int = 0  # prefixes looked at
    by_bound: int = 0  # closed by the bound
    by_dominance: int = 0  # closed by dominance


def _lit(j: int, n: int) -> str:
    return f"x{j}_{n}"


def prefix_tree(s: LabelSearch, wb: WalkBound | None, lower: int, horizon: int, budget: int,
                dominance: bool = True, deadline: Deadline = NEVER, child: bool = False) -> PrefixTree:
    """The tree below the start, breadth first, at most ``budget`` prefixes (see the module docstring).

    A prefix is named by a node literal ``t{i}`` (the empty prefix: ``true``) defined as
    ``t{i} = t{parent} ∧ x{k}_{n}``: a definition, so ``t{i}`` is the prefix itself. ``wb``
    ``None``: the knapsack bound alone; ``child``: the label search's child bound
    (:meth:`~.labels.LabelSearch.child_upper`, admissible too) as well.
    """
    out = PrefixTree()
    cl, decls = out.clauses, out.decls
    level = [("true", (), 0, 0.0, START, 0, 0)]  # (node literal, prefix, set, Σ π, position, energy, Λ)
    while level:
        nxt = []
        fronts: dict[tuple[int, int], list[tuple[int, int]]] = {}
        for t, p, done, pi, q, used, lam in level:
            deadline.check()
            k = len(p)
            end = s.ending(q, used)
            if (done & s.critical) == s.critical and end is not None and lam + end[0] > lower:
                out.frontier.append(p)  # a plan better than ``lower`` stops here: Z3's to find
                cl.append(f"(not {t})")
                continue
            if k >= horizon:
                cl.append(f"(not {t})")
                continue
            cl.append(f"(=> {t} used{k})")  # stopping here is no better: it goes on
            kids = []
            items = s.shared(done) if child else None
            for bit, n, q2, de, dl in s.moves[q]:
                if bit & done or used + de > s.energy:
                    continue
                x = _lit(k, n)
                out.nodes += 1
                d2, u2, l2 = done | bit, used + de, lam + dl
                b = s.upper(d2, q2, u2, l2)
                pi2 = 0.0
                if wb is not None and b > lower:
                    pi2 = pi + wb.pi_bit[bit]
                    b = min(b, wb.upper(pi2, q2, u2, l2, q))
                if items is not None and b > lower:
                    b = min(b, s.child_upper(items, bit, u2, l2))
                if b <= lower or b <= NO:
                    out.by_bound += 1
                    continue
                if dominance:
                    front = fronts.setdefault((d2, q2), [])
                    if any(e <= u2 and g >= l2 for e, g in front):
                        out.by_dominance += 1
                        continue
                    front.append((u2, l2))
                kids.append(x)
                c = f"t{out.nodes}"
                decls.append(f"(declare-const {c} Bool)")
                cl.append(f"(= {c} (and {t} {x}))" if t != "true" else f"(= {c} {x})")
                if out.nodes >= budget:
                    out.frontier.append((*p, n))
                    cl.append(f"(not {c})")
                else:
                    nxt.append((c, (*p, n), d2, pi2, q2, u2, l2))
            cl.append(f"(=> (and {t} used{k}) {_or(kids)})" if t != "true" else f"(=> used{k} {_or(kids)})")
        level = nxt
    return out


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
