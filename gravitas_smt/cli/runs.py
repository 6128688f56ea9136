"""A long plan for the terminal: a block of tasks repeated back to back shown once, with its count.

Every engine's text report of a GTN plan (:mod:`.gtn_plan_cmd`) prints its plan and trace through it. A
walk stopped at its step cap (:func:`gravitas_smt.gtn_plan.greedy_run` on a GTN whose task may repeat for
ever) makes a plan of a thousand ``a``; the text report prints it as ``2-1000. a × 999`` rather than
a thousand lines (the JSON report keeps every step). A block of up to :data:`BLOCK` tasks counts as a run
when it repeats at least :data:`LEAST` times in a row; left to right, the block whose run covers the most
steps wins (the shortest on ties), so the compression is deterministic, and expanding the lines gives the plan back.
"""

from __future__ import annotations

#: the longest block of tasks looked for, and the fewest rounds that make a run
BLOCK, LEAST = 4, 3


def plan_runs(plan: tuple[str, ...] | list[str]) -> list[tuple[int, tuple[str, ...], int]]:
    """``(first step, block, rounds)`` covering ``plan`` in order (steps count from 1).

    >>> plan_runs(["dive", "a", "a", "a", "a", "up"])
    [(1, ('dive',), 1), (2, ('a',), 4), (6, ('up',), 1)]
    >>> plan_runs(["x", "y"] * 3 + ["z"])
    [(1, ('x', 'y'), 3), (7, ('z',), 1)]
    """
    plan = tuple(plan)
    out: list[tuple[int, tuple[str, ...], int]] = []
    k = 0
    while k < len(plan):
        best = (plan[k:k + 1], 1)
        for size in range(1, BLOCK + 1):
            block = plan[k:k + size]
            if len(block) < size:
                break
            n = 1
            while plan[k + n * size:k + (n + 1) * size] == block:
                n += 1
            if n >= LEAST and n * size > best[1] * len(best[0]):
                best = (block, n)
        out.append((k + 1, *best))
        k += len(best[0]) * best[1]
    return out


def plan_lines(plan: tuple[str, ...] | list[str], indent: str = "  ") -> list[str]:
    """The numbered lines of ``plan``, a run as one line.

    >>> plan_lines(["a"] * 1000 + ["end"])
    ['  1-1000. a × 1000', '  1001. end']
    >>> plan_lines(["x", "y"] * 3)
    ['  1-6. (x, y) × 3']
    """
    lines = []
    for first, block, rounds in plan_runs(plan):
        if rounds == 1:
            lines.append(f"{indent}{first}. {block[0]}")
        else:
            what = block[0] if len(block) == 1 else f"({', '.join(block)})"
            lines.append(f"{indent}{first}-{first + rounds * len(block) - 1}. {what} × {rounds}")
    return lines


def runs_text(items: tuple[str, ...] | list[str], sep: str = " -> ") -> str:
    """``items`` joined by ``sep``, a run as its block and count (for a trace line).

    >>> runs_text(["tau"] + ["go_x"] * 999)
    'tau -> go_x × 999'
    >>> runs_text(["a", "b", "a", "b", "a", "b", "c"])
    '(a -> b) × 3 -> c'
    """
    parts = []
    for _, block, rounds in plan_runs(items):
        if rounds == 1:
            parts.append(block[0])
        else:
            parts.append(f"{block[0] if len(block) == 1 else '(' + sep.join(block) + ')'} × {rounds}")
    return sep.join(parts)
