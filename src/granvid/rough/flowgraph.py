"""Pawlak flow graphs, expected flow graphs and mutual dependency (book §3.5, SPEC §3.4).

A flow graph ``G = (N, B, φ)`` has layers of nodes (inputs first, decisions last) and branches
between consecutive layers with flows ``φ(m, n)``. With ``φ(G)`` the total flow out of the input
layer:

* normalized strength ``σ(m, n) = φ(m, n) / φ(G)``; node strength ``σ(n)`` = normalized inflow
  (outflow for input nodes);
* certainty ``cer(m, n) = σ(m, n) / σ(m)`` (σ(m) as outflow), coverage
  ``cov(m, n) = σ(m, n) / σ(n)`` (σ(n) as inflow);
* **expected flow graph** for a new input distribution ``α``: branches leaving an input node
  ``x`` become ``cer(x, y)·α(x)``; deeper branches ``cer(y, z)·σ'(y)``; node values are sums of
  inflows (Eqs. 3.11–3.12);
* **mutual dependency** ``μ = σ₁ / σ₂`` node- and branch-wise (Eq. 3.13), defined when both
  graphs have the same nodes and branches and equal input ratios. Ideal: μ = 1 everywhere.
* **Algorithm 1** (:meth:`FlowGraph.deviations`): no update when μ of every decision node is 1
  (within ``tol``); otherwise the branches with ``|μ − 1| > δ`` and their nodes need updating.
"""

from __future__ import annotations

from collections.abc import Hashable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from granvid.errors import ParameterError

__all__ = ["FlowGraph", "Deviation"]

Node = Hashable
Branch = tuple[Node, Node]


@dataclass(frozen=True)
class Deviation:
    """Result of Algorithm 1: whether to update, and what deviates."""

    update: bool
    branches: dict[Branch, float]
    nodes: frozenset[Node]


class FlowGraph:
    """A layered flow graph.

    Parameters
    ----------
    layers : sequence of sequences of nodes
        Node names per layer, inputs first. Names must be unique across layers.
    flows : mapping ``(m, n) → φ``
        Branch flows between consecutive layers (absent branches have flow 0).
    normalized : bool
        True when ``flows`` already are strengths σ (sum of input outflows = 1).
    """

    def __init__(
        self,
        layers: Sequence[Sequence[Node]],
        flows: Mapping[Branch, float],
        *,
        normalized: bool = False,
    ) -> None:
        self.layers: tuple[tuple[Node, ...], ...] = tuple(tuple(lay) for lay in layers)
        if len(self.layers) < 2:
            raise ParameterError("a flow graph needs at least two layers")
        names = [n for lay in self.layers for n in lay]
        if len(set(names)) != len(names):
            raise ParameterError("node names must be unique across layers")
        self._layer_of = {n: k for k, lay in enumerate(self.layers) for n in lay}
        self.flows: dict[Branch, float] = {}
        for (m, n), v in flows.items():
            if m not in self._layer_of or n not in self._layer_of:
                raise ParameterError(f"branch ({m!r}, {n!r}) names an unknown node")
            if self._layer_of[n] != self._layer_of[m] + 1:
                raise ParameterError(f"branch ({m!r}, {n!r}) must join consecutive layers")
            if v < 0:
                raise ParameterError(f"branch ({m!r}, {n!r}) has negative flow {v}")
            if v > 0:
                self.flows[(m, n)] = float(v)
        self.normalized = normalized
        self._sum_nodes()

    def _sum_nodes(self) -> None:
        """Each node's outflow and inflow, summed once (the graph is not changed after this)."""
        self._out: dict[Node, float] = {}
        self._in: dict[Node, float] = {}
        for (m, n), v in self.flows.items():
            self._out[m] = self._out.get(m, 0.0) + v
            self._in[n] = self._in.get(n, 0.0) + v

    @staticmethod
    def _unchecked(layers, layer_of, flows: Mapping[Branch, float], normalized: bool) -> FlowGraph:  # noqa: ANN001
        """What :meth:`__init__` builds from valid ``layers`` and ``flows`` (known nodes,
        consecutive layers, no negative flow), without its validation pass."""
        g = object.__new__(FlowGraph)
        g.layers, g._layer_of = layers, layer_of
        g.flows = {b: float(v) for b, v in flows.items() if v > 0}
        g.normalized = normalized
        g._sum_nodes()
        return g

    def _derived(self, flows: Mapping[Branch, float], *, normalized: bool) -> FlowGraph:
        """A graph on this one's layers with ``flows`` (branches of this graph)."""
        return self._unchecked(self.layers, self._layer_of, flows, normalized)

    # -- construction -----------------------------------------------------------------------------
    @classmethod
    def from_table(
        cls,
        rows: Sequence[Sequence[Any]],
        *,
        counts: Sequence[float] | None = None,
        layer_names: Sequence[str] | None = None,
    ) -> FlowGraph:
        """Build from a layered decision table: each row gives one node value per layer
        (inputs first); ``φ(m, n)`` counts the rows (weighted by ``counts``) passing through
        ``m`` then ``n``. Node names are ``(layer_name, value)`` when ``layer_names`` is given,
        else the values themselves (which must then be unique across layers)."""
        arr = [tuple(r) for r in rows]
        if not arr:
            raise ParameterError("no rows to build a flow graph from")
        k = len(arr[0])
        if any(len(r) != k for r in arr):
            raise ParameterError("every row must have one value per layer")
        w = np.ones(len(arr)) if counts is None else np.asarray(counts, np.float64)

        def name(j: int, v: Any) -> Node:
            return (layer_names[j], v) if layer_names is not None else v

        layers: list[list[Node]] = [[] for _ in range(k)]
        known: list[set[Node]] = [set() for _ in range(k)]
        flows: dict[Branch, float] = {}
        for r, c in zip(arr, w):
            for j in range(k):
                nm = name(j, r[j])
                if nm not in known[j]:
                    known[j].add(nm)
                    layers[j].append(nm)
                if j + 1 < k:
                    b = (nm, name(j + 1, r[j + 1]))
                    flows[b] = flows.get(b, 0.0) + float(c)
        return cls(layers, flows)

    @classmethod
    def from_counts(
        cls,
        counts: np.ndarray,
        *,
        values: Sequence[Sequence[Any]],
        layer_names: Sequence[str] | None = None,
    ) -> FlowGraph:
        """Build from a layered decision table given as its count tensor: ``counts[i0, …, ik]``
        rows pass through value ``values[0][i0]`` of the first layer, …, ``values[k][ik]`` of
        the last. The same graph as :meth:`from_table` on those rows (the nodes of each layer
        that some row passes through, in value order; ``φ(m, n)`` the 2-D margins of
        consecutive layers), with no loop over rows."""
        cnt = np.asarray(counts, np.float64)
        if cnt.ndim < 2 or len(values) != cnt.ndim:
            raise ParameterError(
                "counts needs one axis per layer (two or more) and values per axis"
            )
        if any(len(v) != n for v, n in zip(values, cnt.shape)):
            raise ParameterError(f"values do not match the counts' shape {cnt.shape}")
        if (cnt < 0).any() or cnt.sum() <= 0:
            raise ParameterError("counts must be non-negative with some row")

        def name(j: int, i: int) -> Node:
            v = values[j][i]
            return (layer_names[j], v) if layer_names is not None else v

        k = cnt.ndim
        axes = tuple(range(k))
        layers = []
        for j in range(k):
            seen = cnt.sum(axis=tuple(a for a in axes if a != j))
            layers.append(tuple(name(j, i) for i in np.flatnonzero(seen)))
        flows: dict[Branch, float] = {}
        for j in range(k - 1):
            pair = cnt.sum(axis=tuple(a for a in axes if a not in (j, j + 1)))
            a, b = np.nonzero(pair)
            for x, y, v in zip(a.tolist(), b.tolist(), pair[a, b].tolist()):
                flows[(name(j, x), name(j + 1, y))] = v
        if layer_names is None or len(set(layer_names)) != k:
            return cls(layers, flows)  # the nodes' names must be checked for uniqueness
        # (name, value) nodes of distinct layers are unique, and every branch joins consecutive
        # layers with a positive flow by construction: what __init__ would build, unvalidated
        layers_t = tuple(layers)
        layer_of = {n: j for j, lay in enumerate(layers_t) for n in lay}
        return cls._unchecked(layers_t, layer_of, flows, False)

    # -- measures ---------------------------------------------------------------------------------
    @property
    def inputs(self) -> tuple[Node, ...]:
        return self.layers[0]

    @property
    def decisions(self) -> tuple[Node, ...]:
        return self.layers[-1]

    @property
    def branches(self) -> list[Branch]:
        return list(self.flows)

    def total(self) -> float:
        """``φ(G)``: total flow out of the input layer."""
        return sum(self._out.get(x, 0.0) for x in self.inputs)

    def outflow(self, node: Node) -> float:
        return self._out.get(node, 0.0)

    def inflow(self, node: Node) -> float:
        return self._in.get(node, 0.0)

    def node_flow(self, node: Node) -> float:
        """``φ(n)``: outflow for input nodes, inflow otherwise."""
        return self.outflow(node) if self._layer_of[node] == 0 else self.inflow(node)

    def normalize(self) -> FlowGraph:
        """The normalized graph (strengths σ)."""
        tot = self.total()
        if tot <= 0:
            raise ParameterError("cannot normalize a graph with no flow")
        return self._derived({b: v / tot for b, v in self.flows.items()}, normalized=True)

    def strength(self, item: Node | Branch) -> float:
        """σ of a node or a branch (0 for a branch with no flow)."""
        vals = self.values()
        if item in vals:
            return vals[item]
        if isinstance(item, tuple) and len(item) == 2 and all(i in self._layer_of for i in item):
            return 0.0
        raise ParameterError(f"{item!r} is neither a node nor a branch of this graph")

    def certainty(self, m: Node, n: Node) -> float:
        """``cer(m, n) = σ(m, n) / σ(m)``."""
        out = self.outflow(m)
        return self.flows.get((m, n), 0.0) / out if out > 0 else 0.0

    def coverage(self, m: Node, n: Node) -> float:
        """``cov(m, n) = σ(m, n) / σ(n)``."""
        inn = self.inflow(n)
        return self.flows.get((m, n), 0.0) / inn if inn > 0 else 0.0

    def input_distribution(self) -> dict[Node, float]:
        tot = self.total()
        return {x: self.outflow(x) / tot for x in self.inputs}

    def expected(self, distribution: Mapping[Node, float] | Sequence[float]) -> FlowGraph:
        """Expected normalized graph when the inputs' distribution becomes ``distribution``
        (a mapping input → share, or shares in input order; normalized to sum 1)."""
        if not isinstance(distribution, Mapping):
            vals = list(distribution)
            if len(vals) != len(self.inputs):
                raise ParameterError(f"need {len(self.inputs)} input shares, got {len(vals)}")
            distribution = dict(zip(self.inputs, vals))
        if set(distribution) != set(self.inputs):
            raise ParameterError("distribution must give a share for every input node")
        s = float(sum(distribution.values()))
        if s <= 0 or any(v < 0 for v in distribution.values()):
            raise ParameterError("input shares must be non-negative and not all zero")
        node_val: dict[Node, float] = {x: distribution[x] / s for x in self.inputs}
        flows: dict[Branch, float] = {}
        by_layer: list[list[Branch]] = [[] for _ in self.layers]
        for b in self.flows:
            by_layer[self._layer_of[b[0]]].append(b)
        for k in range(len(self.layers) - 1):
            inflow: dict[Node, float] = {}
            for m, n in by_layer[k]:
                v = flows[(m, n)] = self.certainty(m, n) * node_val[m]
                inflow[n] = inflow.get(n, 0.0) + v
            for n in self.layers[k + 1]:
                node_val[n] = inflow.get(n, 0.0)
        return self._derived(flows, normalized=True)

    def values(self) -> dict[Node | Branch, float]:
        """σ of every node and branch."""
        g = self if self.normalized else self.normalize()
        out: dict[Node | Branch, float] = {n: g.node_flow(n) for lay in self.layers for n in lay}
        out.update(g.flows)
        return out

    def mutual_dependency(self, other: FlowGraph, *, ratio_tol: float = 1e-9) -> dict[Any, float]:
        """``μ = σ_self / σ_other`` for every node and branch (Eq. 3.13).

        Both graphs must have the same nodes and branches and the same input ratios
        (within ``ratio_tol``); otherwise :class:`ParameterError`.
        """
        if self.layers != other.layers:
            raise ParameterError("mutual dependency needs graphs with the same nodes")
        if set(self.flows) != set(other.flows):
            raise ParameterError("mutual dependency needs graphs with the same branches")
        a, b = self.input_distribution(), other.input_distribution()
        if any(abs(a[x] - b[x]) > ratio_tol for x in self.inputs):
            raise ParameterError(
                "mutual dependency needs equal input ratios; compare "
                "other against self.expected(other.input_distribution())"
            )
        va, vb = self.values(), other.values()
        return {k: (va[k] / vb[k] if vb[k] > 0 else np.inf) for k in va}

    def deviations(self, other: FlowGraph, *, delta: float = 0.1, tol: float = 1e-9) -> Deviation:
        """Algorithm 1 of the book: compare this (expected) graph with a test graph.

        No update when μ of every decision node is 1 within ``tol``; otherwise the branches with
        ``|μ − 1| > δ`` are returned with their μ, and the nodes they join.
        """
        mu = self.mutual_dependency(other)
        if all(abs(mu[z] - 1.0) <= tol for z in self.decisions):
            return Deviation(False, {}, frozenset())
        bad = {b: mu[b] for b in self.flows if abs(mu[b] - 1.0) > delta}
        nodes = frozenset(n for b in bad for n in b)
        return Deviation(True, bad, nodes)

    def __repr__(self) -> str:
        return f"FlowGraph(layers={self.layers}, branches={len(self.flows)})"
