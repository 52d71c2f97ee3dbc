"""From a kernel's SymPy expressions to cheap straight-line code.

SymPy's canonical forms are good for algebra and poor for evaluation: it distributes, flattens
and sorts, so `r/2·((cos φ − k·sin φ)·u_r + (cos φ + k·sin φ)·u_l)` keeps five operations on
cos φ and sin φ, and a chain-rule sum spells `a·(x − y)` as `a·x − a·y`. Here a kernel becomes a
value-numbered expression graph: each distinct operation is one node, so common subexpressions
are shared by construction (no separate CSE pass), and on the way every sum is rewritten:

- collected over its state-dependent factors, with coefficients that depend only on actions,
  parameters and constants ("invariant"): the example becomes
  `cos φ·(r/2·(u_l + u_r)) + sin φ·(r/2·k·(u_l − u_r))`, three operations on the state part
  (in the batched NumPy path the coefficients are scalars, computed once for all N states);
- factored greedily (multivariate Horner): the factor shared by most terms goes out first, so
  `a/D + b/D` is one division, and a common number is multiplied once;
- signs are normalized, so `a − b` and `b − a` are one node used with opposite signs (∂f/∂φ of a
  rotation is then recognized as another output, up to sign);
- a product multiplies numbers first, then parameters and constants, then actions, then
  state-dependent factors, so that its invariant part is one value;
- a denominator is a reciprocal shared by every use, turned back into one division where it is
  used once, unless it is known well before its numerator (see `schedule.peephole`).

A kernel is a `Program`: named definitions (the configurations' rates, their derivatives) and
outputs over them. `plan(program, ranks, keep)` runs the pipeline, one module per job:

- `graph`: value numbering (the nodes, built canonically);
- `rewrite`: SymPy expressions → nodes, with the rewrites above;
- `schedule`: where a division goes (`peephole`), and the temporaries (nodes used more than once,
  and the invariant operands of state-dependent operations) in an evaluation order that starts
  with the invariant ones, then the calls of transcendental functions (the costliest
  operations), then the rest;
- `arithmetic`: printing the `Plan` for one dialect (`arithmetic.write`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import sympy

from .graph import ACTION, NUMBER, PARAMETER, STATE, Graph, Signed, children, references
from .rewrite import Builder
from .schedule import peephole, temporaries

__all__ = ["ACTION", "NUMBER", "PARAMETER", "STATE", "Plan", "Program", "plan"]


@dataclass(frozen=True)
class Program:
    """Definitions (symbol, expression), each reading inputs and earlier definitions, then one
    expression per output slot over the same."""

    definitions: tuple[tuple[sympy.Symbol, sympy.Expr], ...]
    outputs: tuple[sympy.Expr, ...]


@dataclass(frozen=True)
class Plan:
    """A built kernel: the graph, one signed node per output, and the temporaries in order."""

    graph: Graph
    outputs: tuple[Signed, ...]
    temporaries: tuple[int, ...]
    #: Input names the code reads.
    uses: frozenset[str]

    def reads(self) -> tuple[tuple[frozenset[int], ...], tuple[frozenset[int], ...]]:
        """Which temporaries (by position in `temporaries`) each temporary's definition and each
        output reads directly: the nodes reached from it without passing another temporary."""
        position = {node: i for i, node in enumerate(self.temporaries)}
        nodes = self.graph.nodes

        def direct(root: int, defining: bool) -> frozenset[int]:
            found: set[int] = set()
            seen: set[int] = set()
            stack = list(children(nodes[root])) if defining else [root]
            while stack:
                node = stack.pop()
                if node in seen:
                    continue
                seen.add(node)
                if node in position:
                    found.add(position[node])
                else:
                    stack.extend(children(nodes[node]))
            return frozenset(found)

        return (
            tuple(direct(node, True) for node in self.temporaries),
            tuple(frozenset() if o is None else direct(o[1], False) for o in self.outputs),
        )


def plan(program: Program, ranks: Mapping[str, int], keep: Sequence[bool]) -> Plan:
    """Build `program` (outputs where `keep` is False are zero) and choose its temporaries."""
    graph = Graph()
    builder = Builder(graph, ranks, dict(program.definitions))
    outputs = tuple(builder.node(e) if k else None for e, k in zip(program.outputs, keep, strict=True))
    outputs = peephole(graph, outputs)
    chosen = temporaries(graph, outputs)
    inputs = frozenset(graph.nodes[n][1] for n in references(graph, outputs) if graph.nodes[n][0] == "in")
    return Plan(graph, outputs, tuple(chosen), inputs)
