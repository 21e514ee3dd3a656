"""Flow graphs of book Figs. 3.4–3.8, exact values worked by hand."""

import numpy as np
import pytest

from granvid.errors import ParameterError
from granvid.rough import FlowGraph

LAYERS = [["x1", "x2"], ["y1", "y2"], ["z1", "z2"]]
FG1 = {
    ("x1", "y1"): 5,
    ("x1", "y2"): 25,
    ("x2", "y1"): 50,
    ("x2", "y2"): 20,
    ("y1", "z1"): 15,
    ("y1", "z2"): 40,
    ("y2", "z1"): 5,
    ("y2", "z2"): 40,
}
FG2 = {
    ("x1", "y1"): 8,
    ("x1", "y2"): 32,
    ("x2", "y1"): 42,
    ("x2", "y2"): 18,
    ("y1", "z1"): 12,
    ("y1", "z2"): 38,
    ("y2", "z1"): 7,
    ("y2", "z2"): 43,
}


@pytest.fixture
def fg1():
    return FlowGraph(LAYERS, FG1)


@pytest.fixture
def fg2():
    return FlowGraph(LAYERS, FG2)


def test_fg1_measures(fg1):
    assert fg1.total() == 100
    assert fg1.node_flow("y1") == 55 and fg1.node_flow("z1") == 20
    assert fg1.certainty("x1", "y1") == pytest.approx(5 / 30)
    assert fg1.coverage("x1", "y1") == pytest.approx(5 / 55)
    assert fg1.strength(("x2", "y1")) == pytest.approx(0.5)


def test_expected_graph_fig_3_6(fg1):
    e = fg1.expected({"x1": 0.4, "x2": 0.6})
    # σ'(x1,y1) = cer(x1,y1)·0.4 = (5/30)·0.4
    assert e.strength(("x1", "y1")) == pytest.approx(5 / 30 * 0.4)
    # σ'(y1) = (5/30)·0.4 + (50/70)·0.6 = 0.49523...
    y1 = 5 / 30 * 0.4 + 50 / 70 * 0.6
    assert e.strength("y1") == pytest.approx(y1)
    assert y1 == pytest.approx(0.4952, abs=1e-4)
    # σ'(z1) = (15/55)·σ'(y1) + (5/45)·σ'(y2) = 0.19115; the issue quotes ≈ 0.1909 from rounded
    # intermediates, and the book prints 0.19
    z1 = 15 / 55 * y1 + 5 / 45 * (1 - y1)
    assert e.strength("z1") == pytest.approx(z1)
    assert z1 == pytest.approx(0.1909, abs=5e-4)
    assert e.strength("z1") + e.strength("z2") == pytest.approx(1.0)
    # the book's printed (rounded) Fig. 3.6 values, within 0.06
    printed = {
        ("x1", "y1"): 0.069,
        "x2": 0.6,
        "z1": 0.19,
        "y1": 0.49,
        ("y1", "z1"): 0.13,
        ("x2", "y2"): 0.18,
        "y2": 0.51,
        "z2": 0.81,
        ("y2", "z2"): 0.45,
        ("x2", "y1"): 0.42,
        ("y1", "z2"): 0.36,
        ("y2", "z1"): 0.057,
    }
    for k, v in printed.items():
        assert e.strength(k) == pytest.approx(v, abs=0.06), k


def test_normalized_fg2_fig_3_7(fg2):
    n = fg2.normalize()
    expect = {
        ("x1", "y1"): 0.08,
        ("x1", "y2"): 0.32,
        ("x2", "y1"): 0.42,
        ("x2", "y2"): 0.18,
        ("y1", "z1"): 0.12,
        ("y1", "z2"): 0.38,
        ("y2", "z1"): 0.07,
        ("y2", "z2"): 0.43,
        "x1": 0.4,
        "x2": 0.6,
        "y1": 0.5,
        "y2": 0.5,
        "z1": 0.19,
        "z2": 0.81,
    }
    for k, v in expect.items():
        assert n.strength(k) == pytest.approx(v), k


def test_mutual_dependency_fig_3_8(fg1, fg2):
    e = fg1.expected(fg2.input_distribution())
    mu = e.mutual_dependency(fg2)
    assert mu["x1"] == pytest.approx(1) and mu["x2"] == pytest.approx(1)
    assert abs(mu["z1"] - 1) < 0.01 and abs(mu["z2"] - 1) < 0.01
    assert mu[("y2", "z1")] == pytest.approx(0.801, abs=1e-3)
    assert mu[("x1", "y1")] == pytest.approx(0.833, abs=1e-3)
    assert mu[("y1", "z1")] == pytest.approx(1.126, abs=1e-3)
    devs = sorted((abs(v - 1), k) for k, v in mu.items() if isinstance(k, tuple))
    assert {k for _, k in devs[-3:]} == {("y2", "z1"), ("x1", "y1"), ("y1", "z1")}
    # Book Fig. 3.8, printed from rounded Fig. 3.6 values; compare within 0.06:
    printed = {
        ("y1", "z1"): 1.08,
        "y1": 0.98,
        "z1": 1.0,
        ("x2", "y2"): 1.0,
        ("y2", "z2"): 1.046,
        "y2": 1.02,
        "x2": 1.0,
    }
    for k, v in printed.items():
        assert mu[k] == pytest.approx(v, abs=0.06), k
    # The book prints μ(x1, y1) = 0.086: a dropped digit; from its own rounded values
    # 0.069 / 0.08 = 0.86, and exactly (5/30·0.4)/0.08 = 0.833.
    assert mu[("x1", "y1")] == pytest.approx(0.86, abs=0.06)
    # The book lists (x1,y1), (x1,y2), (y2,z1), (y2,z2) as deviating most, judged from its
    # rounded intermediates; exactly, (x1,y2) has μ = (25/30·0.4)/0.32 = 1.042 and (y2,z2)
    # 1.0435, while (y1,z1) deviates by 0.126.
    assert mu[("x1", "y2")] == pytest.approx(1.0417, abs=1e-3)


def test_algorithm_1(fg1, fg2):
    e = fg1.expected(fg2.input_distribution())
    d = e.deviations(fg2, delta=0.1)
    assert d.update
    assert set(d.branches) == {("x1", "y1"), ("y1", "z1"), ("y2", "z1")}
    assert d.nodes == {"x1", "y1", "y2", "z1"}
    same = fg1.expected(fg1.input_distribution())
    assert not same.deviations(fg1.normalize()).update


def test_from_table():
    rows = [("O", "Be", "c"), ("O", "Be", "c"), ("B", "NB", "w"), ("O", "NB", "w")]
    g = FlowGraph.from_table(rows, layer_names=["in", "sp", "dec"])
    assert g.flows[(("in", "O"), ("sp", "Be"))] == 2
    assert g.total() == 4
    assert g.certainty(("in", "O"), ("sp", "Be")) == pytest.approx(2 / 3)


def test_from_counts_is_from_table_on_the_same_rows():
    """The count tensor of a table builds the graph :meth:`from_table` builds from its rows:
    the same nodes (those some row passes through), flows and therefore measures."""
    rng = np.random.default_rng(0)
    values = [("B", "O"), ("Be", "NB", "PB", "CC"), ("Be", "NB", "PB", "CC"), ("w", "c")]
    names = ["in", "sp", "rgb", "dec"]
    rows = rng.integers(0, [2, 4, 3, 2], size=(200, 4))  # ``rgb`` never takes CC
    cnt = np.zeros([len(v) for v in values])
    np.add.at(cnt, tuple(rows.T), 1)
    a = FlowGraph.from_counts(cnt, values=values, layer_names=names)
    b = FlowGraph.from_table([[values[j][v] for j, v in enumerate(r)] for r in rows],
                             layer_names=names)  # fmt: skip
    assert [set(lay) for lay in a.layers] == [set(lay) for lay in b.layers]
    assert ("rgb", "CC") not in a.layers[2]
    assert a.flows == b.flows
    assert a.values() == pytest.approx(b.values())
    with pytest.raises(ParameterError, match="values do not match"):
        FlowGraph.from_counts(cnt, values=values[:3] + [("w",)])
    with pytest.raises(ParameterError, match="some row"):
        FlowGraph.from_counts(np.zeros((2, 2)), values=[("a", "b"), ("c", "d")])


def test_mutual_dependency_needs_equal_ratios(fg1, fg2):
    with pytest.raises(ParameterError, match="input ratios"):
        fg1.mutual_dependency(fg2)
    with pytest.raises(ParameterError):
        FlowGraph(LAYERS, {("x1", "z1"): 1})


def test_strengths_are_the_values_as_arrays_and_line_up_two_graphs(fg1):
    # σ per layer and per pair of layers, the same numbers as values(); on wider layers the
    # nodes this graph lacks read 0, so two graphs' arrays can be divided element by element
    nodes, branches = fg1.strengths()
    v = fg1.values()
    assert [list(a) for a in nodes] == [[v[n] for n in lay] for lay in LAYERS]
    assert branches[1][0, 1] == pytest.approx(v[("y1", "z2")]) == pytest.approx(0.4)
    wide = [["x0", "x1", "x2"], ["y2", "y1"], ["z1", "z2", "z3"]]
    n2, b2 = fg1.strengths(wide)
    assert list(n2[0]) == [0.0, v["x1"], v["x2"]] and list(n2[2]) == [v["z1"], v["z2"], 0.0]
    assert b2[0][1, 0] == pytest.approx(v[("x1", "y2")]) and b2[1][:, 2].sum() == 0
    with pytest.raises(ParameterError, match="every node"):
        fg1.strengths([["x1"], ["y1", "y2"], ["z1", "z2"]])


def test_count_and_expected_strengths_are_those_of_the_graphs_they_stand_for(fg1, fg2):
    # the per-frame path of NRBFG's Algorithm 1: the test graph's σ straight from its count
    # tensor, and the expected graph's σ from the training graph's certainties on full layers
    rng = np.random.default_rng(1)
    values = [("B", "O"), ("Be", "NB", "PB", "CC"), ("Be", "NB", "PB", "CC"), ("w", "c")]
    names = ["in", "sp", "rgb", "dec"]
    full = [[(n, v) for v in vs] for n, vs in zip(names, values)]
    cnt = np.zeros([len(v) for v in values])
    np.add.at(cnt, tuple(rng.integers(0, [2, 4, 3, 2], size=(300, 4)).T), 1)  # rgb: no CC
    nodes, branches = FlowGraph.count_strengths(cnt)
    g = FlowGraph.from_counts(cnt, values=values, layer_names=names)
    want_n, want_b = g.strengths(full)
    for a, b in zip(nodes + branches, want_n + want_b):
        np.testing.assert_allclose(a, b)
    assert nodes[2][3] == 0 and branches[1][:, 3].sum() == 0  # the value no row takes
    e_n, e_b = g.expected_strengths(np.array([0.3, 0.7]), full)
    w_n, w_b = g.expected({("in", "B"): 0.3, ("in", "O"): 0.7}).strengths(full)
    for a, b in zip(e_n + e_b, w_n + w_b):
        np.testing.assert_allclose(a, b)
    # Fig. 3.6 through the array path: σ'(z1) of the expected graph for shares 0.4 / 0.6
    z = fg1.expected_strengths(np.array([0.4, 0.6]), LAYERS)[0][2]
    assert z[0] == pytest.approx(fg1.expected({"x1": 0.4, "x2": 0.6}).strength("z1"))
    with pytest.raises(ParameterError, match="input shares"):
        g.expected_strengths(np.array([0.0, 0.0]), full)
    with pytest.raises(ParameterError, match="some row"):
        FlowGraph.count_strengths(np.zeros((2, 2)))
