"""The un-trusted planner: a fast heuristic on nominal geometry, outside the trust boundary.

:mod:`.search` is mission-agnostic (greedy construction, local search,
restarts, disabled prefixes); :mod:`.nominal` is a mission's nominal view and
the way back to plan steps. Its plans are only proposals: the CEGAR loop
(:mod:`gravitas_smt.verify.cegar`) replays them on the verified model, and the
SMT engine uses one, scored exactly, as the incumbent it must beat.
"""
