"""An objective with no optimum: a reachable cycle that gains, from which a goal state stays reachable.

``reaches goal with max(x)`` has no maximum when some run reaches a state ``a``, goes on to a
state ``b`` that equals ``a`` in every cell (location, every variable, hvars included) but
``x``, with ``x`` larger (a *pump*: the part ``a → b`` is a cycle of the state graph with ``x``
left out, gaining ``δ = b[x] - a[x] > 0``), and a goal state is reachable from ``b``. Why the
runs ``prefix · cycleⁿ · suffix`` then reach goal states with ``x`` growing by ``δ`` each round,
for every ``n``: ``x`` is a proven resource of the query (:mod:`gravitas_smt.ts.resources`,
polarity +1 for ``max``, -1 for ``min``), so every guard and the goal are monotone in it, it is
written only as ``x ± e`` with ``e`` free of resources and read nowhere else; a state that
differs from another only by a larger ``x`` therefore enables every edge the other enables, the
rest of its values evolve identically and ``x`` moves by the same amounts. By induction the
cycle, taken again from ``b``, ends in ``b`` with ``x + δ``, and the suffix from ``b + nδ`` ends
in the goal state of ``b``'s suffix shifted by ``nδ``, which is a goal state (monotone goal).
A range fault is impossible on the shifted runs: ``x`` has no declared bound on its better side
(checked; with one, the cycle would end in a fault and no pump is claimed), its worse bound is
met no sooner when ``x`` is larger, and every other cell is the one of a run the search took.
``min(x)`` is the mirror image. The objective must be ``x`` itself (``max(min(x, 9))`` is bounded).

Detection (:class:`PumpWatch`), sound and cheap, two ways. (1) After 64, 128, 256, ... expansions the
search walks the parent chain of the state it is about to expand and of the best goal state so far
(at most :data:`WALK` states, or a :data:`WINDOW_SHARE`-th of the expansions so far where that is more,
so that a longer cycle is met later rather than never), and looks for two states on it that differ
only in ``x``, the later one better; it takes the pair that closes first from the root (the shortest
prefix and cycle). The walks cost O(window) each and O(log states) of them run, O(states /
:data:`WINDOW_SHARE`) in all, so a bounded model pays nothing measurable (decision records
docs/decisions/2026-12-18-unbounded-lambda.md, -9.md); a search stopped by a limit looks once more.
(2) With dominance, the very pairs a pump is made of meet when the later state is kept: it dominates
the earlier one, whose vector differs from it in ``x`` alone, and retires it (:class:`.dominance.Antichains`
lists such pairs as ``twins``). Before the next expansion each pair is looked at: when the retired
state is an ancestor of the other (its parent chain, followed by ids, which fall along it, reaches it;
:data:`HOPS` parent steps to start with, :data:`HOP_CREDIT` more per expansion) and the two are equal
in every other cell, that is the pump, found as its cycle closes, however long the cycle, and before
a later, better state can retire its end. A pump whose start was retired for another state (better
elsewhere too) before its cycle closed is met the same way: every retired state is remembered by its
place and vector without ``x`` (``Antichains.lost``), and a state kept later that is better in ``x``
alone is paired with it. Then the suffix: the goal at ``b``, else a breadth-first search from
``b`` that takes states equal but for ``x`` as one (:data:`SUFFIX_STATES` at most, within the
search's time), its first goal state the end. Where a guard or the goal reads ``x`` and that search
ends without a goal state, it is made again from ``b`` with ``x`` 1, 2, 4, ... rounds' gains better
(:data:`ROUNDS`), then bisected back to the fewest rounds that reach a goal: the state that many more
rounds reach, where a guard monotone in ``x`` may be open; the prefix then goes round that many times
(a way out that gains ``x`` round a second cycle of its own is found so too: more rounds of this one
give that ``x``). The lasso ``prefix · cycle · cycle · suffix`` is replayed on the system and must give
the claimed value plus ``δ`` before anything is reported; one longer than :data:`WRITTEN` events keeps
its rounds as a count (``Pump.rounds``, no witness written out) and is replayed in two parts: the prefix
and the cycle twice from the initial state, then the cycle and the suffix from ``b`` shifted by the
rounds' gains.

A *dead* pump (the suffix search ends without a goal state) is not claimed; where ``x`` is *blind* (no guard
and not the goal read it, no declared range: :class:`Slot`) the states that search met, ``x`` left out, are
pruned from the rest of the search, so that it can end (``optimal``/``infeasible`` instead of a limit). Why
that is sound: from a state that differs from one of them only in ``x``, the same edges are enabled (no guard
reads ``x``), every other cell evolves identically and no step can fault differently (``x`` has no range and
only its own updates read it), so the states reachable from it are those the search met, shifted in ``x``,
none a goal state (the goal does not read ``x``) and none faulting (a fault stops the suffix search, and
then nothing is pruned).
Why a state-space infinite for another reason (an unbounded counter) is not called unbounded:
no two states on a path then differ in ``x`` alone. Why incomplete: a pump whose cycle is longer
than the walk's window without dominance (or whose end is dropped for a better state), a goal that needs
more rounds first than :data:`ROUNDS`, a suffix that needs more states than :data:`SUFFIX_STATES` (all the
shifted searches share them), or an ``x`` the resource analysis refuses: the search then goes on as before,
to its limit.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass
from dataclasses import replace as dc_replace

from ..errors import InternalError, ModelError
from ..lang.ast import Expr, Name
from ..lang.subst import names
from ..ts.replay import replay
from ..ts.system import System, TransitionSystem

#: the first check after this many expansions, the next after twice as many, and so on
FIRST_CHECK = 64
#: at least this many states of a parent chain are looked at per check
WALK = 4096
#: and at most this share of the expansions so far (the window grows with the search: 1/16 of it)
WINDOW_SHARE = 16
#: parent steps the look at retired pairs may take: this many to start with, and this many more per expansion
HOPS, HOP_CREDIT = 1 << 16, 16
#: at most this many states (equal but for the objective taken as one) in the search for a suffix
SUFFIX_STATES = 200_000
#: a dead pump whose guards or goal read the objective is searched again from up to this many more rounds of its
#: cycle (:meth:`PumpWatch._claim`: doubling, then bisection back to the fewest that reach a goal state)
ROUNDS = 1 << 62
#: a lasso of at most this many events is written out (its rounds in the prefix) and replayed whole; a longer one
#: keeps its further rounds as a count (:attr:`Pump.rounds`) and is replayed in two parts (:meth:`PumpWatch._proven`)
WRITTEN = 1 << 20
#: at most this many cycle events are named in a reason (the JSON has them all)
SHOWN = 8


def _shifted(state, k: int, by: int):
    """``state`` with the value of cell ``k`` raised by ``by`` (the state that many gains of a pump's cycle reach)."""
    loc, vals = state
    return (loc, (*vals[:k], vals[k] + by, *vals[k + 1:]))

@dataclass(frozen=True)
class Pump:
    """A proven unbounded objective: ``prefix · cycle^(rounds + 1) · suffix`` is a goal run of value ``value``;
    each further round of ``cycle`` (taken after ``prefix``) adds ``gain`` to the objective ``variable``.
    ``rounds`` is 0 where the run is short enough to be written out (:data:`WRITTEN`: the rounds are then in the
    prefix), else the count of rounds the goal needs first, not written out."""

    variable: str
    gain: int
    prefix: tuple[str, ...]
    cycle: tuple[str, ...]
    suffix: tuple[str, ...]
    value: int
    rounds: int = 0

    @property
    def witness(self) -> tuple[str, ...] | None:
        """The goal run, events; None where it is not written out (``rounds``)."""
        return None if self.rounds else (*self.prefix, *self.cycle, *self.suffix)

    def as_dict(self) -> dict:
        out = {"variable": self.variable, "gain_per_round": self.gain, "prefix": list(self.prefix),
               "cycle": list(self.cycle), "suffix": list(self.suffix)}
        if self.rounds:
            out["rounds"] = self.rounds
        return out

    def reason(self) -> str:
        """The answer in words, for a CSP# check.

        >>> Pump("x", 3, (), ("inc",), (), 3).reason().split(", and")[0]
        'x is unbounded: the cycle <inc> gains +3 each time round from the initial state'
        """
        where = "the initial state" if not self.prefix else f"the state after {_events(self.prefix)}"
        if self.rounds:
            n = len(self.prefix) + (self.rounds + 1) * len(self.cycle) + len(self.suffix)
            return (f"{self.variable} is unbounded: the cycle {_events(self.cycle)} gains {self.gain:+d} each time "
                    f"round from {where}, and after {self.rounds + 1:,} rounds the end {_events(self.suffix)} is "
                    f"reachable, worth {self.value}, and stays so; that run ({n:,} events) is not written out")
        return (f"{self.variable} is unbounded: the cycle {_events(self.cycle)} gains {self.gain:+d} each time "
                f"round from {where}, and a goal state stays reachable; the trace goes round once")


def _events(events: tuple[str, ...]) -> str:
    """``<a -> b>``, the middle of a long one left out.

    >>> _events(tuple("abcdefghij"))
    '<a -> b -> c -> d -> ... (2 more) -> i -> j>'
    """
    if len(events) > SHOWN:
        head, tail = events[:SHOWN // 2 + 2], events[-2:]
        return "<" + " -> ".join((*head, f"... ({len(events) - len(head) - 2} more)", *tail)) + ">"
    return "<" + " -> ".join(events) + ">"


@dataclass(frozen=True)
class Slot:
    """The objective a pump may prove unbounded: its name, cell and polarity; ``blind`` when nothing but its own
    updates reads it and it has no declared range, so that a dead pump's states may be pruned (module docstring)."""

    name: str
    offset: int
    polarity: int
    blind: bool = False


def pump_slot(system: System, analysis, objective: Expr | None, sense: str, goal: Expr | None = None) -> Slot | None:
    """The objective as a :class:`Slot` when a pump of it would prove it unbounded, else None.

    The objective is a variable the resource analysis proves a resource of polarity +1 (``max``) or -1
    (``min``), with no declared bound on its better side. It is ``blind`` when, besides, no guard and not the
    ``goal`` read it and it has no declared bound at all.
    """
    if not isinstance(system, TransitionSystem) or analysis is None or type(objective) is not Name:
        return None
    want = 1 if sense == "max" else -1
    for r in analysis.resources:
        if r.name == objective.name and r.polarity == want:
            decl = system.layout[r.name].decl
            if (decl.hi if want == 1 else decl.lo) is not None:
                return None
            blind = (decl.lo is None and decl.hi is None and goal is not None and r.name not in names(goal)
                     and not any(r.name in names(e.guard) for e in system.edges))
            return Slot(r.name, r.offset, want, blind)
    return None


class PumpWatch:
    """Looks for a pump on the search's parent chains (module docstring); ``found`` once one is proven."""

    def __init__(self, system: System, slot: Slot, goal, objective, succ) -> None:
        self.system, self.goal, self.objective, self.succ = system, goal, objective, succ
        self.name, self.offset, self.polarity, self.blind = slot.name, slot.offset, slot.polarity, slot.blind
        #: with a blind objective, the states (objective left out) of dead pumps' exhausted suffix searches: no
        #: goal state is reachable from any of them, whatever the objective's value
        self.pruned: set = set()
        self.next = FIRST_CHECK
        #: the states of a parent chain a walk looks at (grows with the search, :data:`WINDOW_SHARE`)
        self.window = WALK
        #: parent steps taken by :meth:`retired` so far, and the pairs it looked at
        self.hops = 0
        self.twin_checks = 0
        self.found: Pump | None = None
        #: pumps (their start, ``x`` left out) from which no goal state was found: not searched again
        self.dead: set = set()
        self.checks = 0
        #: of the last suffix search: whether it ended for want of states (not at a limit), and the states it met
        self.exhausted, self.spent = False, 0

    def due(self, n: int) -> bool:
        """Whether a check is due after ``n`` expansions (then the next is at twice as many)."""
        if n < self.next:
            return False
        self.next = 2 * n
        self.window = max(WALK, n // WINDOW_SHARE)
        return True

    def twin(self, analysis) -> int | None:
        """The objective's place in the resource vectors of ``analysis`` (dominance's), or None."""
        offsets = [r.offset for r in analysis.resources]
        return offsets.index(self.offset) if self.offset in offsets else None

    def _key(self, state) -> tuple:
        loc, vals = state
        k = self.offset
        return loc, vals[:k], vals[k + 1:]

    def look(self, store, ids, deadline: float | None, suffix_states: int = SUFFIX_STATES) -> Pump | None:
        """A pump on the parent chain of one of ``ids`` (None ids skipped), its suffix found within
        ``deadline`` (a :func:`time.perf_counter` instant or None) and ``suffix_states``; replayed."""
        self.checks += 1
        for i in dict.fromkeys(j for j in ids if j is not None):
            pair = self._pair(store, i)
            if pair is not None and self._claim(store, *pair, deadline, suffix_states) is not None:
                return self.found
        return None

    def retired(self, store, pairs: list, deadline: float | None, expanded: int) -> Pump | None:
        """A pump among ``pairs`` (retired id, id of the state that retired it: dominance's ``twins``, their
        vectors equal but in the objective), where the retired state is an ancestor of the other; ``pairs`` is
        emptied. Parent steps are spent from a credit of :data:`HOPS` plus :data:`HOP_CREDIT` per expansion."""
        parent, get, k, p = store.parent, store.any_state, self.offset, self.polarity
        left = HOPS + HOP_CREDIT * expanded - self.hops
        found = None
        for a, b in pairs:
            if left <= 0:
                break
            self.twin_checks += 1
            j, steps = parent[b], 0
            while j > a and steps < left:  # ids fall along a parent chain: one below a is past it
                j = parent[j]
                steps += 1
            left -= steps
            self.hops += steps
            if j != a:
                continue
            sa, sb = get(a), get(b)
            if self._key(sa) == self._key(sb) and p * sb[1][k] > p * sa[1][k]:
                found = self._claim(store, a, b, sb, deadline, SUFFIX_STATES)
                if found is not None:
                    break
        pairs.clear()
        return found

    def _claim(self, store, a: int, b: int, sb, deadline: float | None, suffix_states: int) -> Pump | None:
        """The pump ``a → b`` (``sb`` the state of ``b``) once a suffix from ``b`` is found; None for a dead one.

        Where a guard or the goal reads the objective and the search from ``b`` ends without a goal state, it is
        searched again from ``b`` with the objective ``rounds`` gains better (1, 2, 4, ... rounds, at most
        :data:`ROUNDS`, then bisection back to the fewest that reach a goal state; the states of all these searches
        within ``suffix_states``): the state that many more rounds of the cycle reach, where a guard monotone in the
        objective may be open that was closed at ``b``. A goal found from fewer rounds is found from more (the
        shifted state simulates the other), so the bisection's answer reaches one, and every round it skips is
        one the lasso need not go. A way to the end that gains the objective round a second cycle of its own is
        found the same way: those gains made by more rounds of this cycle instead."""
        key = self._key(sb)
        if key in self.dead:
            return None
        k = self.offset
        suffix = self._suffix(sb, deadline, suffix_states)
        rounds, left = 0, suffix_states - self.spent
        if suffix is None and self.exhausted and not self.blind:
            gain = sb[1][k] - store.any_state(a)[1][k]

            def suffix_after(r: int):
                nonlocal left
                got = self._suffix(_shifted(sb, k, r * gain), deadline, left)
                left -= self.spent
                return got

            low, rounds = 0, 1  # no goal from ``low`` rounds (b itself: 0)
            while rounds <= ROUNDS and left > 0:
                suffix = suffix_after(rounds)
                if suffix is not None or not self.exhausted:
                    break
                low, rounds = rounds, 2 * rounds
            while suffix is not None and rounds - low > 1 and left > 0:  # the fewest rounds, by bisection
                mid = (low + rounds) // 2
                got = suffix_after(mid)
                if got is None:
                    low = mid
                else:
                    rounds, suffix = mid, got
        if suffix is None:
            self.dead.add(key)
            return None
        self.found = self._proven(store, a, b, *suffix, rounds)
        return self.found

    def _pair(self, store, i: int):
        """The pair ``(a, b, state of b)`` on ``i``'s parent chain that closes first from the top, or None."""
        chain = []
        parent, get = store.parent, store.any_state
        j = i
        while j >= 0 and len(chain) < self.window:
            chain.append(j)
            j = parent[j]
        low: dict = {}  # key -> (polarity * x, id): the lowest met so far, top down
        k, p = self.offset, self.polarity
        for j in reversed(chain):
            s = get(j)
            key, x = self._key(s), p * s[1][k]
            seen = low.get(key)
            if seen is not None and x > seen[0]:
                return seen[1], j, s
            if seen is None or x < seen[0]:
                low[key] = (x, j)
        return None

    def _suffix(self, start, deadline: float | None, limit: int) -> tuple[tuple[str, ...], tuple] | None:
        """The events from ``start`` to a goal state and that state, by a search blind to ``x``; None: none found."""
        self.exhausted, self.spent = False, 1
        if self.goal(start[1]):
            return (), start
        key = self._key
        seen = {key(start): None}
        todo = deque([(start, ())])
        while todo:
            self.spent = len(seen)
            if len(seen) > limit or (deadline is not None and time.perf_counter() > deadline):
                return None
            s, path = todo.popleft()
            try:
                nxt = self.succ(s)
            except ModelError:  # a fault on the way: no claim (the search meets it, or its limit)
                return None
            for label, t in nxt:
                kt = key(t)
                if kt in seen:
                    continue
                seen[kt] = None
                labels = (*path, *(label if isinstance(label, tuple) else (label,)))
                if self.goal(t[1]):
                    return labels, t
                todo.append((t, labels))
        self.exhausted, self.spent = True, len(seen)
        if self.blind:  # exhausted: every state from here, with any value of the objective, reaches no goal
            self.pruned.update(seen)
        return None

    def dead_end(self, state) -> bool:
        """Whether ``state`` is one of a dead pump's (:attr:`pruned`): no goal state is reachable from it."""
        return self._key(state) in self.pruned

    def _proven(self, store, a: int, b: int, suffix: tuple[str, ...], end, rounds: int = 0) -> Pump:
        """The pump ``a → b`` with its suffix (from ``b`` after ``rounds`` more rounds of the cycle), after the
        lasso with the cycle twice has replayed; the prefix goes round ``rounds`` times.

        A lasso longer than :data:`WRITTEN` events keeps ``rounds`` as a count, and is replayed in two parts: the
        prefix and the cycle twice from the initial state (ending equal to ``b`` but for a further ``gain``), and
        the cycle and the suffix from ``b`` shifted by ``rounds`` gains (the state those rounds reach, by the
        module's argument), ending in a goal state worth the claimed value plus ``gain``."""
        prefix, upto = store.trace(a), store.trace(b)
        cycle = upto[len(prefix):]
        sa, sb = store.any_state(a), store.any_state(b)
        k = self.offset
        gain = sb[1][k] - sa[1][k]
        value = int(self.objective(end[1]))
        if rounds and len(upto) + (rounds + 1) * len(cycle) + len(suffix) > WRITTEN:
            base = replay(self.system, (*upto, *cycle))
            vals = sb[1]
            start = _shifted(sb, k, rounds * gain)
            more = replay(dc_replace(self.system, initial_location=start[0], initial_values=start[1]),
                          (*cycle, *suffix))
            if not base.ok or not any(self._key(s) == self._key(sb) and s[1][k] == vals[k] + gain
                                      for s in base.states):
                raise InternalError(f"the cycle {cycle} that gains {gain} in {self.name} does not replay twice: "
                                    f"{base.reason}")
            if not more.ok or not any(self.goal(s[1]) and self.objective(s[1]) == value + gain for s in more.states):
                raise InternalError(f"the cycle {cycle} and the suffix after {rounds} rounds do not replay with "
                                    f"{value + gain}: {more.reason}")
            return Pump(self.name, int(gain), prefix, cycle, suffix, value, rounds)
        prefix, upto = (*prefix, *cycle * rounds), (*upto, *cycle * rounds)
        twice = replay(self.system, (*upto, *cycle, *suffix))
        if not twice.ok or not any(self.goal(s[1]) and self.objective(s[1]) == value + gain for s in twice.states):
            raise InternalError(f"the cycle {cycle} that gains {gain} in {self.name} does not replay twice with "
                                f"{value + gain}: {twice.reason}")
        return Pump(self.name, int(gain), prefix, cycle, suffix, value)
