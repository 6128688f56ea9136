"""Resolve parsed CSP# files into one :class:`~gravitas_smt.csp.ast.Model`.

Decisions (the engines rely on them):

* ``#include "f.csp";`` is read relative to the including file's folder;
  Windows backslashes are accepted (and a Windows absolute path that does not
  exist here is looked up by its file name next to the including file); the
  included declarations take the include's place. Each file is read once:
  a second include of the same file adds nothing, like a C include guard.
  A file that includes itself, directly or through others (``a`` includes
  ``b`` includes ``a``), is an error naming the chain: it is a mistake, and
  accepting it would hide which file's declarations come first. (The DeFi
  models of the corpus have such cycles; they are refused earlier, for
  PAT.Lib.Curve.) Spans keep the real file name of each declaration. Model
  files are regular files of at most ``MAX_MODEL_BYTES`` (8 MiB).
* A file that fails to parse and is written in another CSP dialect (FDR's
  CSPm, Hoare's CSP) is ``unsupported: FDR CSPm syntax (not CSP#)`` (or
  Hoare's); one that imports an unsupported C# library is ``unsupported:
  library NAME`` (such models pass library objects around in a syntax
  CSP# alone does not have).
* ``#define N <expr>;`` whose expression only uses literals, constants and
  enum members is a constant: its value (int or bool) goes into
  ``Model.consts``, and uses stay ``Name('N')``. Any other ``#define NAME
  <expr>;`` is a named condition: it goes into ``Model.conditions`` and every
  use (in a guard, block, assertion, LTL formula or another condition) is
  replaced by its expression. ``enum {a, b};`` members are constants 0, 1, ...
  (PAT documents ``enum`` as that sugar; each enum counts from 0).
* Macros ``#define f(i) {stmts};`` / ``#define f(i) expr;`` / ``#define f
  {stmts};`` are expanded where called (``call(f, x)`` or ``f(x)``): engines
  never see them (``Model.macros`` keeps them for reference).
* Array sizes, ranges and initial values are evaluated at load time.
  ``var a[3]:{0..5} = [0(3)];`` repeats, ``[1(2), 3..6]`` ranges (also
  decreasing), nested or flat initialisers of multi-dimensional arrays (flat:
  row-major), ``var m[2][2];`` is all zeros, ``var b = [1, 2];`` takes its size
  from the initialiser. A scalar without initialiser starts at 0, or at its
  range's lower bound when 0 is outside the range. An initial value outside
  the declared range is an error.
* ``#import "PAT.Math";`` provides :data:`~gravitas_smt.csp.libs.PAT_MATH`;
  any other ``PAT.*`` (C#) library is ``unsupported: library NAME``; another
  name is imported as a Python module only when the caller allowed it
  (``allow_imports``; see :mod:`.libs`), else ``ImportNotAllowedError``.
* An LTL atom that names a condition becomes :class:`LProp` of its
  expression, one that names a (boolean) variable or constant an ``LProp`` of
  the name; any other atom is an event (:class:`LEvent`).
* ``refines`` assertions are kept (kind ``REFINES``, with ``spec`` and
  ``refinement``); checking them is unsupported elsewhere.
* Processes that can call themselves again without a step in between
  (``P() = P();``) are rejected: such recursion cannot be finite.
"""

from __future__ import annotations

import re
import stat
import sys
from collections.abc import Callable, Collection, Mapping
from pathlib import Path, PureWindowsPath

from .. import budget
from ..errors import (
    GravitasError,
    ImportNotAllowedError,
    InputFileError,
    ParseError,
    SemanticError,
    Span,
    UnsupportedError,
    source_context,
)
from ..lang.ast import Block, Call, Const, Expr, ExprStmt, Name, Value
from ..lang.decl import Layout, VarDecl
from ..lang.interp import Env, evaluate
from ..lang.subst import free_names
from ..lang.walk import Walker, nodes
from .ast import (
    LTL,
    Assertion,
    EventRef,
    LBinary,
    LEvent,
    LProp,
    LUnary,
    Macro,
    Model,
    ProcCall,
    ProcDef,
)
from .libs import library_functions
from .parser import parse_items
from .raw import (
    RawAlphabet,
    RawArray,
    RawAssert,
    RawChannel,
    RawDefine,
    RawEnum,
    RawImport,
    RawInclude,
    RawMacro,
    RawVar,
    SourceFile,
)
from .scope import Bound, Names, Scope, head_calls

Funcs = Mapping[str, Callable[..., Value]]

#: Everything the front end rejects as ``UnsupportedError``: construct prefix -> why.
UNSUPPORTED_CONSTRUCTS = {
    "library ": "C# libraries other than PAT.Math (PAT.Lib.*, a model's own DLL); see .libs",
    "FDR CSPm syntax (not CSP#)": "FDR's machine-readable CSP is another language",
    "Hoare's CSP notation (not CSP#)": "Hoare's 1978 CSP is another language",
    "unbounded replication": "|||{..}@P is an unbounded number of processes",
    "nesting deeper than": "a nested form that a recursive pass of the front end cannot follow",
}


#: largest model (or included) file read, in bytes: 300 times the largest model of the corpus
MAX_MODEL_BYTES = 8 * 1024 * 1024

#: most cells one array may have (about 800 MB of Python list): checked before any is allocated,
#: so that ``var a[99999999999];`` is refused at once instead of exhausting the machine's memory
MAX_ARRAY_CELLS = 10**8


def read_source(path: Path) -> str:
    """A model file's text (UTF-8, a BOM allowed; other bytes replaced, never a crash).

    Only regular files of at most :data:`MAX_MODEL_BYTES` are read: a folder,
    ``/dev/null``, ``/dev/zero`` or a pipe is refused before any byte is read.
    """
    try:
        st = path.stat()
        if not stat.S_ISREG(st.st_mode):
            kind = "a folder" if stat.S_ISDIR(st.st_mode) else "not a regular file"
            raise InputFileError(path, f"{kind}; a model is a CSP# text file")
        if st.st_size > MAX_MODEL_BYTES:
            raise InputFileError(
                path, f"{st.st_size:,} bytes, over the limit of {MAX_MODEL_BYTES:,} for a model file"
            )
        data = path.read_bytes()
    except OSError as exc:
        raise InputFileError(path, f"cannot read: {exc.strerror or exc}") from None
    if data.startswith((b"\xff\xfe", b"\xfe\xff")) or b"\x00" in data[:4096]:
        # UTF-16 (or UTF-32), as Windows editors save it: every other byte is NUL, no UTF-8 text has one
        what = "UTF-16 text" if data[:2] in (b"\xff\xfe", b"\xfe\xff") else "NUL bytes (UTF-16 text or a binary file)"
        raise InputFileError(path, f"not UTF-8: it holds {what}; save it as UTF-8")
    return data.decode(
        "utf-8-sig" if data.startswith(b"\xef\xbb\xbf") else "utf-8", errors="replace"
    )


class Resolver:
    """Collects the declarations of a file and its includes, then builds the :class:`Model`."""

    def __init__(self, funcs: Funcs | None = None, allow_imports: Collection[str] = ()) -> None:
        self.allow_imports = frozenset(
            (allow_imports,) if isinstance(allow_imports, str) else allow_imports
        )
        self.texts: dict[str | None, str] = {}
        self.items: list = []
        self.stack: list[Path] = []
        self.done: set[Path] = set()
        self.funcs: dict[str, Callable] = dict(funcs or {})
        self.cycles: list[tuple[str, Span | None]] = []

    # ------------------------------------------------------------- errors
    def fail(self, message: str, span: Span | None) -> SemanticError:
        return SemanticError(message, span, self.context(span))

    def context(self, span: Span | None) -> str:
        if span is None:
            return ""
        return source_context(self.texts.get(span.file, ""), span.line, span.column)

    # ---------------------------------------------------------- files
    def add_file(self, text: str, filename: str | None, base_dir: Path | None) -> None:
        self.texts[filename] = text
        try:
            src: SourceFile = parse_items(text, filename)
        except ParseError as exc:
            raise self.explain_parse_error(exc, text, base_dir) from None
        for item in src.items:
            if isinstance(item, RawInclude):
                self.include(item, base_dir)
            else:
                self.items.append(item)

    def explain_parse_error(
        self, exc: ParseError, text: str, base_dir: Path | None
    ) -> GravitasError:
        """A syntax error in a file not in CSP#, or using an unsupported library, says so."""
        dialect = foreign_dialect(text)
        if dialect is not None:
            return UnsupportedError(dialect, exc.span, exc.context)
        for lib, span in imported_libraries(
            text, base_dir, exc.span.file if exc.span else None, set()
        ):
            try:
                library_functions(lib, allowed=self.allow_imports)
            except ImportNotAllowedError:
                continue  # not imported, so it cannot explain the syntax error
            except UnsupportedError:
                return UnsupportedError(
                    f"library {lib} (its values make this file unreadable: {exc.message})",
                    span,
                    exc.context,
                )
        return exc

    def include(self, inc: RawInclude, base_dir: Path | None) -> None:
        p = include_path(inc.path, base_dir)
        if p is None:
            folder = any(_is_dir(c) for c in _include_candidates(inc.path, base_dir))
            what = "included path is a folder, not a file" if folder else "included file not found"
            raise self.fail(f"{what}: {inc.path}", inc.span)
        real = p.resolve()
        if real in self.stack:  # a file that includes itself, directly or through others
            chain = [*self.stack[self.stack.index(real) :], real]
            # refused by check_includes once everything is read, so that a more basic
            # error elsewhere (a syntax error, an unsupported library) is reported first
            self.cycles.append((" includes ".join(q.name for q in chain), inc.span))
            return
        if real in self.done:
            return  # each file is included once, as with a C include guard
        self.stack.append(real)
        try:
            self.add_file(read_source(p), str(p), p.parent)
        finally:
            self.stack.pop()
        self.done.add(real)

    def check_includes(self) -> None:
        """Refuse the first include cycle found while reading (see the module's decisions)."""
        if self.cycles:
            chain, span = self.cycles[0]
            raise self.fail(f"include cycle: {chain}", span)

    # ---------------------------------------------------------- build
    def build(self, main_text: str) -> Model:
        consts: dict[str, Value | tuple] = {}
        raw_defines: dict[str, RawDefine] = {}
        macros: dict[str, RawMacro] = {}
        seen: dict[str, Span | None] = {}

        def declare(name: str, span: Span | None, what: str) -> None:
            if name in seen:
                where = f" (first declared at {seen[name]})" if seen[name] else ""
                raise self.fail(f"{what} {name} is declared twice{where}", span)
            seen[name] = span

        for it in self.items:
            if isinstance(it, RawImport):
                try:
                    self.funcs.update(
                        {
                            k: v
                            for k, v in library_functions(
                                it.library, it.span, self.allow_imports
                            ).items()
                            if k not in self.funcs
                        }
                    )
                except UnsupportedError as exc:
                    exc.context = self.context(it.span)
                    exc.args = (exc.render(),)
                    raise
            elif isinstance(it, RawEnum):
                for value, name in enumerate(it.names):
                    declare(name, it.span, "enum member")
                    consts[name] = value
            elif isinstance(it, RawDefine):
                declare(it.name, it.span, "name")
                raw_defines[it.name] = it
            elif isinstance(it, RawMacro):
                declare(it.name, it.span, "macro")
                macros[it.name] = it

        # constants: defines whose expressions only need constants (in any order)
        pending = dict(raw_defines)
        progress = True
        while progress:
            progress = False
            for name, d in list(pending.items()):
                if free_names(d.expr) <= set(consts) and not _has_call(d.expr, set(self.funcs)):
                    consts[name] = self.const_value(d.expr, consts, what=f"constant {name}")
                    del pending[name]
                    progress = True
        raw_conditions = {name: d.expr for name, d in pending.items()}

        variables: dict[str, VarDecl] = {}
        # PAT evaluates an initialiser over the constants and the initial values of the variables
        # declared before it (``var codesize = 100; var extcodesize = codesize;``)
        earlier: dict[str, Value | tuple] = {}
        for it in self.items:
            if isinstance(it, RawVar):
                declare(it.name, it.span, "variable")
                decl = variables[it.name] = self.var_decl(it, {**consts, **earlier} if earlier else consts)
                earlier[it.name] = _reshape(decl.init, decl.shape) if decl.shape else decl.init[0]

        channels: dict[str, int] = {}
        shapes: dict[str, tuple[int, ...]] = {}
        for it in self.items:
            if isinstance(it, RawChannel):
                declare(it.name, it.span, "channel")
                shapes[it.name] = tuple(
                    self.size(d, consts, f"size of channel {it.name}") for d in it.dims
                )
                cap = self.const_value(it.capacity, consts, what=f"capacity of channel {it.name}")
                if not isinstance(cap, int) or isinstance(cap, bool) or cap < 0:
                    raise self.fail(
                        f"channel {it.name}: capacity must be a number >= 0, got {cap}", it.span
                    )
                channels[it.name] = cap

        procdefs: list[ProcDef] = [it for it in self.items if isinstance(it, ProcDef)]
        arity: dict[str, int] = {}
        for pd in procdefs:
            if pd.name in arity:
                raise self.fail(
                    f"process {pd.name} is defined twice (first at {seen.get(pd.name)})", pd.span
                )
            if pd.name in seen:
                raise self.fail(
                    f"process {pd.name} has the name of another declaration ({seen[pd.name]})",
                    pd.span,
                )
            if len(set(pd.params)) != len(pd.params):
                raise self.fail(f"process {pd.name} repeats a parameter name", pd.span)
            seen[pd.name] = pd.span
            arity[pd.name] = len(pd.params)

        names = Names(
            consts=consts,
            variables=variables,
            macros={m.name: (m.params, m.body) for m in macros.values()},
            processes=arity,
            channels=shapes,
            funcs=self.funcs,
        )
        scope = Scope(names, raw_conditions, self.fail)
        for name in raw_conditions:
            scope.condition(name, raw_defines[name].span)

        processes = {
            pd.name: ProcDef(
                pd.name, pd.params, scope.proc(pd.body, Bound().plus(*pd.params)), pd.span
            )
            for pd in procdefs
        }
        self.check_progress(processes)

        assertions = tuple(
            self.assertion(it, scope) for it in self.items if isinstance(it, RawAssert)
        )
        alphabets = {}
        for it in self.items:
            if isinstance(it, RawAlphabet):
                if it.process not in processes:
                    raise self.fail(f"#alphabet of unknown process {it.process}", it.span)
                alphabets[it.process] = self.alphabet(it, scope, consts)

        return Model(
            variables=tuple(variables.values()),
            consts=consts,
            conditions=dict(names.conditions),
            processes=processes,
            assertions=assertions,
            channels=channels,
            macros={
                m.name: Macro(m.name, m.params, _as_block(m.body), m.span) for m in macros.values()
            },
            funcs=dict(self.funcs),
            alphabets=alphabets,
            channel_shapes=shapes,
            sources=tuple(str(k) for k in self.texts if k is not None),
            text=main_text,
        )

    # ------------------------------------------------------- constants
    def const_value(self, e: Expr, consts: Mapping, what: str) -> Value | tuple:
        try:
            return evaluate(e, Env(Layout([]), consts, self.funcs), ())
        except GravitasError as exc:
            span = exc.span or getattr(e, "span", None)
            raise self.fail(f"{what} is not a constant expression: {exc.message}", span) from None

    def size(self, e: Expr, consts: Mapping, what: str) -> int:
        v = self.const_value(e, consts, what)
        if isinstance(v, bool) or not isinstance(v, int) or v < 0:
            raise self.fail(f"{what} must be a number >= 0, got {v!r}", getattr(e, "span", None))
        if v > sys.maxsize:  # no list can be that long (Python's OverflowError otherwise)
            raise self.fail(f"{what} is {v}, larger than any array can be", getattr(e, "span", None))
        return v

    def cells(self, n: int, name: str, span) -> None:
        """Refuse an array past :data:`MAX_ARRAY_CELLS` before allocating it; count it against the state limit."""
        if n > MAX_ARRAY_CELLS:
            raise self.fail(f"array {name} would have {n:,} cells, over the limit of {MAX_ARRAY_CELLS:,}", span)
        budget.count(n, f"cells of array {name}")

    def int_value(self, e: Expr, consts: Mapping, what: str) -> int:
        v = self.const_value(e, consts, what)
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(f"{what} must be a number, got {v!r}", getattr(e, "span", None))
        return v

    # ------------------------------------------------------- variables
    def var_decl(self, it: RawVar, consts: Mapping) -> VarDecl:
        shape = tuple(self.size(d, consts, f"size of {it.name}") for d in it.dims)
        lo = (
            self.int_value(it.lo, consts, f"lower bound of {it.name}")
            if it.lo is not None
            else None
        )
        hi = (
            self.int_value(it.hi, consts, f"upper bound of {it.name}")
            if it.hi is not None
            else None
        )
        if lo is not None and hi is not None and lo > hi:
            raise self.fail(f"variable {it.name}: empty range {{{lo}..{hi}}}", it.span)
        if isinstance(it.init, RawArray):
            values = self.array_values(it.init, consts, it.name)
            if not shape:
                shape = (len(values),)
            size = _prod(shape)
            if len(values) != size:
                raise self.fail(
                    f"variable {it.name}: {len(values)} initial values for an array of size {size}",
                    it.init.span,
                )
        elif it.init is not None:
            v = self.const_value(it.init, consts, f"initial value of {it.name}")
            if isinstance(v, tuple):
                raise self.fail(f"variable {it.name}: initial value is an array", it.span)
            if shape:
                raise self.fail(
                    f"array {it.name} needs an array initialiser such as [0({_prod(shape)})]",
                    it.span,
                )
            values = [v]
        else:
            zero_ok = (lo is None or lo <= 0) and (hi is None or hi >= 0)
            default = 0 if zero_ok else (lo if lo is not None else hi)
            n = _prod(shape) if shape else 1
            self.cells(n, it.name, it.span)
            values = []
            for k in range(0, n, 1 << 20):  # in slices, so that a time limit holds
                budget.tick("initialising the variables", every=1)
                values.extend([default] * min(n - k, 1 << 20))
        is_bool = bool(values) and isinstance(values[0], bool) and all(isinstance(v, bool) for v in values)
        decl = VarDecl(it.name, tuple(values), shape, lo, hi, is_bool, it.hidden, it.span)
        for k, v in enumerate(values):
            budget.tick("initialising the variables", every=4096)
            if not decl.in_range(v):
                where = f"[{k}]" if shape else ""
                raise self.fail(
                    f"initial value {v} of {it.name}{where} is outside its range {{{lo}..{hi}}}",
                    it.span,
                )
        return decl

    def array_values(self, arr: RawArray, consts: Mapping, name: str) -> list[Value]:
        out: list[Value] = []
        todo = [iter(arr.items)]  # nested literals are walked with a stack of item iterators
        while todo:
            item = next(todo[-1], None)
            if item is None:
                todo.pop()
                continue
            kind = item[0]
            if (
                kind == "one"
                and isinstance(item[1], Call)
                and len(item[1].args) == 1
                and item[1].func in consts
            ):
                # ``[emptySock(numSubs)]``: the parser read ``c(n)`` of a constant c as a call
                item = ("repeat", Name(item[1].func, item[1].span), item[1].args[0])
                kind = "repeat"
            if kind == "one":
                v = self.const_value(item[1], consts, f"initial value of {name}")
                if isinstance(v, tuple):
                    out.extend(_flatten(v))
                else:
                    out.append(v)
                if len(out) > MAX_ARRAY_CELLS:
                    self.cells(len(out), name, getattr(item[1], "span", None))
            elif kind == "repeat":
                v = self.const_value(item[1], consts, f"initial value of {name}")
                n = self.size(item[2], consts, f"repeat count in {name}")
                self.cells(len(out) + n, name, getattr(item[2], "span", None))
                for k in range(0, n, 1 << 20):  # in slices, so that a time limit holds
                    budget.tick("initialising the variables", every=1)
                    out.extend([v] * min(n - k, 1 << 20))  # type: ignore[list-item]
            elif kind == "range":
                a = self.int_value(item[1], consts, f"range start in {name}")
                z = self.int_value(item[2], consts, f"range end in {name}")
                self.cells(len(out) + abs(z - a) + 1, name, getattr(item[1], "span", None))
                cells = range(a, z + 1) if a <= z else range(a, z - 1, -1)
                for k in range(0, len(cells), 1 << 20):  # in slices, so that a time limit holds
                    budget.tick("initialising the variables", every=1)
                    out.extend(cells[k : k + (1 << 20)])
            else:
                todo.append(iter(item[1].items))
        return out

    # ------------------------------------------------------- processes
    def check_progress(self, processes: Mapping[str, ProcDef]) -> None:
        graph = {n: [c for c in head_calls(pd.body)] for n, pd in processes.items()}
        state: dict[str, int] = {}
        for root in processes:
            if root in state:
                continue
            # depth-first search with an explicit stack of (process, its calls still to follow)
            state[root] = 1
            path = [root]
            todo = [iter(graph[root])]
            while todo:
                call = next(todo[-1], None)
                if call is None:
                    todo.pop()
                    state[path.pop()] = 2
                    continue
                if state.get(call.name) == 1:
                    cycle = [*path[path.index(call.name) :], call.name]
                    raise self.fail(
                        "recursion that cannot be finite: "
                        + " -> ".join(f"{x}()" for x in cycle)
                        + " calls itself before any event",
                        call.span,
                    )
                if state.get(call.name) is None:
                    state[call.name] = 1
                    path.append(call.name)
                    todo.append(iter(graph[call.name]))

    # ------------------------------------------------------- assertions
    def assertion(self, ra: RawAssert, scope: Scope) -> Assertion:
        a = ra.assertion
        proc = a.process
        assert isinstance(proc, ProcCall)
        proc = scope.proc_call(proc, Bound())
        cond = scope.expr(a.condition, Bound()) if a.condition is not None else None
        obj = scope.expr(a.objective, Bound()) if a.objective is not None else None
        ltl = self.ltl(a.ltl, scope) if a.ltl is not None else None
        spec = scope.proc_call(ra.refines, Bound()) if ra.refines is not None else None
        return Assertion(
            proc,
            a.kind,
            a.text,
            cond,
            obj,
            a.sense,
            ltl,
            a.span,
            spec=spec,
            refinement=ra.refinement,
        )

    def ltl(self, f: LTL, scope: Scope) -> LTL:
        return _ScopeLTL(scope, self.fail).run(f)

    def alphabet(self, it: RawAlphabet, scope: Scope, consts: Mapping) -> tuple[EventRef, ...]:
        out: list[EventRef] = []
        for item in it.items:
            if isinstance(item, EventRef):
                out.append(scope.event(item, Bound()))
                continue
            ranges, ev = item
            envs: list[dict[str, Value]] = [{}]
            for r in ranges:
                if len(r) == 3:
                    a = self.int_value(r[1], consts, "alphabet range")
                    z = self.int_value(r[2], consts, "alphabet range")
                    values = list(range(a, z + 1))
                else:
                    values = [self.int_value(v, consts, "alphabet value") for v in r[1]]
                envs = [{**e, r[0]: v} for e in envs for v in values]
            for e in envs:
                local = {**consts, **e}
                idx = tuple(
                    Const(self.const_value(i, local, "alphabet index"), ev.span) for i in ev.indices
                )
                out.append(EventRef(ev.name, idx, ev.span))  # type: ignore[arg-type]
        return tuple(out)


# ------------------------------------------------------------------ helpers


def include_path(written: str, base_dir: Path | None) -> Path | None:
    """Where ``#include "written";`` points, or None when there is no such file.

    Backslashes are folder separators. A Windows absolute path
    (``C:\\Users\\me\\m.csp``) that does not exist here is looked up by its
    file name in the including file's folder, where a copied project keeps it.
    """
    for c in _include_candidates(written, base_dir):
        try:
            if c.is_file():
                return c
        except OSError:  # e.g. a name longer than the file system allows: no such file
            continue
    return None


def _include_candidates(written: str, base_dir: Path | None) -> list[Path]:
    base = base_dir or Path.cwd()
    win = PureWindowsPath(written)
    p = Path(written.replace("\\", "/"))
    candidates = [p if p.is_absolute() else base / p]
    if win.drive or win.is_absolute():
        candidates.append(base / win.name)
    return candidates


def _is_dir(p: Path) -> bool:
    try:
        return p.is_dir()
    except OSError:
        return False


_IMPORT = re.compile(r'^\s*#\s*import\s+"([^"]+)"', re.M)
_INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def imported_libraries(text: str, base_dir: Path | None, filename: str | None, seen: set) -> list:
    """``(library, span)`` of every ``#import`` in ``text`` and in the files it includes."""
    out = []
    for m in _IMPORT.finditer(text):
        line = text.count("\n", 0, m.start()) + 1
        out.append((m.group(1), Span(filename, line, 1)))
    for m in _INCLUDE.finditer(text):
        p = include_path(m.group(1), base_dir)
        if p is None or p.resolve() in seen:
            continue
        seen.add(p.resolve())
        try:
            sub = read_source(p)
        except GravitasError:
            continue
        out.extend(imported_libraries(sub, p.parent, str(p), seen))
    return out


#: text markers of languages that are not CSP# (checked only after a syntax error)
_DIALECTS = (
    (
        "FDR CSPm syntax (not CSP#)",
        re.compile(r"^\s*(--|datatype\b|channel\s+\w+(\s*,\s*\w+)*\s*:|assert\s+\w)", re.M),
    ),
    ("Hoare's CSP notation (not CSP#)", re.compile(r"::|:=|\*\[")),
)


def foreign_dialect(text: str) -> str | None:
    """Name the language of a file that failed to parse, when it is clearly another CSP dialect."""
    for name, pattern in _DIALECTS:
        if len(pattern.findall(text)) >= 2:
            return name
    return None


def _as_block(body: Block | Expr) -> Block:
    """A macro's body as a block (an expression body is one expression statement)."""
    return (
        body if isinstance(body, Block) else Block((ExprStmt(body, getattr(body, "span", None)),))
    )


def _reshape(flat: tuple, shape: tuple[int, ...]) -> tuple:
    """A row-major flat tuple as nested tuples of ``shape`` (a constant table)."""
    if len(shape) <= 1:
        return tuple(flat)
    step = _prod(shape[1:])
    return tuple(_reshape(flat[i : i + step], shape[1:]) for i in range(0, len(flat), step))


def _prod(shape: tuple[int, ...]) -> int:
    n = 1
    for s in shape:
        n *= s
    return n


def _flatten(v) -> list:
    out: list = []
    todo = [v]
    while todo:
        x = todo.pop()
        if isinstance(x, tuple):
            todo.extend(reversed(x))
        else:
            out.append(x)
    return out


def _has_call(e: Expr, known: set[str]) -> bool:
    """True when ``e`` calls something that is not a known pure function (e.g. a macro)."""
    return any(type(x) is Call and x.func not in known for x in nodes(e))


class _ScopeLTL(Walker):
    """Scope-checks the propositions and events of an LTL formula (one method per formula node)."""

    nodes = (LUnary, LBinary, LProp, LEvent)

    def __init__(self, scope: Scope, fail) -> None:
        self.scope = scope
        self.fail = fail

    def unknown(self, f, ctx):
        raise self.fail(f"unexpected LTL node {type(f).__name__}", getattr(f, "span", None))

    def LUnary(self, f: LUnary, ctx):
        return LUnary(f.op, (yield f.arg), f.span)

    def LBinary(self, f: LBinary, ctx):
        left = yield f.left
        return LBinary(f.op, left, (yield f.right), f.span)

    def LProp(self, f: LProp, ctx) -> LTL:
        return LProp(self.scope.expr(f.expr, Bound()), f.span)

    def LEvent(self, f: LEvent, ctx) -> LTL:
        scope, ev = self.scope, f.event
        n = ev.name
        if not ev.indices and (n in scope.raw_conditions or n in scope.n.variables or n in scope.n.consts):
            return LProp(scope.expr(Name(n, ev.span), Bound()), f.span)
        return LEvent(scope.event(ev, Bound()), f.span)
