"""The planning layer's own errors (a scenario's mistakes are the scenario module's ScenarioError)."""

from __future__ import annotations

#: What an install without OMPL says (the `plan` extra), phrased as the other extras' hints are.
MISSING_OMPL = (
    "dcml plan needs OMPL, the `plan` extra, which is not installed; from a clone of dcml: pip install -e '.[plan]'"
)


class PlanError(Exception):
    """Planning cannot go ahead (OMPL missing, a planner this OMPL build lacks); exit status 1."""

    def __init__(self, message: str) -> None:
        self.message = message
        super().__init__(message)
