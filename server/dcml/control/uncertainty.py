"""What a robustness study is asked (an `[uncertainty]` table, as plain data) and its random draws.

`UncertaintyRequest` is what the scenario layer's reader builds (`dcml.scenario.uncertainty_table`),
by the model's names; `Uncertainty` is the same bound to a model (indices, nominal values, limits),
and `draw` gives the runs' parameters, starts and actuation noise as arrays.

Draws are reproducible: the seed's `numpy.random.SeedSequence` is split into one stream each for the
parameters, the starts and the noise, so adding noise (or a second loop) leaves the parameter draws
as they were, and the open and the closed loop see the same draws. A draw outside its value's
limits (a parameter's, a non-periodic configuration's) is **redrawn** until it falls inside (a
truncated distribution, not mass piled up at the limit); a periodic configuration is wrapped. The
binder refuses a spread that would rarely fall inside (`inside_share`), so redrawing ends. The noise
is drawn step by step as the runs need it (memory for one step, not for the whole horizon).

NumPy is imported inside the functions: reading a scenario stays light.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import numpy as np

#: The distributions a value may have.
KINDS = ("normal", "uniform")
#: A spread whose draws fall inside the limits less often than this is refused when bound.
MIN_INSIDE = 0.01


@dataclass(frozen=True)
class Spread:
    """One value's distribution: `normal` — the nominal value plus `values[0]` × a standard normal
    (the standard deviation; × |nominal| when `relative`); `uniform` — uniform over [values[0],
    values[1]] (absolute values; factors of the nominal when `relative`)."""

    kind: str
    values: tuple[float, ...]
    relative: bool
    key: str  # where it was written, e.g. uncertainty.params.r

    def interval(self, nominal: float) -> tuple[float, float] | None:
        """A uniform spread's interval of values about `nominal` (None for a normal one)."""
        if self.kind != "uniform":
            return None
        low, high = self.values
        if not self.relative:
            return low, high
        a, b = low * nominal, high * nominal
        return min(a, b), max(a, b)

    def std(self, nominal: float) -> float:
        return self.values[0] * (abs(nominal) if self.relative else 1.0)

    def inside_share(self, nominal: float, low: float, high: float) -> float:
        """The probability that a draw falls within [low, high] (1 without limits)."""
        if self.kind == "uniform":
            a, b = self.interval(nominal)  # type: ignore[misc]
            if b == a:
                return 1.0 if low <= a <= high else 0.0
            return max(0.0, min(b, high) - max(a, low)) / (b - a)
        s = self.std(nominal)
        if s == 0:
            return 1.0 if low <= nominal <= high else 0.0

        def cdf(x: float) -> float:
            return 0.5 * (1 + math.erf((x - nominal) / (s * math.sqrt(2)))) if math.isfinite(x) else float(x > 0)

        return cdf(high) - cdf(low)


@dataclass(frozen=True)
class UncertaintyRequest:
    """An `[uncertainty]` table, by the model's names (checked for shape, not against a model)."""

    runs: int = 100
    seed: int = 0
    delay: int = 0  # the control delay, in law steps
    params: dict[str, Spread] = field(default_factory=dict)
    initial: dict[str, Spread] = field(default_factory=dict)
    noise: dict[str, float] = field(default_factory=dict)  # action → the standard deviation added to it


@dataclass(frozen=True)
class Bound:
    """One value's spread bound to a model: its index, nominal value and limits (±inf: none)."""

    index: int
    spread: Spread
    nominal: float
    low: float
    high: float
    period: float = 0.0  # a periodic configuration's period (wrapped into [low, low + period))


@dataclass(frozen=True)
class Uncertainty:
    """An `UncertaintyRequest` bound to a model (`dcml.scenario.uncertainty_table.bind`)."""

    runs: int
    seed: int
    delay: int
    nominal_params: tuple[float, ...]  # every parameter, PARAM order
    params: tuple[Bound, ...]
    initial: tuple[Bound, ...]  # differential configurations; their nominal is the reference's start
    noise: tuple[float, ...]  # per action (0: none)

    @property
    def none(self) -> bool:
        """Whether nothing is uncertain (every run the nominal one)."""
        return not self.params and not self.initial and not any(self.noise) and self.delay == 0


@dataclass(frozen=True)
class Draws:
    params: np.ndarray  # (N, p)
    starts: np.ndarray  # (N, n): the reference's start with the drawn configurations
    noise_std: np.ndarray  # (m,)
    noise_seed: np.random.SeedSequence

    def noise(self):
        """The actuation noise, step after step: (N, m) each (drawn as it is needed, so memory stays
        one step's; every call starts the same sequence again, for the next loop)."""
        import numpy as np

        N, std = len(self.starts), self.noise_std
        rng = np.random.default_rng(self.noise_seed)
        while True:
            yield rng.standard_normal((N, len(std))) * std if std.any() else np.zeros((N, len(std)))


def draw(uncertainty: Uncertainty, start: np.ndarray) -> Draws:
    """The runs' parameters, starts (about `start`, every configuration) and actuation noise."""
    import numpy as np

    N = uncertainty.runs
    seeds = np.random.SeedSequence(uncertainty.seed).spawn(3)
    streams = [np.random.default_rng(s) for s in seeds[:2]]
    P = np.tile(np.asarray(uncertainty.nominal_params, dtype=float), (N, 1))
    for bound in uncertainty.params:
        P[:, bound.index] = _values(bound, N, streams[0])
    X = np.tile(np.asarray(start, dtype=float), (N, 1))
    for bound in uncertainty.initial:
        nominal = Bound(bound.index, bound.spread, float(start[bound.index]), bound.low, bound.high, bound.period)
        X[:, bound.index] = _values(nominal, N, streams[1])
    return Draws(P, X, np.asarray(uncertainty.noise, dtype=float), seeds[2])


#: Rounds of redrawing before giving up (never reached with MIN_INSIDE: 0.99**10000 ≈ 2e-44).
MAX_ROUNDS = 10_000


def _values(bound: Bound, N: int, rng) -> np.ndarray:
    """N draws of `bound`, each inside its limits (redrawn) or wrapped into its period."""
    import numpy as np

    spread = bound.spread

    def sample(count: int) -> np.ndarray:
        interval = spread.interval(bound.nominal)
        if interval is not None:
            return rng.uniform(interval[0], interval[1], count)
        return bound.nominal + spread.std(bound.nominal) * rng.standard_normal(count)

    values = sample(N)
    if bound.period:
        return bound.low + np.mod(values - bound.low, bound.period)
    for _ in range(MAX_ROUNDS):
        outside = np.flatnonzero(~((values >= bound.low) & (values <= bound.high)))
        if not len(outside):
            return values
        values[outside] = sample(len(outside))
    raise ValueError(f"{spread.key}: draws keep falling outside [{bound.low:g}, {bound.high:g}]")
