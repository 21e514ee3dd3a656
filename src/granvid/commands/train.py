"""``granvid train -o OUT [--data DIR]``: train chapter 6's recognizer on CPU (the dl extra).

Crops (:mod:`granvid.recognize.data`) of the synthetic scenes and, with ``--data``, of the real
dev sequences there (TUD-Campus, CDnet highway dev, OTB Crossing). Held back, by sequence and
never trained on: synthetic seed 3 of every scene, OTB Crossing and CDnet highway's later
stretch (frames 760-900); ``--augment K`` (default 2) adds K crops per training object from
moved and rescaled boxes, half mirrored (a tracker's boxes are not the ground truth's), and is
never applied to the held-back crops. ``make weights`` runs it with its defaults to regenerate
the shipped weights (``src/granvid/recognize/grnet.pt``). ``--fine-tune-on real`` (or
``synthetic``) is the book's transfer learning: train on the other set first, then
``--fine-tune-epochs`` on this one at a tenth of the rate; ``--weights FILE`` starts from a
user's own weights. Writes ``weights.pt``, ``evaluation.json`` (accuracy, recall and
confusion per held-back sequence) and ``summary.json``.
"""

from __future__ import annotations

import argparse

from granvid.cli import command

HELD_BACK = ("synthetic */3", "OTB Crossing", "CDnet highway 760-900")


def held_back(source: str) -> bool:
    """Whether a crop's sequence is held back for testing (module docstring)."""
    return source.endswith("/3") or source in HELD_BACK[1:]


@command("train", "train the granulated recognizer of ch. 6 on CPU (needs the dl extra)")
def configure(p: argparse.ArgumentParser) -> None:
    from granvid.commands import _common as c

    c.add_output_args(p)
    p.add_argument("--data", metavar="DIR",
                   help="the real dev data (../shared/data layout); without it, synthetic crops "
                   "only")  # fmt: skip
    p.add_argument("--granules", default="spatio-color",
                   choices=("pixels", "windows", "quadtree", "spatio-color"),
                   help="the first layer's granulation (pixels: ungranulated)")  # fmt: skip
    p.add_argument("--arch", default="small", choices=("small", "alexnet"),
                   help="the network: small (3×3 first layer, the shipped one) or alexnet (the "
                   "book's 96 × 11×11 first layer)")  # fmt: skip
    p.add_argument("--aspect", action="store_true",
                   help="the network also takes each crop's box shape log(h/w) beside its pixels "
                   "(default: the image only, as the shipped weights)")  # fmt: skip
    p.add_argument("--people", action=argparse.BooleanOptionalAction, default=True,
                   help="the network's probabilities also weigh OpenCV's HOG people detector's "
                   "score of each box, as the shipped weights'; --no-people: the network alone, "
                   "as the book's")  # fmt: skip
    p.add_argument("--epochs", type=int, default=12, help="training epochs")
    p.add_argument("--lr", type=float, default=3e-3, help="Adam's learning rate")
    p.add_argument("--seed", type=int, default=0, help="random seed (same seed, same weights)")
    p.add_argument("--augment", type=int, default=2, metavar="K",
                   help="K more crops per object from moved, rescaled (half mirrored) boxes, "
                   "as a tracker's boxes are, and K more backgrounds per frame (default 2)",
                   )  # fmt: skip
    p.add_argument("--weights", metavar="FILE", help="start from these weights (granvid train's)")
    p.add_argument("--fine-tune-on", choices=("real", "synthetic"),
                   help="train on the other set, then fine-tune on this one")  # fmt: skip
    p.add_argument("--fine-tune-epochs", type=int, default=6, help="epochs of the fine-tuning")


def run(args: argparse.Namespace) -> int:
    import json
    import sys
    import time

    import numpy as np

    from granvid.commands import _common as c
    from granvid.errors import ParameterError
    from granvid.io.writers import write_summary
    from granvid.recognize import require_torch

    require_torch()
    from granvid.recognize.data import CLASSES, Crops, real_crops, synthetic_crops
    from granvid.recognize.network import GrNet, evaluate, load_weights, save_weights, train

    if args.epochs < 0 or args.fine_tune_epochs < 0 or not args.lr > 0 or args.augment < 0:
        raise ParameterError("--epochs, --fine-tune-epochs, --augment must be >= 0, --lr > 0")
    if args.fine_tune_on and not args.data:
        raise ParameterError("--fine-tune-on needs real crops: give --data DIR")
    import torch

    torch.set_num_threads(1)  # reproducible: the same seed gives the same weights
    t0 = time.perf_counter()
    if args.weights:  # before the crops: a wrong file is said at once
        model = load_weights(args.weights, args.granules)
        if args.aspect and not model.aspect:
            raise ParameterError(f"--aspect: {args.weights} holds an image-only network; "
                                 "train one with --aspect from scratch")  # fmt: skip
        if not args.people:
            model.people = None
        elif model.people is None:  # an image-only file: its evidence is fitted on these crops
            from granvid.recognize.people import PeopleEvidence

            model.people = PeopleEvidence()
    else:
        model = GrNet(args.granules, seed=args.seed, arch=args.arch, aspect=args.aspect,
                      people=args.people)  # fmt: skip
    out = c.output_folder(args)
    parts = [synthetic_crops(augment=args.augment)]
    if args.data:
        parts.append(real_crops(args.data, augment=args.augment))
    else:
        print("train: synthetic crops only (give --data DIR for the real dev sequences)",
              file=sys.stderr)  # fmt: skip
    crops = Crops.concat(parts)
    test = np.array([held_back(s) for s in crops.source.astype(str)])
    tr, te = crops.select(~test), crops.select(test & ~crops.augmented)
    log = lambda m: print(f"train: {m}", file=sys.stderr)  # noqa: E731
    synthetic = np.char.startswith(tr.source.astype(str), "synthetic")
    weights = out / "weights.pt"
    done = {"epochs": 0}

    def keep(_: int) -> None:  # each whole epoch's weights: an interrupt loses at most one
        done["epochs"] += 1
        save_weights(model, weights)

    base = {"command": "train", "source": args.data or "synthetic", "output": str(out),
            "granules": args.granules, "arch": model.arch, "aspect": model.aspect,
            "people": model.people is not None, "epochs": args.epochs,
            "seed": args.seed,
            "augment": args.augment, "train_crops": len(tr), "test_crops": len(te)}  # fmt: skip
    if model.people is not None:  # the score's law per class, from every training crop
        model.people.fit(tr.people, tr.y, len(CLASSES))
    try:
        if args.fine_tune_on:
            first = tr.select(synthetic if args.fine_tune_on == "real" else ~synthetic)
            second = tr.select(~synthetic if args.fine_tune_on == "real" else synthetic)
            losses = train(model, first, epochs=args.epochs, lr=args.lr, seed=args.seed,
                           log=log, on_epoch=keep)  # fmt: skip
            losses += train(model, second, epochs=args.fine_tune_epochs, lr=args.lr / 10,
                            seed=args.seed + 1, log=log, on_epoch=keep)  # fmt: skip
        else:
            losses = train(model, tr, epochs=args.epochs, lr=args.lr, seed=args.seed, log=log,
                           on_epoch=keep)  # fmt: skip
    except KeyboardInterrupt:
        files = {"weights": str(weights)} if weights.is_file() else {}
        seconds = round(time.perf_counter() - t0, 3)
        write_summary(out, {**base, "interrupted": True, "epochs_done": done["epochs"],
                            "seconds": seconds, "files": files})  # fmt: skip
        print(f"train: interrupted after {done['epochs']} epoch(s); weights of the last one in "
              f"{weights}" if files else "train: interrupted before the first epoch ended",
              file=sys.stderr)  # fmt: skip
        raise
    save_weights(model, weights)
    res = evaluate(model, te)
    res["by_source"] = {s: evaluate(model, te.select(te.source.astype(str) == s))
                        for s in sorted(set(te.source.astype(str)))}  # fmt: skip
    res["train_counts"], res["test_counts"], res["losses"] = tr.counts(), te.counts(), losses
    (out / "evaluation.json").write_text(json.dumps(res, indent=2) + "\n", encoding="utf-8")
    write_summary(out, {
        **base, "accuracy": res["accuracy"], "recall": res["recall"],
        "seconds": round(time.perf_counter() - t0, 3),
        "files": {"weights": str(weights), "evaluation": str(out / "evaluation.json")},
    })  # fmt: skip
    print(f"train: {len(tr)} crops, held-back accuracy {res['accuracy']:.3f} on {len(te)} "
          f"-> {weights}")  # fmt: skip
    return 0
