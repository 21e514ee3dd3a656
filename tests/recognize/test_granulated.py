"""SPEC §6.2: the granulated convolution (book ch. 6)."""

import sys

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the dl extra (torch) is not installed")

from granvid.errors import DependencyError, ParameterError  # noqa: E402
from granvid.granules import Granulation, Quadtree, SpatioColor, windows  # noqa: E402
from granvid.recognize import granulated  # noqa: E402
from granvid.recognize.granulated import GranulatedConv2d  # noqa: E402
from granvid.synth import make_scene  # noqa: E402

F = torch.nn.functional


def _frame(h=48, w=64):
    img = make_scene("multi", frames=20, seed=1, size=(w, h)).render(10)[0]
    return img, torch.from_numpy(img.astype(np.float64)).permute(2, 0, 1)[None] / 255


def _pixels(h, w):
    return Granulation(np.arange(h * w, dtype=np.int32).reshape(h, w), h * w,
                       np.arange(h * w, dtype=np.int64))  # fmt: skip


@pytest.mark.parametrize(
    "kw",
    [
        dict(kernel_size=3, padding=1),
        dict(kernel_size=(5, 3), padding=(2, 1), bias=False),
        dict(kernel_size=3, padding=0),
        dict(kernel_size=3, padding=2, dilation=2),
        dict(kernel_size=3, padding=1, padding_mode="reflect"),
    ],
)
def test_one_pixel_granules_give_the_ordinary_convolution(kw):
    torch.manual_seed(0)
    conv = torch.nn.Conv2d(3, 4, dtype=torch.float64, **kw)
    _, x = _frame()
    layer = GranulatedConv2d(conv)
    got = layer(x, _pixels(48, 64))
    want = conv(x)
    assert got.shape == want.shape
    assert torch.allclose(got, want, rtol=0, atol=1e-12)
    assert layer.evaluations == want.shape[2] * want.shape[3] * 4  # every output cell once


@pytest.mark.parametrize("which", ["windows", "quadtree", "spatio-color"])
def test_n_granules_make_exactly_n_times_filters_evaluations(which, monkeypatch):
    img, x = _frame()
    gray = img.mean(axis=2)
    g = {"windows": lambda: windows(gray.shape, 3),
         "quadtree": lambda: Quadtree(threshold=20.0)(gray),
         "spatio-color": lambda: SpatioColor(30)(img)}[which]()  # fmt: skip
    conv = torch.nn.Conv2d(3, 5, 3, padding=1, dtype=torch.float64)
    counted = []
    real = granulated.F.linear

    def counting(inp, weight, bias=None):  # each row × each filter is one kernel evaluation
        counted.append(inp.shape[0] * weight.shape[0])
        return real(inp, weight, bias)

    monkeypatch.setattr(granulated.F, "linear", counting)
    layer = GranulatedConv2d(conv)
    out = layer(x, g)
    assert sum(counted) == layer.evaluations == g.n * 5
    # constant on each granule, and there the ordinary convolution at its representative pixel
    full = conv(x)[0]
    lab = torch.from_numpy(g.labels.astype(np.int64))
    for k in np.random.default_rng(0).choice(g.n, min(10, g.n), replace=False):
        vals = out[0][:, lab == int(k)]
        assert torch.equal(vals, vals[:, :1].expand_as(vals))
        y, xx = divmod(int(g.seeds[k]), 64)
        assert torch.allclose(vals[:, 0], full[:, y, xx], atol=1e-12)


@pytest.mark.parametrize("which", ["pixels", "quadtree", "spatio-color"])
@pytest.mark.parametrize("k, pad", [(2, 1), (4, 5), (3, 0)])
def test_pooling_on_granules_is_the_pooling_of_the_layer(which, k, pad):
    # the pooled map taken on the granules equals max-pooling the full map, values and
    # gradients, also where the output's rows and columns do not fill the last window
    torch.manual_seed(0)
    img, x = _frame(30, 43)
    g = {"pixels": lambda: _pixels(30, 43), "quadtree": lambda: Quadtree(threshold=20.0)(
        img.mean(axis=2)), "spatio-color": lambda: SpatioColor(30)(img)}[which]()  # fmt: skip
    ks = 2 * pad + 1 if pad else 3
    layer = GranulatedConv2d(torch.nn.Conv2d(3, 6, ks, padding=pad, dtype=torch.float64))
    x1, x2 = x.clone().requires_grad_(), x.clone().requires_grad_()
    want = F.max_pool2d(layer(x1, g), k)
    got = layer(x2, g, pool=k)
    assert got.shape == want.shape and torch.equal(got, want)
    assert torch.equal(torch.relu(got), F.max_pool2d(torch.relu(layer(x, g)), k))  # commute
    want.sum().backward()
    gw = layer.conv.weight.grad.clone()
    layer.conv.weight.grad = None
    got.sum().backward()
    assert torch.allclose(layer.conv.weight.grad, gw, atol=1e-12)
    assert torch.allclose(x2.grad, x1.grad, atol=1e-12)
    with pytest.raises(ParameterError, match="smaller than the 64×64 pooling"):
        layer(x, g, pool=64)


def test_spatio_color_granules_cut_the_evaluations_at_320x240():
    img = make_scene("multi", frames=20, seed=1).render(10)[0]
    g = SpatioColor(30)(img)
    x = torch.from_numpy(img.astype(np.float32)).permute(2, 0, 1)[None] / 255
    layer = GranulatedConv2d(torch.nn.Conv2d(3, 8, 3, padding=1))
    layer(x, g)
    assert 320 * 240 * 8 / layer.evaluations >= 5  # measured: 545× (141 granules)


def test_gradients_flow_and_it_trains():
    torch.manual_seed(0)
    img, x = _frame()
    g = SpatioColor(30)(img)
    x = x.float()
    target = (x.mean(dim=1, keepdim=True) > 0.5).float()
    layer = GranulatedConv2d(torch.nn.Conv2d(3, 1, 3, padding=1))
    opt = torch.optim.SGD(layer.parameters(), lr=0.5)
    losses = []
    for _ in range(40):
        opt.zero_grad()
        loss = F.binary_cross_entropy_with_logits(layer(x, g), target)
        loss.backward()
        losses.append(loss.item())
        opt.step()
    assert layer.conv.weight.grad is not None and layer.conv.weight.grad.abs().sum() > 0
    assert losses[-1] < 0.8 * losses[0]


def test_bad_input_and_a_missing_extra(monkeypatch):
    conv = torch.nn.Conv2d(3, 2, 3, padding=1)
    with pytest.raises(ParameterError, match="stride 1"):
        GranulatedConv2d(torch.nn.Conv2d(3, 2, 3, stride=2))
    with pytest.raises(ParameterError, match="one group"):
        GranulatedConv2d(torch.nn.Conv2d(4, 4, 3, groups=2))
    layer = GranulatedConv2d(conv)
    with pytest.raises(ParameterError, match="does not match"):
        layer(torch.zeros(1, 3, 8, 8), _pixels(6, 8))
    with pytest.raises(ParameterError, match="N×3×H×W"):
        layer(torch.zeros(1, 1, 8, 8), _pixels(8, 8))
    with pytest.raises(ParameterError, match="2 images but 1"):
        layer(torch.zeros(2, 3, 8, 8), [_pixels(8, 8)])
    monkeypatch.setitem(sys.modules, "torch", None)
    from granvid.recognize import require_torch

    with pytest.raises(DependencyError, match=r"granvid\[dl\]"):
        require_torch()
