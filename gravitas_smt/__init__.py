"""gravitas_smt: trusted planning and goal reasoning for autonomous vehicles.

The pipeline, one stage per sub-package, imports pointing one way::

    lang (expressions, statements)  ->  csp/ gtn/ mission/  (front-ends)
        ->  ts/ (the guarded transition system, the one intermediate form)
        ->  explicit/ encode/  (engines: explicit state, Z3, PySAT)
        ->  goals/ verify/  ->  sim/  ->  cli

Every engine answers the same question about the same transition system, so
they check one another.
"""

__version__ = "0.1.0"
