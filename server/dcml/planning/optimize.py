"""Trajectory optimization (stub)."""

from __future__ import annotations


def optimize(problem, stepper, plan, price, *, deadline, should_stop=None):
    return None, "not yet"
