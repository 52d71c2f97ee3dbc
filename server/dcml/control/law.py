"""`TrackingLaw`: a time-varying linear feedback along a reference trajectory, as plain arrays.

The reference is sampled every `dt` from `t0`: states x_ref[k] at t0 + k·dt (k = 0…N), actions
u_ref[k] held over [t_k, t_k+1). The law at step k, for a state x:

    e = x − x_ref[k]   (a periodic configuration's error wrapped into [−period/2, period/2))
    u = clip(u_ref[k] − K[k] · e, u_low, u_high)

Past the reference's end (k ≥ N) the last step's gain and action hold with the final reference
state, x_ref[N]. Gains cover every configuration; an algebraic configuration's column is zero.
This module is the contract between who makes a law (an LQR) and who runs it (a closed-loop
simulation, a Monte Carlo of many runs, the exported controller): it computes nothing else."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class TrackingLaw:
    model_name: str
    config_names: tuple[str, ...]
    action_names: tuple[str, ...]
    t0: float
    dt: float
    x_ref: np.ndarray  # (N + 1, n)
    u_ref: np.ndarray  # (N, m)
    gains: np.ndarray  # (N, m, n)
    periods: np.ndarray  # (n,): a periodic configuration's period, 0 for the others
    u_low: np.ndarray  # (m,): the actions' lower limits (-inf: none)
    u_high: np.ndarray  # (m,)

    def __post_init__(self) -> None:
        N, n, m = len(self.u_ref), len(self.config_names), len(self.action_names)
        shapes = {
            "x_ref": (N + 1, n),
            "u_ref": (N, m),
            "gains": (N, m, n),
            "periods": (n,),
            "u_low": (m,),
            "u_high": (m,),
        }
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ValueError(f"TrackingLaw.{name} must have shape {shape}, not {np.shape(getattr(self, name))}")
        if N < 1 or not self.dt > 0:
            raise ValueError("a TrackingLaw needs at least one step and dt > 0")

    @property
    def steps(self) -> int:
        """N: the reference's steps."""
        return len(self.u_ref)

    @property
    def times(self) -> np.ndarray:
        """(N + 1,): the reference's sample times."""
        return self.t0 + self.dt * np.arange(self.steps + 1)

    def reference_state(self, k: int) -> np.ndarray:
        return self.x_ref[min(max(k, 0), self.steps)]

    def error(self, k: int, X: np.ndarray) -> np.ndarray:
        """(..., n): the states' errors from the reference at step k, periodic ones wrapped."""
        e = np.asarray(X, dtype=float) - self.reference_state(k)
        wrap = self._periodic_columns
        if wrap.size:  # only the periodic columns (a mod over every column was most of a Monte Carlo step)
            period = self.periods[wrap]
            e[..., wrap] = np.mod(e[..., wrap] + period / 2, period) - period / 2
        return e

    @property
    def _periodic_columns(self) -> np.ndarray:
        return np.flatnonzero(self.periods > 0)

    def actions(self, k: int, X: np.ndarray) -> np.ndarray:
        """(..., m): the law's actions at step k for states X (..., n), within the actions' limits."""
        j = min(max(k, 0), self.steps - 1)
        u = self.u_ref[j] - np.einsum("mn,...n->...m", self.gains[j], self.error(k, X))
        return np.clip(u, self.u_low, self.u_high)
