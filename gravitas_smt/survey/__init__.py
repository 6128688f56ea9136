"""The survey family's own encodings: decision tables, dominance, and the Z3 and MaxSAT planners on them.

A survey mission (``gravitas-survey/1``, :mod:`gravitas_smt.mission`) is
planned here as a sequence of survey decisions over the mission's integer
tables rather than over the events of its model; the generic encodings of
:mod:`gravitas_smt.encode` know nothing of missions. This stage comes after
``mission/``; :mod:`gravitas_smt.planning` registers its
planners as the ``smt``, ``maxsat`` and ``labels`` engines (:mod:`.labels`: label
setting with the bounds of :mod:`.walk_bound`), and replays every plan they
report on the mission model. :mod:`.task_level` gives the same analysis to the
generic task-level path instead (the mission's GTN through
:func:`gravitas_smt.gtn_plan.plan_gtn`: engine ``gtn-smt``).
"""
