"""The paper's three safety lemmas as state invariants ``[] p`` of the generated mission model.

Each lemma is a proposition over the mission model's own state variables and
constant tables (:mod:`gravitas_smt.mission.build`, :mod:`gravitas_smt.mission.tables`),
stated in CSP# as ``#define name p; #assert main() |= [] name;``:

``dontRunIntoObstacle``: ``clear[prev][pos] == 1``
    ``prev`` is the position before the last move and ``pos`` the current
    one, so this says *the last move was clear*. The table ``clear[p][q]``
    is 1 exactly when the straight segment ``p -> q`` keeps at least
    ``obstacle_clearance`` from every obstacle (exact point-to-segment
    distance, :func:`~gravitas_smt.mission.geometry.segment_clear`); where
    ``p`` and ``q`` are positions of one area (a survey's entry and exit) it
    is 1 exactly when the whole area rectangle keeps that distance
    (:func:`~gravitas_smt.mission.geometry.area_clear`: the survey sweeps the
    rectangle). In the initial state ``prev = pos = start``, so the entry
    says the start point itself is clear. As an invariant, therefore: no
    visited position, no transit segment and no surveyed rectangle ever comes
    within the clearance of an obstacle. Enforced by the ``clearance``
    guard conjuncts of ``goto`` and ``survey``.
``energyNonNegative``: ``energy >= 0``
    Never out of battery. Enforced by the ``energy`` guard conjuncts (a move
    needs at least its consumption).
``noSurfaceNearHostile``: ``!(surfaced == 1 && near[pos] == 1)``
    ``near[p]`` is 1 exactly when some hostile is within ``hostile_radius``
    (inclusive) of position ``p``. The vehicle is never surfaced within the
    radius of a hostile. Enforced by the ``hostile`` guard of ``surface``.
    The lemma needs the reporting task (the only task that surfaces): for a
    mission without one (``report: "none"``) it is checked on the same
    mission with an optional reporting task added, and the result says so.

Each lemma names the guard whose removal must break it: the mutation tests
drop that guard (``mission_model(..., drop_guards={guard})``) and expect a
counterexample from both methods.

>>> from gravitas_smt.lang.show import show
>>> [(lem.name, show(lem.prop)) for lem in LEMMAS]  # doctest: +NORMALIZE_WHITESPACE
[('dontRunIntoObstacle', '(clear[prev][pos] == 1)'), ('energyNonNegative', '(energy >= 0)'),
 ('noSurfaceNearHostile', '!((surfaced == 1) && (near[pos] == 1))')]
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import OptionError
from ..lang.ast import Expr, Index, Name
from ..lang.build import conj, eq, ge, neg
from ..lang.show import show
from ..mission.spec import Mission


@dataclass(frozen=True, slots=True)
class Lemma:
    """A safety lemma: ``[] prop``, enforced by the model's ``guard`` conjuncts."""

    name: str
    prop: Expr
    guard: str
    summary: str
    needs_report: bool = False

    @property
    def ltl(self) -> str:
        return f"[] {self.name}"

    def csp(self, process: str = "main()") -> str:
        """The lemma as CSP# text: a ``#define`` and an LTL assertion."""
        return f"#define {self.name} {show(self.prop)};\n#assert {process} |= [] {self.name};"


def _ix(base: str, *idx: str) -> Expr:
    e: Expr = Name(base)
    for i in idx:
        e = Index(e, Name(i))
    return e


LEMMAS: tuple[Lemma, ...] = (
    Lemma(
        "dontRunIntoObstacle",
        eq(_ix("clear", "prev", "pos"), 1),
        "clearance",
        "no visited position, transit segment or surveyed area within obstacle_clearance"
        " of an obstacle",
    ),
    Lemma("energyNonNegative", ge("energy", 0), "energy", "never out of battery"),
    Lemma(
        "noSurfaceNearHostile",
        neg(conj(eq("surfaced", 1), eq(_ix("near", "pos"), 1))),
        "hostile",
        "never surfaced within hostile_radius of a hostile",
        needs_report=True,
    ),
)

BY_NAME = {lem.name: lem for lem in LEMMAS}
#: short aliases accepted on the command line
ALIASES = {
    "obstacle": "dontRunIntoObstacle",
    "energy": "energyNonNegative",
    "hostile": "noSurfaceNearHostile",
}


def lemma(name: str) -> Lemma:
    """The lemma called ``name`` (or one of its aliases ``obstacle``, ``energy``, ``hostile``).

    >>> lemma("energy").name
    'energyNonNegative'
    """
    full = ALIASES.get(name, name)
    if full not in BY_NAME:
        known = ", ".join([*BY_NAME, *ALIASES])
        raise OptionError(f"unknown lemma {name!r}; choose one of {known}")
    return BY_NAME[full]


def model_mission(mission: Mission, lem: Lemma) -> Mission:
    """The mission whose model the lemma is checked on (adds an optional report where needed)."""
    if lem.needs_report and mission.report == "none":
        return mission.replace(report="optional")
    return mission
