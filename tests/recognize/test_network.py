"""The recognizer of ch. 6: crops, training, weights, `granvid train`."""

from pathlib import Path

import numpy as np
import pytest

torch = pytest.importorskip("torch", reason="the dl extra (torch) is not installed")

from granvid.errors import FormatError, ParameterError, SourceError  # noqa: E402
from granvid.recognize.data import CLASSES, crop, synthetic_crops  # noqa: E402
from granvid.recognize.network import (  # noqa: E402
    GrNet,
    evaluate,
    load_weights,
    save_weights,
    train,
)

DATA = Path(__file__).resolve().parents[2] / ".." / "shared" / "data"
SCENES = ("multi", "random-motion", "appear")


@pytest.fixture(scope="module")
def crops():
    torch.set_num_threads(1)
    return (synthetic_crops(SCENES, (0, 1), frames=90, step=3),
            synthetic_crops(SCENES, (2,), frames=90, step=3))  # fmt: skip


def test_crops_have_exact_labels_and_sources(crops):
    a, b = crops
    assert a.x.shape[1:] == (32, 32, 3) and a.x.dtype == np.uint8
    assert a.counts() == {"background": 180, "person": 242, "vehicle": 78, "clutter": 180}
    assert set(b.source) == {f"synthetic {s}/2" for s in SCENES}
    img = np.zeros((40, 60, 3), np.uint8)
    img[10:20, 30:40] = 255
    assert crop(img, (30, 10, 10, 10), size=8, pad=0.0).min() == 255  # the box, resized


def test_a_tiny_training_run_recognizes_held_back_scenes(crops):
    # trained on seeds 0-1 for 10 epochs, tested on seed 2 (measured: 0.850; pixel level 0.706,
    # 3×3 windows 0.932, quadtree 0.779; with the box shape, aspect=True, 0.626)
    a, b = crops
    model = GrNet("spatio-color")
    losses = train(model, a, epochs=10, seed=0)
    assert losses[-1] < 0.5 * losses[0]
    r = evaluate(model, b)
    assert r["accuracy"] >= 0.8, r
    assert r["recall"]["person"] >= 0.75 and r["recall"]["background"] >= 0.9
    assert np.sum(r["confusion"]) == len(b)


def test_same_seed_same_weights_and_weights_round_trip(crops, tmp_path):
    a, b = crops
    small = a.select(np.arange(len(a)) < 200)
    m1, m2 = GrNet("windows", aspect=True), GrNet("windows", aspect=True)
    train(m1, small, epochs=1, seed=5)
    train(m2, small, epochs=1, seed=5)
    for (k, v1), v2 in zip(m1.state_dict().items(), m2.state_dict().values()):
        assert torch.equal(v1, v2), k
    p = save_weights(m1, tmp_path / "w.pt")
    back = load_weights(p)
    assert back.granules == "windows"
    assert back.aspect
    assert (
        back.predict(b.x[:50], b.aspect[:50])[0] == m1.predict(b.x[:50], b.aspect[:50])[0]
    ).all()
    assert load_weights(p, "pixels").granules == "pixels"  # the same layer, ungranulated


def test_the_alexnet_first_layer_round_trips_and_pools_on_granules(crops, tmp_path):
    a, b = crops
    m = GrNet("spatio-color", arch="alexnet", aspect=True)
    assert m.first.conv.weight.shape == (96, 3, 11, 11)  # AlexNet's first layer, stride 1
    train(m, a.select(np.arange(len(a)) < 64), epochs=1, seed=0)
    back = load_weights(save_weights(m, tmp_path / "a.pt"))
    assert back.arch == "alexnet"
    a20 = b.aspect[:20]
    assert np.array_equal(back.probabilities(b.x[:20], a20), m.probabilities(b.x[:20], a20))
    # the granulated path (first layer pooled on its granules) is the layer's full map pooled
    x, g = m.tensor(b.x[:20]), m.granulate(b.x[:20])
    with torch.no_grad():
        full = m.head(torch.cat([m.body(m.first(x, g)), torch.from_numpy(a20)[:, None]], 1))
        assert torch.allclose(m(x, g, a20), full, atol=1e-5)
    with pytest.raises(ParameterError, match="arch"):
        GrNet(arch="vgg")


def test_the_box_shape_input_is_what_tells_identical_crops_apart(tmp_path):
    from granvid.recognize.data import Crops

    rng = np.random.default_rng(0)
    x = np.repeat(rng.integers(0, 256, (1, 32, 32, 3), dtype=np.uint8), 120, axis=0)
    y = np.where(np.arange(120) % 2 == 0, 1, 2)  # persons tall, vehicles wide: same pixels
    tall = Crops(x, y, np.full(120, "s", dtype=object), aspect=np.where(y == 1, 0.9, -0.7))
    with_shape, image_only = GrNet("pixels", aspect=True), GrNet("pixels")
    for m in (with_shape, image_only):
        train(m, tall, epochs=15, seed=0)
    assert evaluate(with_shape, tall)["accuracy"] == 1.0
    assert evaluate(image_only, tall)["accuracy"] <= 0.5  # it cannot: the crops are the same
    with pytest.raises(ParameterError, match="box aspect"):
        with_shape.probabilities(x[:3])
    # a weights file written before the switch (no "aspect", the classifier in the body) is
    # the image-only network
    old = {("body.9." + k[5:] if k.startswith("head.") else k): v
           for k, v in image_only.state_dict().items()}  # fmt: skip
    torch.save({"format": "granvid-grnet-1", "classes": list(CLASSES), "granules": "pixels",
                "state": old}, tmp_path / "old.pt")  # fmt: skip
    back = load_weights(tmp_path / "old.pt")
    assert not back.aspect
    assert np.array_equal(back.probabilities(x[:5]), image_only.probabilities(x[:5]))


def test_missing_corrupt_and_foreign_weights(tmp_path):
    with pytest.raises(SourceError, match="no such weights file"):
        load_weights(tmp_path / "none.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"not a checkpoint")
    with pytest.raises(FormatError, match="not a granvid weights file"):
        load_weights(bad)
    torch.save({"format": "granvid-grnet-1", "classes": ["cat", "dog"], "state": {}}, bad)
    with pytest.raises(FormatError, match="trained for classes"):
        load_weights(bad)
    torch.save({"format": "granvid-grnet-1", "classes": list(CLASSES), "granules": "pixels",
                "state": {"first.conv.weight": torch.zeros(1)}}, bad)  # fmt: skip
    with pytest.raises(FormatError, match="do not fit"):
        load_weights(bad)
    torch.save({"format": "granvid-grnet-1", "classes": list(CLASSES), "granules": "pixels",
                "arch": "vgg", "state": {}}, bad)  # fmt: skip
    with pytest.raises(FormatError, match="unknown network 'vgg'"):
        load_weights(bad)


@pytest.mark.slow
@pytest.mark.skipif(not (DATA / "otb").is_dir(), reason="../shared/data is not there")
def test_train_command_on_the_real_dev_data(tmp_path, capsys):
    import json

    from granvid.cli import main

    out = tmp_path / "tr"
    assert main(["train", "-o", str(out), "--data", str(DATA), "--epochs", "2",
                 "--fine-tune-on", "real", "--fine-tune-epochs", "1"]) == 0  # fmt: skip
    s = json.loads((out / "summary.json").read_text())
    assert s["command"] == "train" and s["granules"] == "spatio-color"
    ev = json.loads((out / "evaluation.json").read_text())
    assert set(ev["by_source"]) >= {"OTB Crossing", "CDnet highway 760-900"}
    assert len(ev["losses"]) == 3 and s["test_crops"] == sum(ev["test_counts"].values())
    assert load_weights(out / "weights.pt").granules == "spatio-color"
    assert main(["train", "-o", str(tmp_path / "b"), "--weights", str(tmp_path / "x.pt")]) == 1
    assert "no such weights file" in capsys.readouterr().err
    assert s["aspect"] is False
    assert s["people"] is True and load_weights(out / "weights.pt").people.fitted
    # fitted on every training crop, not on the fine-tuning's real ones alone (which hold no
    # clutter: its law would be the pooled one, about -3.5): the synthetic squares' -5
    assert load_weights(out / "weights.pt").people.mean[CLASSES.index("clutter")] < -4.5
    args = ["train", "-o", str(tmp_path / "d"), "--weights", str(out / "weights.pt"), "--no-people",
            "--epochs", "0"]  # fmt: skip
    assert main(args) == 0  # the same network, alone
    assert json.loads((tmp_path / "d" / "summary.json").read_text())["people"] is False
    assert load_weights(tmp_path / "d" / "weights.pt").people is None
    args = ["train", "-o", str(tmp_path / "c"), "--weights", str(out / "weights.pt"), "--aspect"]
    assert main(args) == 2  # a bad parameter: the file's network takes no box shape
    assert "image-only network" in capsys.readouterr().err


def test_interrupted_training_keeps_the_last_whole_epoch(crops, tmp_path, monkeypatch):
    import json

    import granvid.recognize.data as data
    import granvid.recognize.network as network
    from granvid.cli import main

    small = crops[0].select(np.arange(len(crops[0])) % 4 == 0)
    monkeypatch.setattr(data, "synthetic_crops", lambda **kw: small)
    real_save, saves = network.save_weights, []

    def save_then_interrupt(model, path):
        real_save(model, path)
        saves.append(path)
        if len(saves) == 2:
            raise KeyboardInterrupt  # Ctrl-C right after the second epoch's weights

    monkeypatch.setattr(network, "save_weights", save_then_interrupt)
    out = tmp_path / "t"
    rc = main(["train", "-o", str(out), "--epochs", "5"])
    assert rc == 130
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted"] is True and s["epochs_done"] == 2 and "accuracy" not in s
    assert load_weights(s["files"]["weights"]).granules == "spatio-color"
    assert not list(out.glob("*.part"))  # written atomically


def test_the_people_evidence_is_fitted_by_training_saved_and_required(crops, tmp_path):
    a, b = crops
    assert np.isfinite(a.people).all()  # every crop is scored
    small = a.select(np.arange(len(a)) % 3 == 0)
    m = GrNet("windows", people=True)
    train(m, small, epochs=1, seed=0)
    assert m.people.fitted
    k = {c: i for i, c in enumerate(CLASSES)}
    for c in CLASSES:  # each class's law is its crops' scores'
        v = small.people[small.y == k[c]]
        assert m.people.mean[k[c]] == pytest.approx(v.mean(), rel=1e-5)
    # the synthetic figures' outlines score above the cars' and the squares'
    assert m.people.mean[k["person"]] > max(m.people.mean[k["vehicle"]],
                                            m.people.mean[k["clutter"]])  # fmt: skip
    back = load_weights(save_weights(m, tmp_path / "p.pt"))
    np.testing.assert_array_equal(back.people.mean, m.people.mean)
    np.testing.assert_array_equal(
        back.probabilities(b.x[:30], None, b.people[:30]),
        m.probabilities(b.x[:30], None, b.people[:30]),
    )
    alone = m.people
    m.people = None  # the network alone differs where the score speaks
    p_net = m.probabilities(b.x[:30])
    m.people = alone
    np.testing.assert_allclose(m.probabilities(b.x[:30], None, b.people[:30]),
                               alone.fuse(p_net, b.people[:30]), rtol=1e-5)  # fmt: skip
    with pytest.raises(ParameterError, match="HOG people score"):
        m.probabilities(b.x[:3])
    with pytest.raises(ParameterError, match="not fitted"):
        GrNet("windows", people=True).probabilities(b.x[:3], None, b.people[:3])
    doc = torch.load(tmp_path / "p.pt", weights_only=True)
    doc["people"] = {"mean": [0.0], "sd": [1.0]}
    torch.save(doc, tmp_path / "bad.pt")
    with pytest.raises(FormatError, match="one law per class"):
        load_weights(tmp_path / "bad.pt")
