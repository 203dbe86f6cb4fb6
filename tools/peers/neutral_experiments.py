#!/usr/bin/python3
"""Experiments on the neutral network with the PyTorch peer (train_torch.py's inputs, towers and recipe), to find
what bounds its held-out accuracy before spending engine time on a recipe (models/README.md, "The neutral
network"). Each variant is trained from the same seed and scored on every held-out frame of --validation:
accuracy, recall of neutral and of expressive frames, the accuracy of the best threshold chosen afterwards on
the held-out frames themselves (what a bias alone could give), per held-out subject, and the miss rate per
strongest lower-face shape.

    /usr/bin/python3 tools/peers/neutral_experiments.py --dataset data/many2 --validation data/heldout2 \\
        --variants variants.json --out results.json

--variants is a JSON list of objects, each with a "name" and any of: epochs (3), stride (2), ids (the first N
training subjects only), lr0 / lr1 (0.005 / 0.0001), shift / angle / scale (the augmentation's geometry: 0.05 of
the field, 5 degrees, 1.05; shift 0 with angle 0 and scale 1 leaves only brightness, contrast and noise),
photometric (true), conv1 / conv2 / hidden (the shipped 16 / 16 / 192), large / small ([w, h]; the shipped
[40, 35] / [20, 18]), aux (weight of an auxiliary L2 loss on the 50 lower-face weights, from extra outputs of the
same network; 0: none). Finished variants in --out are not run again. Decoded frames are kept in --cache (about
14 KB a frame), so a second run starts in seconds. Same Debian packages as train_torch.py.
"""

import argparse
import csv
import json
import math
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import train_torch as tt  # noqa: E402


def load(folder, cache):
    path = os.path.join(cache, os.path.basename(os.path.normpath(folder)) + ".npz") if cache else None
    if path and os.path.exists(path):
        z = np.load(path)
        f = tt.Frames.__new__(tt.Frames)
        for k in z.files:
            setattr(f, k, z[k])
        f.count, f.channels = len(f.weights), f.fields.shape[1]
        return f
    f = tt.Frames(folder, "mouth")
    if path:
        np.savez(path + ".tmp.npz", fields=f.fields, weights=f.weights, neutral=f.neutral, first=f.first,
                 held_out=f.held_out)
        os.replace(path + ".tmp.npz", path)
    return f


def join(parts):
    """Several datasets' mouth frames as one, each frame's sequence start shifted with it."""
    out = parts[0]
    for q in parts[1:]:
        offset = len(out.weights)
        for k in ("fields", "weights", "neutral", "held_out"):
            setattr(out, k, np.concatenate([getattr(out, k), getattr(q, k)]))
        out.first = np.concatenate([out.first, q.first + offset])
    out.count = len(out.weights)
    return out


def run(v, train, val, names):
    torch.manual_seed(1)
    preset = tt.PRESETS["shipped"]
    config = {"preset": "shipped", "conv1_filters": v.get("conv1", preset["conv1"]),
              "conv2_filters": v.get("conv2", preset["conv2"]), "kernel": preset["kernel"], "pool": 2,
              "hidden": v.get("hidden", preset["hidden"]), "frame_offset": 3, "large": v.get("large", preset["large"]),
              "small": v.get("small", preset["small"]), "shared_towers": False, "conv_layers": 2, "temporal": True}
    key = json.dumps([config["large"], config["small"]])
    if getattr(train, "key", None) != key:  # the inputs at this variant's sizes
        inputs = tt.Inputs(train.fields.shape[2], train.fields.shape[3], config)
        for f in (train, val):
            tt.precompute(f, inputs)
            f.key = key
    stride = v.get("stride", 2)
    train_idx = np.nonzero(~train.held_out)[0]
    train_idx = train_idx[(train_idx - train.first[train_idx]) % stride == 0]
    if "ids" in v:  # one subject per sequence
        firsts = np.unique(train.first[~train.held_out])[: v["ids"]]
        train_idx = train_idx[np.isin(train.first[train_idx], firsts)]
    val_idx = np.nonzero(val.held_out)[0]
    aux = v.get("aux", 0.0)
    model = tt.FaceNetwork("neutral", config, train.channels, 1 + tt.LOWER_FACE if aux else 1)
    lr0, lr1 = v.get("lr0", 0.005), v.get("lr1", 0.0001)
    optimizer = torch.optim.Adagrad(model.parameters(), lr=lr0)
    loss_fn = torch.nn.BCEWithLogitsLoss()
    rng, g = np.random.default_rng(1), torch.Generator().manual_seed(1)
    epochs = v.get("epochs", 3)
    per_epoch = len(train_idx) // 64
    steps, step = per_epoch * epochs, 0
    ranges = {"shift": v.get("shift", 0.05), "angle": math.radians(v.get("angle", 5.0)), "scale": v.get("scale", 1.05),
              "photometric": v.get("photometric", True)}
    result = {"variant": v, "training_samples": int(len(train_idx)), "epochs": []}
    for epoch in range(epochs):
        order, start, total = rng.permutation(train_idx), time.time(), 0.0
        for b in range(0, per_epoch * 64, 64):
            lr = lr0 * (lr1 / lr0) ** (min(step, steps - 1) / max(steps - 1, 1))
            step += 1
            for group in optimizer.param_groups:
                group["lr"] = lr
            i = np.sort(order[b:b + 64])
            y = model(*tt.augment([train.large[i], train.small[i]], g, **ranges))
            loss = loss_fn(y[:, :1], tt.targets(train, "neutral", i))
            if aux:
                loss = loss + aux * torch.nn.functional.mse_loss(y[:, 1:], torch.from_numpy(train.weights[i, :50]))
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += float(loss)
        model.eval()
        with torch.no_grad():
            logits = torch.cat([model(val.large[val_idx[b:b + 512]], val.small[val_idx[b:b + 512]])
                                for b in range(0, len(val_idx), 512)])[:, 0].numpy()
        model.train()
        expressive, predicted = val.neutral[val_idx] < 0.5, logits > 0
        thresholds = np.quantile(logits, np.linspace(0.01, 0.99, 99))
        e = {"epoch": epoch + 1, "loss": total / per_epoch, "accuracy": float((predicted == expressive).mean()),
             "neutral_recall": float((~predicted[~expressive]).mean()),
             "expressive_recall": float(predicted[expressive].mean()),
             "best_threshold_accuracy": float(max(((logits > t) == expressive).mean() for t in thresholds)),
             "seconds": time.time() - start}
        result["epochs"].append(e)
        print(v["name"], json.dumps(e), flush=True)
    subjects = val.first[val_idx]
    result["per_subject"] = [
        {"first_frame": int(s), "accuracy": float((predicted[m] == expressive[m]).mean()),
         "neutral_recall": float((~predicted[m & ~expressive]).mean()),
         "expressive_recall": float(predicted[m & expressive].mean())}
        for s in np.unique(subjects) for m in [subjects == s]]
    weights = val.weights[val_idx, :tt.LOWER_FACE]
    strongest, strength = weights.argmax(1), weights.max(1)
    misses = {}
    for s in range(tt.LOWER_FACE):
        m = expressive & (strongest == s) & (strength >= 0.2)
        if m.sum() >= 20:
            misses[names[s]] = {"frames": int(m.sum()), "missed": float(1 - predicted[m].mean())}
    result["missed_by_strongest_shape"] = dict(sorted(misses.items(),
                                                      key=lambda kv: -kv[1]["frames"] * kv[1]["missed"]))
    print(v["name"], "per subject", json.dumps(result["per_subject"]), flush=True)
    return result


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dataset", required=True, help="training dataset folders, comma separated")
    p.add_argument("--validation", required=True, help="held-out dataset folder")
    p.add_argument("--variants", required=True, help="JSON file: a list of variants")
    p.add_argument("--out", required=True, help="results JSON (finished variants are kept)")
    p.add_argument("--cache", help="folder for the decoded frames")
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    with open(a.variants) as f:
        variants = json.load(f)
    if not isinstance(variants, list) or not all(isinstance(v, dict) and "name" in v for v in variants):
        tt.fail(f"{a.variants}: expected a JSON list of objects, each with a name")
    if a.cache:
        os.makedirs(a.cache, exist_ok=True)
    train = join([load(d, a.cache) for d in a.dataset.split(",")])
    val = load(a.validation, a.cache)
    with open(os.path.join(a.validation, "mouth", "labels.csv"), newline="") as f:
        names = [h.strip() for h in next(csv.reader(f))][2:-1]
    results = []
    if os.path.exists(a.out):
        with open(a.out) as f:
            results = json.load(f)
    done = {r["variant"]["name"] for r in results}
    for v in variants:
        if v["name"] in done:
            continue
        results.append(run(v, train, val, names))
        with open(a.out + ".tmp", "w") as f:
            json.dump(results, f, indent=1)
        os.replace(a.out + ".tmp", a.out)


if __name__ == "__main__":
    main()
