"""Goal Task Networks: tasks, resources and the currency Λ, the CSP# template, the direct semantics.

>>> from gravitas_smt.gtn import Task, GTN, make_gtn, to_csp
>>> "reaches goal with max(Lambda)" in to_csp(make_gtn([Task("main")], "main"))
True
"""

from .build import block, expr, make_gtn, make_task
from .currency import Conversion
from .model import GTN, Resource, Task, default_label
from .pipeline import gtn_model, gtn_system
from .resources import lower
from .semantics import Optimum, executions, optimum, reachable, resolve
from .to_csp import CspNames, Emitted, emit, sanitise, to_csp

__all__ = [
    "GTN",
    "Conversion",
    "CspNames",
    "Emitted",
    "Optimum",
    "Resource",
    "Task",
    "block",
    "default_label",
    "emit",
    "executions",
    "expr",
    "gtn_model",
    "gtn_system",
    "lower",
    "make_gtn",
    "make_task",
    "optimum",
    "reachable",
    "resolve",
    "sanitise",
    "to_csp",
]
