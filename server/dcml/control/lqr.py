"""The time-varying discrete LQR along a reference: the `TrackingLaw` that keeps the model near it.

Along the reference (`reference.Reference`) the model's discrete step Φ (the generated RK4 step with
its exact sensitivities, `substeps` of them composed per control step) is linearized:
A_k = ∂Φ/∂x and B_k = ∂Φ/∂u at (x_ref[k], u_ref[k]). The error e = x − x_ref then obeys
e_k+1 ≈ A_k e_k + B_k (u_k − u_ref[k]), and the backward Riccati pass

    P_N = Q_f,   K_k = (R + B_kᵀ P_k+1 B_k)⁻¹ B_kᵀ P_k+1 A_k,
    P_k = Q + K_kᵀ R K_k + (A_k − B_k K_k)ᵀ P_k+1 (A_k − B_k K_k)

(Joseph's form: P stays symmetric and positive) gives the gains that minimize
Σ e_kᵀ Q e_k + δu_kᵀ R δu_k + e_Nᵀ Q_f e_N.

Algebraic configurations are functions of the differential ones: the pass runs over the differential
configurations only (the step's derivatives with respect to an algebraic one are zero), and a weight
on an algebraic configuration c = g(x_d) enters through the projection's Jacobian G_k at the
reference, Q_k = G_kᵀ Q G_k. Their gain columns are zero. A periodic configuration's error is wrapped
by the law (`law.TrackingLaw.error`); the step's derivative through a wrap is the identity.

Default weights follow Bryson's rule, 1/span² of each configuration's and action's range: the limits
where the model gives them (a periodic configuration's period), else how far the reference goes in
that configuration (no less than a tenth of the farthest one, and 1 when the reference stands still).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from .law import TrackingLaw
from .reference import Reference


class WeightError(ValueError):
    """A weight names nothing of the model, or is not a number > 0 (≥ 0 for Q); `name` is the name."""

    def __init__(self, table: str, name: str, message: str) -> None:
        super().__init__(message)
        self.table, self.name = table, name


@dataclass(frozen=True)
class Weights:
    """Diagonal weights: Q and Q_f per configuration (n,), R per action (m,)."""

    Q: np.ndarray
    R: np.ndarray
    Q_f: np.ndarray


def spans(numeric, reference: Reference) -> tuple[np.ndarray, np.ndarray]:
    """The ranges Bryson's rule divides by: per configuration (n,) and per action (m,)."""
    bounds = numeric.config_bounds
    extent = np.ptp(reference.x_ref, axis=0)
    finite = np.isfinite(bounds).all(axis=1)
    free = extent[~finite]
    floor = 0.1 * float(free.max()) if free.size and free.max() > 0 else 1.0
    config = np.where(finite, bounds[:, 1] - bounds[:, 0], np.maximum(extent, floor))
    action_bounds = numeric.action_bounds
    a_finite = np.isfinite(action_bounds).all(axis=1)
    u_extent = np.ptp(reference.u_ref, axis=0)
    u_floor = 0.1 * float(u_extent.max()) if u_extent.size and u_extent.max() > 0 else 1.0
    action = np.where(a_finite, action_bounds[:, 1] - action_bounds[:, 0], np.maximum(u_extent, u_floor))
    return config, action


def weights(
    numeric,
    reference: Reference,
    Q: Mapping[str, float] | None = None,
    R: Mapping[str, float] | None = None,
    Q_f: Mapping[str, float] | None = None,
) -> Weights:
    """Bryson's defaults (see the module), with the weights given by name over them; Q_f defaults to Q
    (with Q's given weights). WeightError for a name the model does not have or a bad number."""
    config, action = spans(numeric, reference)
    q = 1.0 / config**2
    r = 1.0 / action**2
    q = _over(q, numeric.configurations, Q, "Q", allow_zero=True)
    r = _over(r, numeric.actions, R, "R", allow_zero=False)
    qf = _over(q, numeric.configurations, Q_f, "Q_f", allow_zero=True)
    return Weights(q, r, qf)


def _over(base: np.ndarray, names: tuple[str, ...], given: Mapping[str, float] | None, table: str, allow_zero: bool):
    out = base.copy()
    for name, value in (given or {}).items():
        if name not in names:
            raise WeightError(table, name, f"`{name}` is not one of the model's {_kind(table)}s ({', '.join(names)})")
        ok = isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)
        if not ok or value < 0 or (value == 0 and not allow_zero):
            bound = "≥ 0" if allow_zero else "> 0"
            raise WeightError(table, name, f"the weight of `{name}` must be a finite number {bound}, not {value!r}")
        out[names.index(name)] = float(value)
    return out


def _kind(table: str) -> str:
    return "action" if table == "R" else "configuration"


def linearize(numeric, reference: Reference) -> tuple[np.ndarray, np.ndarray]:
    """A (N, n, n) and B (N, n, m): the control step's derivatives at each reference step, exact
    through the RK4 stages and composed over the substeps (every step in one batched call per substep)."""
    kernel = numeric.step_kernel("step_rk4")
    h = reference.dt / reference.substeps
    X, U = reference.x_ref[:-1], reference.u_ref
    N, n, m = len(U), numeric.n, numeric.m
    A = np.broadcast_to(np.eye(n), (N, n, n)).copy()
    B = np.zeros((N, n, m))
    with np.errstate(all="ignore"):
        for _ in range(reference.substeps):
            X, dX, dU = kernel(X, U, h, sensitivities=True)
            A = dX @ A
            B = dX @ B + dU
    if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B))):
        k = int(np.flatnonzero(~(np.isfinite(A).all(axis=(1, 2)) & np.isfinite(B).all(axis=(1, 2))))[0])
        raise ValueError(f"the model's step has no finite derivative at the reference's step {k}")
    return A, B


def riccati(A: np.ndarray, B: np.ndarray, Q: np.ndarray, R: np.ndarray, Q_f: np.ndarray):
    """The backward pass (see the module) for A (N, d, d), B (N, d, m), Q (N, d, d) or (d, d), R (m, m),
    Q_f (d, d): the gains K (N, m, d) and the cost-to-go P (N + 1, d, d)."""
    N, d, m = B.shape
    Qs = np.broadcast_to(Q, (N, d, d))
    K = np.empty((N, m, d))
    P = np.empty((N + 1, d, d))
    P[N] = Q_f
    for k in range(N - 1, -1, -1):
        Ak, Bk, Pn = A[k], B[k], P[k + 1]
        PB = Pn @ Bk
        S = R + Bk.T @ PB
        K[k] = np.linalg.solve(S, PB.T @ Ak)
        closed = Ak - Bk @ K[k]
        Pk = Qs[k] + K[k].T @ R @ K[k] + closed.T @ Pn @ closed
        P[k] = 0.5 * (Pk + Pk.T)
    return K, P


def tracking_law(numeric, reference: Reference, w: Weights) -> TrackingLaw:
    """The LQR's `TrackingLaw` along `reference` with the weights `w`."""
    n, m = numeric.n, numeric.m
    algebraic = set(numeric.algebraic)
    D = [i for i in range(n) if i not in algebraic]
    A, B = linearize(numeric, reference)
    Ad, Bd = A[:, D][:, :, D], B[:, D]
    if algebraic:  # e ≈ G e_d: weights on algebraic configurations through the projection's Jacobian
        G = numeric.jac_project(reference.x_ref, np.vstack([reference.u_ref, reference.u_ref[-1:]]))[:, :, D]
        Qk = np.einsum("kia,i,kib->kab", G, w.Q, G)
        Qf = np.einsum("ia,i,ib->ab", G[-1], w.Q_f, G[-1])
        Qs = Qk[:-1]
    else:
        Qs, Qf = np.diag(w.Q), np.diag(w.Q_f)
    R = np.diag(w.R)
    with np.errstate(all="ignore"):
        Kd, _ = riccati(Ad, Bd, Qs, R, Qf)
    if not np.all(np.isfinite(Kd)):
        raise ValueError("the Riccati pass left the finite numbers: give weights closer to each other")
    gains = np.zeros((reference.steps, m, n))
    gains[:, :, D] = Kd
    bounds = numeric.config_bounds
    periods = np.where(numeric.periodic, bounds[:, 1] - bounds[:, 0], 0.0)
    limits = numeric.action_bounds
    return TrackingLaw(
        model_name=numeric.model.name,
        config_names=numeric.configurations,
        action_names=numeric.actions,
        t0=reference.t0,
        dt=reference.dt,
        x_ref=reference.x_ref.copy(),
        u_ref=reference.u_ref.copy(),
        gains=gains,
        periods=periods,
        u_low=limits[:, 0].copy(),
        u_high=limits[:, 1].copy(),
    )
