"""Registers the symbolic mission planners in :data:`gravitas_smt.planning.ENGINES`.

``smt``: the large-block Z3 encoding (:mod:`.mission_smt`); ``maxsat``: the
PySAT RC2 backend (:mod:`.maxsat`). Both prove optimality over all plans by
the mission bound (:func:`.bounds.mission_bound`); :func:`gravitas_smt.planning.plan`
replays their plans on the model before returning them.
"""

from __future__ import annotations

from ..planning import ENGINES
from .maxsat import plan_maxsat
from .mission_smt import plan_smt

ENGINES["smt"] = plan_smt
ENGINES["maxsat"] = plan_maxsat
