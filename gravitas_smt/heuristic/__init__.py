"""The un-trusted planner: a fast heuristic on nominal geometry, outside the trust boundary.

:mod:`.search` is mission-agnostic (greedy construction, local search,
restarts, disabled prefixes); :mod:`.cegar` is the loop that replays each
proposal and disables the prefix that failed; :mod:`.nominal` is a mission's
nominal view, the way back to plan steps and the replay adapter. Its plans are
only proposals: the heuristic engine (:mod:`gravitas_smt.verify.heuristic_engine`)
accepts what the verified model replays, and the SMT engine starts from the
first plan the spec's arithmetic accepts, as the incumbent it must beat.
"""
