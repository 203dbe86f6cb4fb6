#!/usr/bin/python3
"""PyTorch peer of `vkface train`: the same networks, inputs and recipe on the CPU, for comparing held-out error
and time per epoch (issue 22), and an ONNX export that `vkface eval` reads like the engine's own models.

Run with Debian's Python, not a virtual environment's:

    nice -n 19 /usr/bin/python3 tools/peers/train_torch.py --dataset /work/data/train \
        --validation /work/data/heldout --network mouth --preset small --epochs 3 --output /tmp/mouth.onnx

Debian packages it needs (optional tools, so not in scripts/setup.sh): python3-torch, python3-numpy,
python3-pil (PNG decoding). No onnx package is needed: the export's metadata is appended to the protobuf here.

What it reproduces:
  - inputs (CONTRACT.md): each stored frame's camera field (dataset.json "field", 80x60 at 8,6) resized to the
    network's large (65x58) and small (33x29) inputs, value / 255. The resize is the engine's antialiased one,
    written from its definition (tests/support/cpu_reference.cpp, which ops::Preprocess is tested against):
    per axis a triangle of half-width max(scale, 1) centred at (o + 0.5) * scale - 0.5, renormalised over the
    taps inside the crop. So inputs agree with the engine's to float32 rounding (about 1e-6), not just to a
    resampling library's approximation. Expression networks' second input is the frame k earlier in the same
    sequence (the sequence's first frame where there is none), as synth::Dataset::previous gives it.
  - architecture (face/networks.hpp): per input a tower conv kxk -> ReLU -> maxpool -> conv kxk -> ReLU ->
    flatten, towers concatenated in the order frame_t.large, frame_t.small, frame_tk.large, frame_tk.small, then
    FC hidden -> ReLU -> FC hidden -> ReLU -> FC outputs; He-uniform weights and PyTorch's default biases, as
    face::buildNetwork draws them (not the same numbers: another generator). Shared towers are not offered.
  - targets (CONTRACT.md): mouth = the first 50 label columns (the rig's lower face, rig order), eye = the
    last 7, neutral = 1 - the labels' neutral column (the logit that the mouth is expressive).
  - recipe (train/trainer.hpp): AdaGrad, mini-batches of 64 shuffled each epoch (the last partial batch left
    out), the learning rate from --lr-start to --lr-end geometrically over all the steps (ops::learningRateAt),
    L2 loss (MSELoss) for expression networks and the logistic loss (BCEWithLogitsLoss) for the neutral
    network. Augmentation with --augment on (see augment()); off by default.
  - configurations: --preset paper|small, overridden by --conv1 --conv2 --hidden --frame-offset, and the
    ablations' --conv-layers 1|2|3 and --current-frame-only (the metadata's conv_layers and temporal).
Prints the time of each epoch's training pass (wall clock, and the process's CPU time, which a shared machine
disturbs less) and the held-out mean absolute error (neutral: accuracy) after it. The network inputs of every
frame are built once before training (a frame's t-k input is another frame's t input), so epochs time the
forward pass, the loss, the backward pass and AdaGrad. On a machine whose cores are already busy, --threads 2
(the default, as the issue's figures) spins: a small network's batch took 0.2 - 0.5 s of CPU with 2 threads
against 0.05 s with 1 (same results), so time there with --threads 1 as well.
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
from PIL import Image

PRESETS = {  # face/networks.cpp paperConfig() and smallConfig()
    "paper": dict(conv1=32, conv2=32, hidden=1000, kernel=6, large=[65, 58], small=[33, 29]),
    "small": dict(conv1=4, conv2=6, hidden=48, kernel=6, large=[65, 58], small=[33, 29]),
    "shipped": dict(conv1=16, conv2=16, hidden=192, kernel=5, large=[40, 35], small=[20, 18]),
}
LOWER_FACE = 50  # rig::kLowerFaceCount
SHAPES = 57  # rig::kShapeCount


def fail(message):
    print(f"train_torch.py: error: {message}", file=sys.stderr)
    sys.exit(1)


def resize_matrix(crop, out):
    """out x crop weights of the engine's antialiased resize along one axis (the crop starts at 0 here)."""
    scale = crop / out
    m = np.zeros((out, crop), dtype=np.float64)
    # Where this axis does not shrink but the other does, the engine still filters it with a triangle (of
    # half-width 1), which is the bilinear weights away from the edges.
    support = max(scale, 1.0)
    for o in range(out):
        center = (o + 0.5) * scale - 0.5
        i = np.arange(crop)
        w = np.maximum(0.0, 1.0 - np.abs(i - center) / support)
        m[o] = w / w.sum()
    return m


class Frames:
    """One camera of a dataset: the stored fields as uint8 [N, C, H, W], labels, sequences."""

    def __init__(self, folder, camera, limit=0):
        with open(os.path.join(folder, "dataset.json")) as f:
            d = json.load(f)
        if not d.get("complete"):
            fail(f"{folder}/dataset.json says the dataset is not complete")
        if camera not in d["cameras"]:
            fail(f"the dataset {folder} has no {camera} camera")
        cam = d["cameras"][camera]
        self.channels = cam["channels"]
        fx, fy, fw, fh = (cam["field"][k] for k in ("x", "y", "width", "height"))
        with open(os.path.join(folder, camera, "labels.csv"), newline="") as f:
            rows = list(csv.reader(f))
        header = [h.strip() for h in rows[0]]
        if len(header) != SHAPES + 3 or header[0] != "frame" or header[-1] != "neutral":
            fail(f"{folder}/{camera}/labels.csv: expected frame,time,<the rig's 57 shapes>,neutral")
        self.shape_names = header[2:-1]
        values = np.array([[float(v) for v in r] for r in rows[1:] if r], dtype=np.float32)
        self.weights = values[:, 2:-1]
        self.neutral = values[:, -1]
        n = len(values)
        # The first frame of each frame's sequence, for the frame k earlier.
        self.first = np.zeros(n, dtype=np.int64)
        self.held_out = np.zeros(n, dtype=bool)
        for s in d["sequences"]:
            a, c = s[camera]["first"], s[camera]["frames"]
            self.first[a:a + c] = a
            self.held_out[a:a + c] = s["heldOut"]
        self.count = n if not limit else min(n, limit)  # frames decoded: [0, count)
        self.fields = np.zeros((self.count, self.channels, fh, fw), dtype=np.uint8)
        start = time.time()
        for i in range(self.count):
            img = np.asarray(Image.open(os.path.join(folder, camera, f"{i:06d}.png")))
            if img.ndim == 2:
                img = img[:, :, None]
            self.fields[i] = img[fy:fy + fh, fx:fx + fw].transpose(2, 0, 1)
        print(f"read {folder}/{camera}: {self.count} of {n} frames in {time.time() - start:.1f} s", flush=True)

    def previous(self, idx, k):
        return np.maximum(idx - k, self.first[idx])


class Inputs(torch.nn.Module):
    """uint8 fields [B, C, 60, 80] -> the large and small network inputs, value / 255."""

    def __init__(self, field_h, field_w, c):
        super().__init__()
        for name, (w, h) in (("large", (c["large"][0], c["large"][1])), ("small", (c["small"][0], c["small"][1]))):
            self.register_buffer(f"{name}_y", torch.tensor(resize_matrix(field_h, h), dtype=torch.float32))
            self.register_buffer(f"{name}_x", torch.tensor(resize_matrix(field_w, w), dtype=torch.float32))

    def forward(self, fields):
        x = fields.float() / 255.0
        return [torch.matmul(getattr(self, f"{s}_y"), torch.matmul(x, getattr(self, f"{s}_x").T))
                for s in ("large", "small")]


def precompute(frames, inputs):
    """Every decoded frame's large and small inputs, once: frame t-k's inputs are another frame's."""
    start = time.time()
    large, small = [], []
    with torch.no_grad():
        for b in range(0, frames.count, 512):
            l, s = inputs(torch.from_numpy(frames.fields[b:b + 512]))
            large.append(l)
            small.append(s)
    frames.large, frames.small = torch.cat(large), torch.cat(small)
    print(f"built the network inputs of {frames.count} frames in {time.time() - start:.1f} s", flush=True)


class Tower(torch.nn.Module):
    """conv1 -> ReLU -> pool [-> conv2 -> ReLU [-> conv3 -> ReLU]] -> flatten; conv3 has conv2_filters."""

    def __init__(self, channels, c):
        super().__init__()
        widths = [channels, c["conv1_filters"]] + [c["conv2_filters"]] * (c["conv_layers"] - 1)
        self.convs = torch.nn.ModuleList(torch.nn.Conv2d(widths[i], widths[i + 1], c["kernel"])
                                         for i in range(c["conv_layers"]))
        self.pool = torch.nn.MaxPool2d(c["pool"], c["pool"])

    def forward(self, x):
        for i, conv in enumerate(self.convs):
            x = torch.relu(conv(x))
            if i == 0:
                x = self.pool(x)
        return x.flatten(1)


class FaceNetwork(torch.nn.Module):
    def __init__(self, kind, c, channels, outputs):
        super().__init__()
        frames = 2 if kind != "neutral" and c["temporal"] else 1
        self.towers = torch.nn.ModuleList([Tower(channels, c) for _ in range(2 * frames)])
        with torch.no_grad():
            features = sum(t(torch.zeros(1, channels, *(c[s][1], c[s][0]))).shape[1]
                           for t, s in zip(self.towers, ["large", "small"] * frames))
        self.fc1 = torch.nn.Linear(features, c["hidden"])
        self.fc2 = torch.nn.Linear(c["hidden"], c["hidden"])
        self.fc3 = torch.nn.Linear(c["hidden"], outputs)
        for m in self.modules():  # He-uniform weights; biases keep PyTorch's U(+-1/sqrt(fan_in)), as buildNetwork
            if isinstance(m, (torch.nn.Conv2d, torch.nn.Linear)):
                fan_in = m.weight[0].numel()
                torch.nn.init.uniform_(m.weight, -math.sqrt(6.0 / fan_in), math.sqrt(6.0 / fan_in))

    def forward(self, *inputs):  # frame_t.large, frame_t.small[, frame_tk.large, frame_tk.small]
        x = torch.cat([t(i) for t, i in zip(self.towers, inputs)], dim=1)
        return self.fc3(torch.relu(self.fc2(torch.relu(self.fc1(x)))))


def targets(frames, kind, idx):
    if kind == "mouth":
        return torch.from_numpy(frames.weights[idx, :LOWER_FACE])
    if kind == "eye":
        return torch.from_numpy(frames.weights[idx, LOWER_FACE:])
    return torch.from_numpy(1.0 - frames.neutral[idx]).unsqueeze(1)


def network_inputs(frames, kind, config, idx):
    t = [frames.large[idx], frames.small[idx]]
    if kind == "neutral" or not config["temporal"]:
        return t
    k = config["frame_offset"]
    p = frames.previous(idx, k)
    return t + [frames.large[p], frames.small[p]]


def augment(inputs, generator, shift=0.05, angle=0.0873, scale=1.05, photometric=True):
    """The paper's augmentation as `vkface train --augment on` draws it (engine/ops/augment.hpp's AugmentRanges):
    per sample a shift of up to 5% of the field, a rotation of up to 5 degrees, a scale in [1/1.05, 1.05]
    (uniform in its logarithm), brightness +-0.06, contrast in [0.85, 1.15], Gaussian noise of a standard
    deviation up to 0.02; never a mirror. The frames of one sample share the geometry and photometry. Applied
    to the resampled inputs with the edge repeated, where the engine resamples the stored frame with its
    margin: the same distribution of images, not the same pixels. The geometry's ranges are parameters (shift as a
    fraction of the field, angle in radians, scale as a factor) for tools/peers/neutral_experiments.py; without
    photometric, brightness, contrast and noise are left out."""
    n = inputs[0].shape[0]

    def uniform(lo, hi):
        return torch.rand(n, generator=generator) * (hi - lo) + lo
    shift = uniform(-shift, shift), uniform(-shift, shift)
    angle = uniform(-angle, angle)
    scale = torch.exp(uniform(-math.log(scale), math.log(scale)))
    brightness, contrast = uniform(-0.06, 0.06), uniform(0.85, 1.15)
    noise = uniform(0.0, 0.02)
    cos, sin = torch.cos(angle) * scale, torch.sin(angle) * scale
    theta = torch.stack([torch.stack([cos, -sin, 2 * shift[0]], 1), torch.stack([sin, cos, 2 * shift[1]], 1)], 1)
    out = []
    for x in inputs:
        grid = torch.nn.functional.affine_grid(theta, list(x.shape), align_corners=False)
        y = torch.nn.functional.grid_sample(x, grid, mode="bilinear", padding_mode="border", align_corners=False)
        if photometric:
            y = (y - 0.5) * contrast.view(n, 1, 1, 1) + 0.5 + brightness.view(n, 1, 1, 1)
            y = y + noise.view(n, 1, 1, 1) * torch.randn(y.shape, generator=generator)
        out.append(y.clamp(0.0, 1.0))
    return out


def evaluate(model, frames, kind, config, idx):
    """Held-out accuracy (neutral) or the mean absolute error, raw and with outputs clamped to [0, 1]."""
    model.eval()
    errors, clamped, correct = [], [], 0
    with torch.no_grad():
        for b in range(0, len(idx), 256):
            i = idx[b:b + 256]
            y = model(*network_inputs(frames, kind, config, i))
            t = targets(frames, kind, i)
            if kind == "neutral":
                correct += int(((y > 0).float() == (t >= 0.5).float()).sum())
            else:
                errors.append((y - t).abs().mean(dim=1))
                clamped.append((y.clamp(0, 1) - t).abs().mean(dim=1))
    model.train()
    if kind == "neutral":
        return correct / len(idx), None
    return float(torch.cat(errors).mean()), float(torch.cat(clamped).mean())


def protobuf_string(field, data):
    def varint(v):
        out = b""
        while True:
            byte = v & 0x7F
            v >>= 7
            out += bytes([byte | (0x80 if v else 0)])
            if not v:
                return out
    return varint(field << 3 | 2) + varint(len(data)) + data


def export(model, kind, config, shape_names, channels, path):
    frames = ["frame_t"] if kind == "neutral" or not config["temporal"] else ["frame_t", "frame_tk"]
    names = [f"{f}.{s}" for f in frames for s in ("large", "small")]
    dummy = [torch.zeros(1, channels, *(config[n.split(".")[1]][1], config[n.split(".")[1]][0])) for n in names]
    output = "expressive_logit" if kind == "neutral" else "weights"
    tmp = path + ".tmp"
    model.eval()
    torch.onnx.export(model, tuple(dummy), tmp, input_names=names, output_names=[output], opset_version=13,
                      dynamic_axes={n: {0: "batch"} for n in names + [output]})
    outputs = {"mouth": shape_names[:LOWER_FACE], "eye": shape_names[LOWER_FACE:], "neutral": ["expressive"]}[kind]
    metadata = {"vkface.output_names": ",".join(outputs), "vkface.network": kind,
                "vkface.config": json.dumps(config, separators=(",", ":"))}
    # ModelProto.metadata_props is field 14 (StringStringEntryProto: key 1, value 2); a serialized message
    # with fields appended parses as the message with those fields added.
    with open(tmp, "ab") as f:
        for key, value in metadata.items():
            f.write(protobuf_string(14, protobuf_string(1, key.encode()) + protobuf_string(2, value.encode())))
    os.replace(tmp, path)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dataset", required=True, help="training dataset folder (its training identities)")
    p.add_argument("--validation", help="held-out dataset folder (default: --dataset's held-out identities)")
    p.add_argument("--network", choices=["mouth", "neutral", "eye"], default="mouth")
    p.add_argument("--preset", choices=sorted(PRESETS), default="small")
    p.add_argument("--conv1", type=int)
    p.add_argument("--conv2", type=int)
    p.add_argument("--hidden", type=int)
    p.add_argument("--frame-offset", type=int, default=3)
    p.add_argument("--conv-layers", type=int, choices=[1, 2, 3], default=2, help="convolutions per tower")
    p.add_argument("--current-frame-only", action="store_true", help="expression networks without frame t-k")
    p.add_argument("--kernel", type=int, help="default: the preset's")
    p.add_argument("--pool", type=int, default=2)
    p.add_argument("--epochs", type=int, default=5)
    p.add_argument("--batch", type=int, default=64)
    p.add_argument("--lr-start", type=float, default=0.01)
    p.add_argument("--lr-end", type=float, default=0.0001)
    p.add_argument("--stride", type=int, default=1, help="train on every n-th frame of each sequence")
    p.add_argument("--augment", choices=["on", "off"], default="off",
                   help="the paper's augmentation (as vkface train's, on the resampled inputs)")
    p.add_argument("--optimizer", choices=["adagrad", "adam"], default="adagrad",
                   help="adagrad is the paper's recipe; adam is a diagnostic (does the data teach anything?)")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--max-frames", type=int, default=0, help="use at most this many training frames (0: all)")
    p.add_argument("--output", help="write the trained network as ONNX here")
    p.add_argument("--json", help="write the per-epoch figures here")
    a = p.parse_args()
    for out in (a.output, a.json):  # refused now, not after the training
        if out and not os.path.isdir(os.path.dirname(os.path.abspath(out))):
            fail(f"{out}: its folder does not exist")
    torch.set_num_threads(a.threads)
    torch.manual_seed(a.seed)
    preset = PRESETS[a.preset]
    config = {"preset": a.preset, "conv1_filters": a.conv1 or preset["conv1"], "conv2_filters": a.conv2 or preset["conv2"],
              "kernel": a.kernel or preset["kernel"], "pool": a.pool, "hidden": a.hidden or preset["hidden"], "frame_offset": a.frame_offset,
              "large": preset["large"], "small": preset["small"], "shared_towers": False, "conv_layers": a.conv_layers,
              "temporal": not a.current_frame_only}
    camera = "eye" if a.network == "eye" else "mouth"
    if a.max_frames and not a.validation:
        fail("--max-frames needs --validation (the held-out frames of --dataset may lie past the limit)")
    train = Frames(a.dataset, camera, a.max_frames)
    val = Frames(a.validation, camera) if a.validation else train
    train_idx = np.nonzero(~train.held_out[:train.count])[0]
    train_idx = train_idx[(train_idx - train.first[train_idx]) % a.stride == 0]  # as vkface train --stride
    val_idx = np.nonzero(val.held_out[:val.count])[0]
    if len(train_idx) == 0 or len(val_idx) == 0:
        fail("need training frames in --dataset and held-out frames in --validation (or --dataset)")
    inputs = Inputs(train.fields.shape[2], train.fields.shape[3], config)
    for f in (train, val) if val is not train else (train,):
        precompute(f, inputs)
        f.fields = None
    outputs = {"mouth": LOWER_FACE, "eye": SHAPES - LOWER_FACE, "neutral": 1}[a.network]
    model = FaceNetwork(a.network, config, train.channels, outputs)
    optimizer = (torch.optim.Adam if a.optimizer == "adam" else torch.optim.Adagrad)(model.parameters(), lr=a.lr_start)
    loss_fn = torch.nn.BCEWithLogitsLoss() if a.network == "neutral" else torch.nn.MSELoss()
    rng = np.random.default_rng(a.seed)
    generator = torch.Generator().manual_seed(a.seed)
    figure = "accuracy" if a.network == "neutral" else "MAE"
    print(f"{a.network} network, {json.dumps(config)}: {len(train_idx)} training frames, {len(val_idx)} held-out "
          f"frames, batch {a.batch}, {torch.get_num_threads()} threads, torch {torch.__version__}", flush=True)
    log = []
    per_epoch = len(train_idx) // a.batch  # the last partial batch of each epoch is left out, as vkface train does
    if per_epoch == 0:
        fail(f"fewer training frames ({len(train_idx)}) than one batch ({a.batch})")
    steps = per_epoch * a.epochs
    step = 0
    for epoch in range(a.epochs):
        order = rng.permutation(train_idx)
        start, cpu, total, batches = time.time(), time.process_time(), 0.0, 0
        for b in range(0, per_epoch * a.batch, a.batch):
            # ops::learningRateAt: geometric from the first rate to the last over all the steps.
            lr = a.lr_start * (a.lr_end / a.lr_start) ** (min(step, steps - 1) / max(steps - 1, 1))
            for g in optimizer.param_groups:
                g["lr"] = lr
            step += 1
            i = np.sort(order[b:b + a.batch])
            x = network_inputs(train, a.network, config, i)
            if a.augment == "on":
                x = augment(x, generator)
            loss = loss_fn(model(*x), targets(train, a.network, i))
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += float(loss)
            batches += 1
        seconds, cpu = time.time() - start, time.process_time() - cpu
        held_out, clamped = evaluate(model, val, a.network, config, val_idx)
        log.append({"epoch": epoch + 1, "lr": lr, "loss": total / batches, "seconds": seconds, "cpu_seconds": cpu,
                    "seconds_per_batch": seconds / batches, "held_out": held_out, "held_out_clamped": clamped})
        shown = f"held-out {figure} {held_out:.4f}" + (f" (clamped to [0, 1]: {clamped:.4f})" if clamped is not None else "")
        print(f"epoch {epoch + 1}/{a.epochs}: lr {lr:.5f}, loss {total / batches:.5f}, {seconds:.1f} s "
              f"({seconds / batches:.3f} s per batch of {a.batch}; CPU time {cpu:.1f} s), {shown}", flush=True)
    if a.output:
        export(model, a.network, config, train.shape_names, train.channels, a.output)
        print(f"wrote {a.output}")
    if a.json:
        with open(a.json + ".tmp", "w") as f:
            json.dump({"network": a.network, "config": config, "torch": torch.__version__,
                       "threads": torch.get_num_threads(), "epochs": log}, f, indent=2)
        os.replace(a.json + ".tmp", a.json)


if __name__ == "__main__":
    main()
