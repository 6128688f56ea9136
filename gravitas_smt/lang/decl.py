"""Variable declarations and the flat layout of a state's values.

A state's data part is one flat tuple of values; every declared variable owns a
contiguous slice of it (row-major for arrays). :class:`Layout` maps names to
slices; it is shared by the interpreter, the explicit engine and the Z3
encoder, so a value's slot means the same thing to all of them.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import prod

from ..errors import Span
from .ast import Value


@dataclass(frozen=True, slots=True)
class VarDecl:
    """A global variable: ``var name[shape]:{lo..hi} = init;``.

    ``init`` is flattened row-major and has ``prod(shape)`` entries (one for a
    scalar). ``hidden`` marks a PAT ``hvar``: stored, but not part of a state's
    identity. ``is_bool`` marks a boolean variable (values ``True``/``False``).
    """

    name: str
    init: tuple[Value, ...]
    shape: tuple[int, ...] = ()
    lo: int | None = None
    hi: int | None = None
    is_bool: bool = False
    hidden: bool = False
    span: Span | None = None

    def __post_init__(self) -> None:
        if len(self.init) != self.size:
            raise ValueError(f"{self.name}: {len(self.init)} initial values for size {self.size}")

    @property
    def size(self) -> int:
        return prod(self.shape) if self.shape else 1

    def in_range(self, value: Value) -> bool:
        if self.is_bool or isinstance(value, bool):
            return True
        return (self.lo is None or value >= self.lo) and (self.hi is None or value <= self.hi)


@dataclass(frozen=True, slots=True)
class Slot:
    """Where a variable lives in the flat value tuple."""

    decl: VarDecl
    offset: int

    def flat(self, indices: tuple[int, ...]) -> int:
        """The flat position of ``name[indices]``; raises IndexError when out of bounds."""
        shape = self.decl.shape
        if len(indices) != len(shape):
            raise IndexError(f"{self.decl.name} has {len(shape)} dimensions, got {len(indices)} indices")
        pos = 0
        for i, n in zip(indices, shape, strict=True):
            if not 0 <= i < n:
                raise IndexError(f"index {i} out of bounds 0..{n - 1} of {self.decl.name}")
            pos = pos * n + i
        return self.offset + pos


class Layout:
    """Names to slots over a flat value tuple; built once per model.

    >>> lay = Layout([VarDecl("x", (0,)), VarDecl("a", (1, 2, 3), shape=(3,))])
    >>> lay["a"].flat((2,)), lay.initial()
    (3, (0, 1, 2, 3))
    """

    __slots__ = ("decls", "slots", "width", "visible")

    def __init__(self, decls: list[VarDecl] | tuple[VarDecl, ...]) -> None:
        self.decls: tuple[VarDecl, ...] = tuple(decls)
        self.slots: dict[str, Slot] = {}
        offset = 0
        for d in self.decls:
            if d.name in self.slots:
                raise ValueError(f"variable {d.name} declared twice")
            self.slots[d.name] = Slot(d, offset)
            offset += d.size
        self.width = offset
        #: positions of the values that make up a state's identity (all but hvars)
        self.visible: tuple[int, ...] = tuple(
            i for s in self.slots.values() if not s.decl.hidden for i in range(s.offset, s.offset + s.decl.size)
        )

    def __contains__(self, name: str) -> bool:
        return name in self.slots

    def __getitem__(self, name: str) -> Slot:
        return self.slots[name]

    def initial(self) -> tuple[Value, ...]:
        return tuple(v for d in self.decls for v in d.init)

    def decl_at(self, position: int) -> VarDecl:
        for s in self.slots.values():
            if s.offset <= position < s.offset + s.decl.size:
                return s.decl
        raise IndexError(position)

    def describe(self, values: tuple[Value, ...]) -> dict[str, Value | list]:
        """The values as a name -> value (or nested list for arrays) mapping, for printing."""
        out: dict[str, Value | list] = {}
        for name, s in self.slots.items():
            flat = list(values[s.offset : s.offset + s.decl.size])
            out[name] = flat[0] if not s.decl.shape else _nest(flat, s.decl.shape)
        return out


def _nest(flat: list, shape: tuple[int, ...]) -> list:
    if len(shape) == 1:
        return flat
    step = len(flat) // shape[0]
    return [_nest(flat[i * step : (i + 1) * step], shape[1:]) for i in range(shape[0])]
