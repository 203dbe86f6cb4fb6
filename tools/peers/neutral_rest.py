#!/usr/bin/python3
"""The neutral network with the wearer's rest reference, with the PyTorch peer (train_torch.py's towers and
recipe): towers on frame t and on frame t minus a rest reference (models/README.md, "The neutral network's rest
reference"). Training pairs each frame with a labelled neutral frame of its sequence within --window frames, both
under the same augmentation (as train/samples.cpp does); held-out sequences are then run frame by frame with the
live rule of face/rest_reference.hpp (the reference starts on the sequence's first frame, moves toward each frame
called neutral by --rate, and restarts after --restart-after frames without a move), and against an oracle (the
last labelled neutral frame before t).

    /usr/bin/python3 tools/peers/neutral_rest.py --dataset data/many2 --validation data/heldout2 --out rest.json

Several held-out sets and rules can be scored from one training with --load (the weights --out's .pt holds).
Same Debian packages as train_torch.py.
"""

import argparse
import json
import os
import sys
import time

import numpy as np
import torch

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import neutral_experiments as ne  # noqa: E402
import train_torch as tt  # noqa: E402


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dataset", required=True, help="training dataset folder")
    p.add_argument("--validation", required=True, help="held-out dataset folder")
    p.add_argument("--out", required=True, help="results JSON; the weights go beside it as .pt")
    p.add_argument("--cache", help="folder for the decoded frames")
    p.add_argument("--load", help="weights of an earlier run: score only")
    p.add_argument("--epochs", type=int, default=3)
    p.add_argument("--window", type=int, default=300)
    p.add_argument("--jitter", type=float, default=0.0,
                   help="the reference moved apart from the frame by up to this many % of shift and scale, degrees")
    p.add_argument("--rate", type=float, action="append", help="rules to score (default 0.2)")
    p.add_argument("--restart-after", type=int, default=150)
    p.add_argument("--threads", type=int, default=2)
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    train, val = ne.load(a.dataset, a.cache), ne.load(a.validation, a.cache)
    preset = tt.PRESETS["shipped"]
    config = {"preset": "shipped", "conv1_filters": preset["conv1"], "conv2_filters": preset["conv2"],
              "kernel": preset["kernel"], "pool": 2, "hidden": preset["hidden"], "frame_offset": 3,
              "large": preset["large"], "small": preset["small"], "shared_towers": False, "conv_layers": 2,
              "temporal": True}
    inputs = tt.Inputs(train.fields.shape[2], train.fields.shape[3], config)
    for f in (train, val):
        tt.precompute(f, inputs)
    torch.manual_seed(1)
    model = tt.FaceNetwork("mouth", config, train.channels, 1)  # four towers: frame t and frame t - rest

    def net(large, small, rest_large, rest_small):
        return model(large, small, large - rest_large, small - rest_small)

    if a.load:
        model.load_state_dict(torch.load(a.load))
    else:
        optimizer = torch.optim.Adagrad(model.parameters(), lr=0.005)
        loss_fn = torch.nn.BCEWithLogitsLoss()
        rng, g = np.random.default_rng(1), torch.Generator().manual_seed(1)
        idx = np.nonzero(~train.held_out)[0]
        idx = idx[(idx - train.first[idx]) % 2 == 0]
        neutral = np.nonzero(train.neutral >= 0.5)[0]

        def reference(i):
            lo, hi = np.searchsorted(neutral, i - a.window), np.searchsorted(neutral, i + a.window + 1)
            near = neutral[lo:hi]
            near = near[(train.first[near] == train.first[i]) & (near != i)]
            return rng.choice(near if len(near) else neutral[train.first[neutral] == train.first[i]])

        per, step = len(idx) // 64, 0
        steps = per * a.epochs
        for epoch in range(a.epochs):
            order, start, total = rng.permutation(idx), time.time(), 0.0
            for b in range(0, per * 64, 64):
                for group in optimizer.param_groups:
                    group["lr"] = 0.005 * (0.0001 / 0.005) ** (min(step, steps - 1) / max(steps - 1, 1))
                step += 1
                i = np.sort(order[b:b + 64])
                r = np.array([reference(j) for j in i])
                x = tt.augment([train.large[i], train.small[i], train.large[r], train.small[r]], g)
                if a.jitter:
                    x[2:] = tt.augment(x[2:], g, 0.01 * a.jitter, np.radians(a.jitter), 1 + 0.01 * a.jitter, False)
                loss = loss_fn(net(*x), tt.targets(train, "neutral", i))
                optimizer.zero_grad()
                loss.backward()
                optimizer.step()
                total += float(loss)
            print(json.dumps({"epoch": epoch + 1, "loss": total / per, "seconds": time.time() - start}), flush=True)
        torch.save(model.state_dict(), os.path.splitext(a.out)[0] + ".pt")
    model.eval()
    vi = np.nonzero(val.held_out)[0]
    expressive = val.neutral[vi] < 0.5
    results = []

    def report(name, logits):
        called = logits > 0
        subjects = val.first[vi]
        r = {"rule": name, "accuracy": float((called == expressive).mean()),
             "neutral_recall": float((~called[~expressive]).mean()),
             "expressive_recall": float(called[expressive].mean()),
             "per_subject": [float((called[m] == expressive[m]).mean())
                             for s in np.unique(subjects) for m in [subjects == s]]}
        print(json.dumps(r), flush=True)
        results.append(r)

    with torch.no_grad():
        neutral = np.nonzero(val.neutral >= 0.5)[0]
        last = []
        for i in vi:
            k = np.searchsorted(neutral, i) - 1
            if k < 0 or val.first[neutral[k]] != val.first[i]:
                k = np.searchsorted(neutral, val.first[i])
            last.append(neutral[min(k, len(neutral) - 1)])
        last = np.array(last)
        report("oracle: the last labelled neutral frame",
               torch.cat([net(val.large[vi[b:b + 512]], val.small[vi[b:b + 512]], val.large[last[b:b + 512]],
                              val.small[last[b:b + 512]]) for b in range(0, len(vi), 512)])[:, 0].numpy())
        # The live rule, the held-out sequences side by side, frame by frame.
        large, small = val.large[vi], val.small[vi]
        sequences = [np.nonzero(val.first[vi] == s)[0] for s in np.unique(val.first[vi])]
        starts, lengths = np.array([q[0] for q in sequences]), np.array([len(q) for q in sequences])
        for rate in a.rate or [0.2]:
            out = np.empty(len(vi), np.float32)
            ref_large, ref_small = large[starts].clone(), small[starts].clone()
            still = np.zeros(len(sequences))
            for f in range(lengths.max()):
                live = f < lengths
                j = starts + np.minimum(f, lengths - 1)
                z = net(large[j], small[j], ref_large, ref_small)[:, 0].numpy()
                out[j[live]] = z[live]
                move = torch.from_numpy(((z < 0) & live).astype(np.float32) * rate).view(-1, 1, 1, 1)
                ref_large += move * (large[j] - ref_large)
                ref_small += move * (small[j] - ref_small)
                still = np.where(z < 0, 0, still + 1)
                restart = (still >= a.restart_after) & live
                if restart.any():  # the next frame starts the reference again
                    nxt = starts + np.minimum(f + 1, lengths - 1)
                    m = torch.from_numpy(restart.astype(np.float32)).view(-1, 1, 1, 1)
                    ref_large += m * (large[nxt] - ref_large)
                    ref_small += m * (small[nxt] - ref_small)
                    still[restart] = 0
            report(f"running mean, rate {rate}, restart after {a.restart_after}", out)
    with open(a.out, "w") as f:
        json.dump(results, f, indent=1)


if __name__ == "__main__":
    main()
