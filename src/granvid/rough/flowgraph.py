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

    The flows are held as one matrix per pair of consecutive layers (``φ`` of layer ``k``'s
    ``i``-th node to layer ``k + 1``'s ``j``-th), so that the expected graph of Eq. 3.11-3.12
    is a few products of small matrices; :attr:`flows` is the same graph as a mapping.
    """

    def __init__(
        self,
        layers: Sequence[Sequence[Node]],
        flows: Mapping[Branch, float],
        *,
        normalized: bool = False,
    ) -> None:
        lays: tuple[tuple[Node, ...], ...] = tuple(tuple(lay) for lay in layers)
        if len(lays) < 2:
            raise ParameterError("a flow graph needs at least two layers")
        names = [n for lay in lays for n in lay]
        if len(set(names)) != len(names):
            raise ParameterError("node names must be unique across layers")
        layer_of = {n: k for k, lay in enumerate(lays) for n in lay}
        pos = {n: i for lay in lays for i, n in enumerate(lay)}
        mats = [np.zeros((len(a), len(b))) for a, b in zip(lays, lays[1:])]
        for (m, n), v in flows.items():
            if m not in layer_of or n not in layer_of:
                raise ParameterError(f"branch ({m!r}, {n!r}) names an unknown node")
            if layer_of[n] != layer_of[m] + 1:
                raise ParameterError(f"branch ({m!r}, {n!r}) must join consecutive layers")
            if v < 0:
                raise ParameterError(f"branch ({m!r}, {n!r}) has negative flow {v}")
            mats[layer_of[m]][pos[m], pos[n]] = float(v)
        self._set(lays, layer_of, pos, mats, normalized)

    def _set(self, layers, layer_of, pos, mats: list[np.ndarray], normalized: bool) -> None:  # noqa: ANN001
        """Hold valid ``layers`` (with each node's layer and place in it) and the branch
        matrices (the graph is not changed after this)."""
        self.layers, self._layer_of, self._pos = layers, layer_of, pos
        self._mats = mats
        self.normalized = normalized
        self._flows: dict[Branch, float] | None = None
        self._sums: tuple[list[np.ndarray], list[np.ndarray]] | None = None
        self._cer_on: tuple[tuple, list[np.ndarray]] | None = None  # expected_strengths' cache

    @property
    def _out(self) -> list[np.ndarray]:
        """Each layer's nodes' outflows (the last layer's 0), summed once when first asked."""
        return self._node_sums()[0]

    @property
    def _in(self) -> list[np.ndarray]:
        """Each layer's nodes' inflows (the first layer's 0)."""
        return self._node_sums()[1]

    def _node_sums(self) -> tuple[list[np.ndarray], list[np.ndarray]]:
        if self._sums is None:
            m = self._mats
            self._sums = ([x.sum(axis=1) for x in m] + [np.zeros(len(self.layers[-1]))],
                          [np.zeros(len(self.layers[0]))] + [x.sum(axis=0) for x in m])  # fmt: skip
        return self._sums

    def _derived(self, mats: list[np.ndarray], *, normalized: bool) -> FlowGraph:
        """A graph on this one's layers with the branch matrices ``mats``."""
        g = object.__new__(FlowGraph)
        g._set(self.layers, self._layer_of, self._pos, mats, normalized)
        return g

    @property
    def flows(self) -> dict[Branch, float]:
        """``φ`` of every branch with a positive flow, ``(m, n) → φ``."""
        if self._flows is None:
            out: dict[Branch, float] = {}
            for k, m in enumerate(self._mats):
                a, b = self.layers[k], self.layers[k + 1]
                for i, j in zip(*np.nonzero(m > 0)):
                    out[(a[i], b[j])] = float(m[i, j])
            self._flows = out
        return self._flows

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
        k = cnt.ndim
        pairs = _pair_margins(cnt)
        # a layer's node exists when some row passes through it: its margin, from a pair's
        margins = [p.sum(axis=1) for p in pairs] + [pairs[-1].sum(axis=0)]
        seen = [np.flatnonzero(m) for m in margins]

        def name(j: int, i: int) -> Node:
            v = values[j][i]
            return (layer_names[j], v) if layer_names is not None else v

        layers = tuple(tuple(name(j, int(i)) for i in s) for j, s in enumerate(seen))
        if layer_names is None or len(set(layer_names)) != k:
            names = [n for lay in layers for n in lay]
            if len(set(names)) != len(names):
                raise ParameterError("node names must be unique across layers")
        # every branch joins consecutive layers with a non-negative flow by construction
        mats = [p[seen[j][:, None], seen[j + 1]] for j, p in enumerate(pairs)]
        g = object.__new__(cls)
        g._set(layers, {n: j for j, lay in enumerate(layers) for n in lay},
               {n: i for lay in layers for i, n in enumerate(lay)}, mats, False)  # fmt: skip
        return g

    @staticmethod
    def count_strengths(counts: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """:meth:`strengths` of the graph :meth:`from_counts` builds from ``counts``, on every
        value of every layer (a value no row passes through has σ 0), without building it:
        the per-frame path of a test graph that is compared, not kept."""
        cnt = np.asarray(counts, np.float64)
        if cnt.ndim < 2 or (cnt < 0).any() or cnt.sum() <= 0:
            raise ParameterError("counts needs two or more axes, non-negative, with some row")
        pairs = _pair_margins(cnt)
        tot = float(pairs[0].sum())
        branches = [p / tot for p in pairs]
        return [branches[0].sum(axis=1), *[b.sum(axis=0) for b in branches]], branches

    def expected_strengths(
        self, distribution: np.ndarray, layers: Sequence[Sequence[Node]]
    ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """``self.expected(d).strengths(layers)`` for input shares ``distribution`` given on
        ``layers[0]`` (an array; shares of nodes this graph lacks must be 0), with this graph's
        certainties on ``layers`` computed once per ``layers`` (Eq. 3.11-3.12: a branch leaving
        ``m`` carries ``cer(m, n) · σ'(m)``, ``σ'(n)`` the sum of its inflows)."""
        key = tuple(tuple(lay) for lay in layers)
        if self._cer_on is None or self._cer_on[0] != key:
            _, branches = self.strengths(layers)
            cer = []
            for b in branches:
                out = b.sum(axis=1)[:, None]
                cer.append(np.divide(b, out, out=np.zeros_like(b), where=out > 0))
            self._cer_on = (key, cer)
        alpha = np.asarray(distribution, np.float64)
        if alpha.shape != (len(key[0]),) or (alpha < 0).any() or alpha.sum() <= 0:
            raise ParameterError(f"need {len(key[0])} non-negative input shares, not all zero")
        node_val = alpha / alpha.sum()
        nodes, mats = [node_val], []
        for c in self._cer_on[1]:
            mats.append(c * node_val[:, None])
            node_val = mats[-1].sum(axis=0)
            nodes.append(node_val)
        return nodes, mats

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
        return float(self._mats[0].sum())

    def outflow(self, node: Node) -> float:
        k = self._layer_of.get(node)
        return 0.0 if k is None else float(self._out[k][self._pos[node]])

    def inflow(self, node: Node) -> float:
        k = self._layer_of.get(node)
        return 0.0 if k is None else float(self._in[k][self._pos[node]])

    def _flow(self, m: Node, n: Node) -> float:
        k = self._layer_of.get(m)
        if k is None or self._layer_of.get(n) != k + 1:
            return 0.0
        return float(self._mats[k][self._pos[m], self._pos[n]])

    def node_flow(self, node: Node) -> float:
        """``φ(n)``: outflow for input nodes, inflow otherwise."""
        return self.outflow(node) if self._layer_of[node] == 0 else self.inflow(node)

    def normalize(self) -> FlowGraph:
        """The normalized graph (strengths σ)."""
        tot = self.total()
        if tot <= 0:
            raise ParameterError("cannot normalize a graph with no flow")
        return self._derived([m / tot for m in self._mats], normalized=True)

    def strength(self, item: Node | Branch) -> float:
        """σ of a node or a branch (0 for a branch with no flow)."""
        vals = self.values()
        if item in vals:
            return vals[item]
        if isinstance(item, tuple) and len(item) == 2 and all(i in self._layer_of for i in item):
            return 0.0
        raise ParameterError(f"{item!r} is neither a node nor a branch of this graph")

    def strengths(
        self, layers: Sequence[Sequence[Node]] | None = None
    ) -> tuple[list[np.ndarray], list[np.ndarray]]:
        """σ of every node, one array per layer, and of every branch, one matrix per pair of
        consecutive layers (rows: the first layer's nodes). On this graph's :attr:`layers`, or
        on ``layers`` that hold each of them (in any order): a node this graph lacks has σ 0.
        The arrays of two graphs on the same ``layers`` line up, for their mutual dependency."""
        g = self if self.normalized else self.normalize()
        nodes = [g._out[0], *g._in[1:]]
        mats = g._mats
        if layers is None:
            return [n.copy() for n in nodes], [m.copy() for m in mats]
        lays = [tuple(lay) for lay in layers]
        if len(lays) != len(self.layers):
            raise ParameterError(f"need {len(self.layers)} layers, got {len(lays)}")
        at = []
        for own, lay in zip(self.layers, lays):
            where = {n: i for i, n in enumerate(lay)}
            if any(n not in where for n in own):
                raise ParameterError("the layers must hold every node of this graph")
            at.append(np.array([where[n] for n in own], np.intp))
        out_n = []
        for k, lay in enumerate(lays):
            v = np.zeros(len(lay))
            v[at[k]] = nodes[k]
            out_n.append(v)
        out_b = []
        for k, m in enumerate(mats):
            v = np.zeros((len(lays[k]), len(lays[k + 1])))
            v[at[k][:, None], at[k + 1]] = m
            out_b.append(v)
        return out_n, out_b

    def certainty(self, m: Node, n: Node) -> float:
        """``cer(m, n) = σ(m, n) / σ(m)``."""
        out = self.outflow(m)
        return self._flow(m, n) / out if out > 0 else 0.0

    def coverage(self, m: Node, n: Node) -> float:
        """``cov(m, n) = σ(m, n) / σ(n)``."""
        inn = self.inflow(n)
        return self._flow(m, n) / inn if inn > 0 else 0.0

    def input_distribution(self) -> dict[Node, float]:
        tot = self.total()
        return {x: float(v) / tot for x, v in zip(self.inputs, self._out[0])}

    def expected(self, distribution: Mapping[Node, float] | Sequence[float]) -> FlowGraph:
        """Expected normalized graph when the inputs' distribution becomes ``distribution``
        (a mapping input → share, or shares in input order; normalized to sum 1): a branch
        leaving node ``m`` carries ``cer(m, n) · σ'(m)``, and ``σ'(n)`` is the sum of its
        inflows (Eq. 3.11-3.12), layer by layer."""
        if not isinstance(distribution, Mapping):
            vals = list(distribution)
            if len(vals) != len(self.inputs):
                raise ParameterError(f"need {len(self.inputs)} input shares, got {len(vals)}")
            distribution = dict(zip(self.inputs, vals))
        if set(distribution) != set(self.inputs):
            raise ParameterError("distribution must give a share for every input node")
        alpha = np.array([float(distribution[x]) for x in self.inputs])
        s = float(alpha.sum())
        if s <= 0 or (alpha < 0).any():
            raise ParameterError("input shares must be non-negative and not all zero")
        node_val = alpha / s
        mats = []
        for k, m in enumerate(self._mats):
            out = self._out[k]
            cer = np.divide(m, out[:, None], out=np.zeros_like(m), where=out[:, None] > 0)
            mats.append(cer * node_val[:, None])
            node_val = mats[-1].sum(axis=0)
        return self._derived(mats, normalized=True)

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


def _pair_margins(cnt: np.ndarray) -> list[np.ndarray]:
    """The 2-D margins of consecutive axes of a count tensor: the branch flows of its layered
    table."""
    axes = tuple(range(cnt.ndim))
    return [cnt.sum(axis=tuple(a for a in axes if a not in (j, j + 1)))
            for j in range(cnt.ndim - 1)]  # fmt: skip
