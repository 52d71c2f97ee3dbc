"""The planning layer's own errors (a scenario's mistakes are the scenario module's ScenarioError)."""

from __future__ import annotations

from ..extras import missing_extra

#: What an install without OMPL says (the `plan` extra), phrased as the other extras' hints are.
MISSING_OMPL = missing_extra("dcml plan", "plan")


class PlanError(Exception):
    """Planning cannot go ahead (OMPL missing, a planner this OMPL build lacks); exit status 1."""

    def __init__(self, message: str) -> None:
        self.message = message
        super().__init__(message)
