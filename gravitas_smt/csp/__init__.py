"""The CSP# front end: parse PAT models into a resolved :class:`~gravitas_smt.csp.ast.Model`.

>>> m = parse_model("var x = 0; P() = inc{x++} -> P(); #define big x > 2; #assert P() reaches big;")
>>> m.assertions[0].text, m.assertions[0].condition == parse_expr("x > 2")
('P() reaches big', True)

``load_model`` reads a model file; ``parse_model`` takes CSP# text (with a
file name for spans and a folder for includes); ``parse_expr`` /
``parse_block`` / ``parse_ltl`` read the pieces a Python caller (the GTN API)
writes as strings. The decisions about names, macros, includes and libraries
are documented in :mod:`.resolve`; the grammar in ``grammar.lark``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping
from pathlib import Path

from ..errors import InputFileError, SemanticError, UnsupportedError
from ..lang.ast import Block, Expr, Value
from ..lang.decl import VarDecl
from .ast import LTL, Model
from .parser import parse_block_raw, parse_expr_raw, parse_ltl_raw
from .resolve import Resolver, read_source
from .scope import Bound, Names, Scope

Funcs = Mapping[str, Callable[..., Value]]


def parse_model(
    text: str,
    filename: str | None = None,
    *,
    funcs: Funcs | None = None,
    base_dir: str | Path | None = None,
    allow_imports: Iterable[str] = (),
) -> Model:
    """Parse and resolve CSP# text (includes are read relative to ``base_dir``).

    ``#import "M";`` of a Python module ``M`` is refused unless ``M`` is in
    ``allow_imports`` (importing runs its code); ``PAT.Math`` is built in.

    >>> parse_model("P() = a -> P();").processes["P"].params
    ()
    >>> parse_model("#define N 3; var a[N] = [1..3];").variables[0].init
    (1, 2, 3)
    """
    if base_dir is None and filename is not None:
        base_dir = Path(filename).parent
    text = text.removeprefix(
        "\ufeff"
    )  # a byte-order mark is not part of the text (columns as editors count)
    r = Resolver(funcs, allow_imports)
    if filename is not None:
        r.stack.append(Path(filename).resolve())
    try:
        r.add_file(text, filename, Path(base_dir) if base_dir is not None else None)
        model = r.build(text)
        r.check_includes()
        return model
    except RecursionError:  # the passes use explicit stacks; this is the net under a rare nested form
        raise UnsupportedError("nesting deeper than a recursive pass of the front end can follow") from None


def model_of_items(items: Iterable, text: str, *, funcs: Funcs | None = None) -> Model:
    """The resolved model of declarations already read: the raw items :func:`parse_model` gets from
    the parser (no includes), ``text`` their source (for error contexts). For a front end that writes
    the declarations itself: :func:`gravitas_smt.gtn.pipeline.gtn_model` builds a GTN's without
    printing and re-reading them, and resolves them here, as a parsed file is.
    """
    r = Resolver(funcs)
    r.texts[None] = text
    r.items.extend(items)
    return r.build(text)


def load_model(
    path: str | Path, *, funcs: Funcs | None = None, allow_imports: Iterable[str] = ()
) -> Model:
    """The model in the file at ``path``; CSP# text goes to :func:`parse_model` instead.

    The file must be a regular file (not a folder or a device) within
    :data:`~.resolve.MAX_MODEL_BYTES`, and declare something: an empty file
    (or one of comments only) is an :class:`InputFileError`, as it is almost
    always the wrong file or a truncated one.

    >>> from pathlib import Path
    >>> m = load_model(Path(__file__).parents[2] / "examples/csp/dining.csp")
    >>> len(m.processes), m.assertions[0].text
    (3, 'College() deadlockfree')
    """
    if str(path) == "":
        raise InputFileError("''", "an empty path is not a model file")
    path = Path(path)
    try:
        path.stat()
    except FileNotFoundError:
        pass
    except OSError as exc:  # e.g. a name longer than the file system allows
        raise InputFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if not path.exists():
        text = "\n" in str(path) or any(c in str(path) for c in ";={")
        problem = "model file not found" + (" (for CSP# text, use parse_model)" if text else "")
        raise InputFileError(path if not text else "<model>", problem)
    model = parse_model(
        read_source(path), str(path), funcs=funcs, base_dir=path.parent, allow_imports=allow_imports
    )
    if not (model.processes or model.variables or model.consts or model.conditions
            or model.channels or model.macros or model.assertions):
        raise InputFileError(path, "empty model: no declarations (a CSP# model defines processes)")
    return model


def _scope(
    names: Iterable[str] | Mapping[str, object] | None,
    funcs: Funcs | None,
    variables: Iterable[VarDecl] = (),
) -> Scope | None:
    if names is None and not variables:
        return None
    consts = dict(names) if isinstance(names, Mapping) else {}
    free = frozenset(names or ()) - set(consts)
    n = Names(
        consts=consts,
        variables={v.name: v for v in variables},
        macros={},
        processes={},
        channels={},
        funcs=dict(funcs or {}),
    )

    def fail(msg, span):
        return SemanticError(msg, span)

    return Scope(n, {}, fail), Bound(free)  # type: ignore[return-value]


def parse_expr(
    text: str,
    *,
    names: Iterable[str] | Mapping[str, object] | None = None,
    funcs: Funcs | None = None,
) -> Expr:
    """An expression from text; with ``names``, every name used must be one of them.

    ``names`` may be a set of allowed names (variables, parameters) or a mapping
    of constants; without it names are not checked.

    >>> from ..lang.show import show
    >>> show(parse_expr("a[i] + 1 > 3 && !done", names={"a", "i", "done"}))
    '(((a[i] + 1) > 3) && !done)'
    """
    e = parse_expr_raw(text)
    sc = _scope(names, funcs)
    if sc is None:
        return e
    scope, bound = sc  # type: ignore[misc]
    return scope.expr(e, bound)


def parse_block(
    text: str, *, names: Iterable[str] | None = None, funcs: Funcs | None = None
) -> Block:
    """A statement list as written inside ``{ }`` (e.g. a GTN effect).

    >>> from ..lang.show import show_stmt
    >>> show_stmt(parse_block("x++; y = x * 2"))
    'x += 1; y = (x * 2);'
    """
    blk = parse_block_raw(text)
    if names is None:
        return blk
    variables = [VarDecl(n, (0,)) for n in names]
    sc = _scope({}, funcs, variables)
    scope, bound = sc  # type: ignore[misc]
    return scope.block(blk, bound)


def parse_ltl(text: str) -> LTL:
    """An LTL formula; its atoms stay events (:class:`~gravitas_smt.csp.ast.LEvent`) until resolved.

    >>> parse_ltl("[] (a -> <> b)").op
    '[]'
    """
    return parse_ltl_raw(text)


__all__ = ["load_model", "parse_model", "parse_expr", "parse_block", "parse_ltl", "Model"]
