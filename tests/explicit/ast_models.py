"""CSP# models built from the AST directly (independent of the parser), shared by the engine tests."""

from __future__ import annotations

from gravitas_smt.csp.ast import (
    AssertKind,
    Assertion,
    EventRef,
    Indexed,
    IndexedOp,
    Model,
    Prefix,
    ProcCall,
    ProcDef,
)
from gravitas_smt.lang.ast import Binary, Const, Name, Op


def ev(name: str, *idx) -> EventRef:
    return EventRef(name, tuple(i if not isinstance(i, int | str) else (Const(i) if isinstance(i, int) else Name(i)) for i in idx))


def dining(n: int, free: bool = False) -> Model:
    """Dining philosophers with ``n`` seats; ``free`` lets the last one pick the right fork first."""
    i = Name("i")
    right = Binary(Op.MOD, Binary(Op.ADD, i, Const(1)), Const(n))

    def phil(first, second) -> Prefix:
        return Prefix(
            EventRef("get", (i, first)),
            Prefix(
                EventRef("get", (i, second)),
                Prefix(
                    EventRef("eat", (i,)),
                    Prefix(EventRef("put", (i, second)), Prefix(EventRef("put", (i, first)), ProcCall("Phil", (i,)))),
                ),
            ),
        )

    procs = {
        "Phil": ProcDef("Phil", ("i",), phil(i, right)),
        "Fork": ProcDef(
            "Fork",
            ("x",),
            _fork(),
        ),
        "College": ProcDef(
            "College",
            (),
            Indexed(
                IndexedOp.PAR,
                "x",
                Const(0),
                Const(n - 1),
                _seat(n, free),
            ),
        ),
    }
    asserts = (Assertion(ProcCall("College"), AssertKind.DEADLOCKFREE, "College() deadlockfree"),)
    return Model((), {"N": n}, {}, procs, asserts)


def _fork():
    x = Name("x")
    from gravitas_smt.csp.ast import Choice

    left_of = Binary(Op.MOD, Binary(Op.ADD, Binary(Op.SUB, x, Const(1)), Name("N")), Name("N"))
    return Choice(
        (
            Prefix(EventRef("get", (x, x)), Prefix(EventRef("put", (x, x)), ProcCall("Fork", (x,)))),
            Prefix(EventRef("get", (left_of, x)), Prefix(EventRef("put", (left_of, x)), ProcCall("Fork", (x,)))),
        )
    )


def _seat(n: int, free: bool):
    from gravitas_smt.csp.ast import Parallel

    return Parallel((ProcCall("Phil", (Name("x"),)), ProcCall("Fork", (Name("x"),))))
