"""Scheduling: which nodes of a built kernel become temporaries, and in what order they are
computed; and the one latency-driven rewrite (`peephole`: where a division goes)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import sympy

from .graph import LEAVES, STATE, Graph, Signed, children, references


def temporaries(graph: Graph, outputs: Sequence[Signed]) -> list[int]:
    """The nodes to compute once, in evaluation order: those used more than once, and the
    invariant operands of state-dependent operations (computed first, see `_order`)."""
    uses = references(graph, outputs)
    shared = {n for n, k in uses.items() if k > 1 and graph.nodes[n][0] not in LEAVES}
    hoisted = {
        c
        for n in uses
        if graph.rank[n] == STATE
        for c in children(graph.nodes[n])
        if graph.rank[c] < STATE and graph.nodes[c][0] not in LEAVES
    }
    return _order(graph, outputs, shared | hoisted)


#: Rough latencies in cycles, to decide where a division goes (see `peephole`).
_LATENCY = {"in": 0, "num": 0, "neg": 1, "add": 4, "sub": 4, "mul": 4, "div": 15}
_CALL_LATENCY = 40
_SQRT_LATENCY = 18


def _latencies(graph: Graph, nodes: Iterable[int]) -> dict[int, int]:
    """Earliest completion of each node (children first: node ids are topological)."""
    done: dict[int, int] = {}
    for node in sorted(nodes):
        key = graph.nodes[node]
        op = key[0]
        own = (_SQRT_LATENCY if key[1] is sympy.sqrt else _CALL_LATENCY) if op == "call" else _LATENCY[op]
        done[node] = own + max((done[c] for c in children(key)), default=0)
    return done


def peephole(graph: Graph, outputs: tuple[Signed, ...]) -> tuple[Signed, ...]:
    """x·(1/d) → x/d where that reciprocal has no other use, unless d is known well before x
    (then 1/d is computed while x still is, and the product is shorter than a division after x:
    θ' = N·(1/D) with D from positions and N from the rates after sin/cos)."""
    uses = references(graph, outputs)
    latency = _latencies(graph, uses)

    def reciprocal(node: int) -> int | None:
        key = graph.nodes[node]
        if key[0] == "div" and graph.is_number(key[1], 1.0) and uses.get(node) == 1:
            return key[2]
        return None

    for node in sorted(uses):
        key = graph.nodes[node]
        if key[0] != "mul":
            continue
        a, b = key[1], key[2]
        for x, r in ((a, b), (b, a)):
            d = reciprocal(r)
            if d is not None and latency[d] + _LATENCY["div"] >= latency[x]:
                graph.nodes[node] = ("div", x, d)
                break
    return outputs


def _order(graph: Graph, outputs: Sequence[Signed], chosen: set[int]) -> list[int]:
    """Temporaries in an evaluation order: the invariant ones first, then calls (with what they
    need), then the rest as the outputs need it, depth first. Compiled, the invariant arithmetic
    (a division by a parameter, say) then overlaps with the costly calls of sin, cos, … instead of
    waiting for them (10 % on BART's C rhs)."""
    order: list[int] = []
    done: set[int] = set()

    def visit(root: int) -> None:
        stack = [(root, False)]
        while stack:
            node, expanded = stack.pop()
            if node in done:
                continue
            if expanded:
                done.add(node)
                if node in chosen:
                    order.append(node)
                continue
            stack.append((node, True))
            stack.extend((c, False) for c in reversed(children(graph.nodes[node])) if c not in done)

    for node in sorted(chosen):
        if graph.rank[node] < STATE:
            visit(node)
    for node in sorted(chosen):
        if graph.nodes[node][0] == "call":
            visit(node)
    for o in outputs:
        if o is not None:
            visit(o[1])
    return order
