#!/usr/bin/python3
"""The paper's evaluations (Figures 13, 14 and 15, Table 1) as one table of measured numbers: each variant of the
mouth network trained with `vkface train` on the same data, seed and recipe, then evaluated with `vkface eval`
on the same held-out identities.

    scripts/ablations.py --dataset data/train --validation data/heldout --out ablations/ \\
        --epochs 6 --stride 3 --learning-rate 0.003,0.00003

Variants (all in the shipped configuration unless --config says otherwise):
  base             frames t and t-3, two convolutions per tower, every frame of the script
  current-only     frame t alone (Figure 13: the temporal input should win on fast shapes, the tongue)
  conv1-3          one, two and three convolutions per tower (Figure 15), all three with the inputs of
                   --conv-inputs (the shipped small input, 20x18, is too small for three convolutions of 5x5)
  expressions      trained on expression and neutral frames only (Table 1)
  sentences        trained on sentence and neutral frames only (Table 1)
Labels carried by audio alignment against true labels (`--label-transfer N`, the paper's Section 4): N + 1
training subjects each speak the same --sentences in the same order (`vkface synth --session --sentences-only`);
the first is the reference, whose true labels stand for the animators'; every other subject's labels are carried
from the reference's by aligning their voices (`vkface align`); the mouth network is then trained once on the N
sessions with their true labels and once with the carried ones (`vkface dataset from-session`, `vkface train
--dataset A,B,...`), with the same recipe, and both are evaluated like the rest.
Figure 14 (with and without the neutral network and the gate) comes from the base mouth network with a
neutral network trained alongside it (`--neutral`), evaluated together: the error on neutral frames gated and
not. Every training keeps its log and checkpoint in --out, and a variant whose model exists is not trained again,
so an interrupted run continues where it stopped (delete a variant's folder to redo it).
Writes --out/ablations.json and --out/ablations.md (the table), and prints the table.
"""

import argparse
import json
import os
import subprocess
import sys

VARIANTS = [
    ("base", "t and t-3, 2 conv, all frames", []),
    ("current-only", "frame t only (Fig. 13)", ["--current-frame-only"]),
    ("conv1", "1 conv per tower (Fig. 15)", ["--conv-layers", "1"]),
    ("conv2", "2 conv per tower (Fig. 15)", ["--conv-layers", "2"]),
    ("conv3", "3 conv per tower (Fig. 15)", ["--conv-layers", "3"]),
    ("expressions", "expressions only (Table 1)", ["--segments", "expression,eye-expression,neutral"]),
    ("sentences", "sentences only (Table 1)", ["--segments", "sentence,neutral"]),
]


def fail(message):
    print(f"ablations.py: error: {message}", file=sys.stderr)
    sys.exit(1)


class VariantFailed(Exception):
    pass


def run(command, log):
    print("$ " + " ".join(command), flush=True)
    with open(log, "a") as f:
        f.write("$ " + " ".join(command) + "\n")
        f.flush()
        code = subprocess.call(command, stdout=f, stderr=subprocess.STDOUT)
    if code != 0:
        with open(log) as f:  # the command's own message: its last error line
            lines = f.read().strip().splitlines()
            last = next((line for line in reversed(lines) if "error:" in line), lines[-1] if lines else "")
        raise VariantFailed(f"{command[1]} exited with {code} ({last}): see {log}")


def train(a, folder, network, extra, dataset=None):
    model = os.path.join(folder, f"{network}.onnx")
    if os.path.exists(model):
        return model
    command = [a.vkface, "train", "--dataset", dataset or a.dataset, "--validation", a.validation, "--network", network,
               "-o", model, "--config", a.config, "--epochs", str(a.epochs), "--seed", str(a.seed),
               "--learning-rate", a.learning_rate, "--stride", str(a.stride),
               "--validation-stride", str(a.validation_stride), "--checkpoint", model + ".checkpoint"] + extra
    if "--conv-layers" in extra and a.conv_inputs:  # Figure 15's rows compare like with like
        command += ["--inputs", a.conv_inputs]
    if os.path.isdir(model + ".checkpoint"):  # an interrupted training goes on
        command += ["--resume", model + ".checkpoint"]
    run(command, os.path.join(folder, f"train-{network}.log"))
    return model


def label_transfer(a):
    """Builds the sessions and their two datasets each; returns the (true, aligned) dataset lists."""
    root = os.path.join(a.out, "label-transfer")
    os.makedirs(root, exist_ok=True)
    log = os.path.join(root, "prepare.log")
    common = ["--sentences-only", "--sentences", str(a.sentences), "--cameras", "mouth", "--quiet"]
    reference = os.path.join(root, "reference")
    if not os.path.isfile(os.path.join(reference, "truth.csv")):
        run([a.vkface, "synth", "--session", reference, "--first", "0", "--force"] + common, log)
    true_sets, aligned_sets = [], []
    for i in range(1, a.label_transfer + 1):
        session = os.path.join(root, f"subject{i}")
        if not os.path.isfile(os.path.join(session, "truth.csv")):
            run([a.vkface, "synth", "--session", session, "--first", str(i), "--force"] + common, log)
        carried = os.path.join(root, f"subject{i}-aligned.csv")
        if not os.path.isfile(carried):
            run([a.vkface, "align", "--reference", os.path.join(reference, "voice.wav"), "--reference-labels",
                 os.path.join(reference, "truth.csv"), "--subject", os.path.join(session, "voice.wav"), "--fps", "30",
                 "--out", carried], log)
        for labels, sets, name in ((os.path.join(session, "truth.csv"), true_sets, "true"),
                                   (carried, aligned_sets, "aligned")):
            folder = os.path.join(root, f"subject{i}-{name}")
            if not os.path.isfile(os.path.join(folder, "dataset.json")):
                run([a.vkface, "dataset", "from-session", session, "--labels", labels, "-o", folder], log)
            sets.append(folder)
    return true_sets, aligned_sets


def evaluate(a, folder, model, networks):
    out = os.path.join(folder, "eval.json")
    command = [a.vkface, "eval", "--model", model, "--dataset", a.validation, "--json", out,
               "--max-frames", str(a.eval_frames)]
    if os.path.isdir(model):
        command += ["--networks", networks]
    run(command, os.path.join(folder, "eval.log"))
    with open(out) as f:
        return json.load(f)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--dataset", required=True, help="the training dataset (vkface synth)")
    p.add_argument("--validation", required=True, help="the held-out dataset every variant is evaluated on")
    p.add_argument("--out", required=True, help="folder for the variants' models, logs and the table")
    p.add_argument("--vkface", default="build/tools/vkface")
    p.add_argument("--config", default="shipped")
    p.add_argument("--epochs", type=int, default=6)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--stride", type=int, default=3)
    p.add_argument("--validation-stride", type=int, default=16)
    p.add_argument("--learning-rate", default="0.003,0.00003")
    p.add_argument("--eval-frames", type=int, default=6000,
                   help="held-out frames per camera evaluated, evenly spaced (0: all)")
    p.add_argument("--variants", default=",".join(v[0] for v in VARIANTS), help="which variants, comma separated")
    p.add_argument("--conv-inputs", default=None,
                   help="large and small input sizes of Figure 15's rows, WxH,WxH (default: 40x35,22x22 in the "
                        "shipped configuration, the configuration's own otherwise)")
    p.add_argument("--neutral", action="store_true", help="also train the neutral network for Figure 14")
    p.add_argument("--label-transfer", type=int, default=0, metavar="N",
                   help="also train on N subjects' sessions with true and with audio-aligned labels")
    p.add_argument("--sentences", type=int, default=10, help="sentences each label-transfer subject speaks")
    a = p.parse_args()
    if a.conv_inputs is None and a.config == "shipped":
        a.conv_inputs = "40x35,22x22"
    wanted = [v for v in a.variants.split(",") if v]
    unknown = [v for v in wanted if v not in [name for name, _, _ in VARIANTS]]
    if unknown:
        fail(f"unknown variants {unknown}: choose from {[name for name, _, _ in VARIANTS]}")
    for path in (a.dataset, a.validation):
        if not os.path.isfile(os.path.join(path, "dataset.json")):
            fail(f"{path} is not a dataset folder (no dataset.json): make one with vkface synth")
    if not os.access(a.vkface, os.X_OK):
        fail(f"{a.vkface} is not the vkface program: build it, or give --vkface")
    os.makedirs(a.out, exist_ok=True)

    rows, failed = [], []
    runs = [(name, what, extra, None) for name, what, extra in VARIANTS if name in wanted]
    if a.label_transfer:
        try:
            true_sets, aligned_sets = label_transfer(a)
            runs += [("true-labels", f"{a.label_transfer} sessions, true labels", [], ",".join(true_sets)),
                     ("aligned-labels", f"{a.label_transfer} sessions, labels carried by audio alignment", [],
                      ",".join(aligned_sets))]
        except VariantFailed as failure:
            print(f"ablations.py: label transfer: {failure}", file=sys.stderr)
            failed.append(("label-transfer", "sessions with true and aligned labels", str(failure)))
    for name, what, extra, dataset in runs:
        folder = os.path.join(a.out, name)
        os.makedirs(folder, exist_ok=True)
        try:  # a variant the configuration cannot hold (three convolutions of a small input) is reported
            mouth = train(a, folder, "mouth", extra, dataset)
            networks = "mouth"
            model = mouth
            if name == "base" and a.neutral:
                train(a, folder, "neutral", [])
                networks, model = "mouth,neutral", folder
            e = evaluate(a, folder, model, networks)
        except VariantFailed as failure:
            print(f"ablations.py: {name}: {failure}", file=sys.stderr)
            failed.append((name, what, str(failure)))
            continue
        m = e["mouth"]
        row = {"variant": name, "what": what, "frames": m["frames"], "mae_clamped": m["mae_clamped"],
               "at_rest_mae": m["at_rest_mae"], "explained": m.get("explained_variance"),
               "groups": {g: v["mae_clamped"] for g, v in m["groups"].items()},
               "segments": {s: v["mae_clamped"] for s, v in m.get("segments", {}).items()}}
        if e.get("gate"):
            row["gate"] = e["gate"]
        rows.append(row)

    groups = sorted({g for r in rows for g in r["groups"]})
    segments = [s for s in ("sentence", "expression", "neutral") if any(s in r["segments"] for r in rows)]
    head = ["variant", "MAE (clamped)", "at rest", "variance explained"] + groups + [f"on {s} frames" for s in segments]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [f"{r['variant']}: {r['what']}", f"{r['mae_clamped']:.4f}", f"{r['at_rest_mae']:.4f}",
                 f"{r['explained']:.3f}" if r["explained"] is not None else "-"]
        cells += [f"{r['groups'][g]:.4f}" if g in r["groups"] else "-" for g in groups]
        cells += [f"{r['segments'][s]:.4f}" if s in r["segments"] else "-" for s in segments]
        lines.append("| " + " | ".join(cells) + " |")
    for r in rows:
        if "gate" in r:
            g = r["gate"]
            lines.append("")
            lines.append(f"Figure 14 ({r['variant']}): mouth MAE on neutral frames {g['neutral_frames']['mae_ungated']:.4f} "
                         f"without the gate, {g['neutral_frames']['mae_gated']:.4f} with it; on expressive frames "
                         f"{g['expressive_frames']['mae_ungated']:.4f} and {g['expressive_frames']['mae_gated']:.4f}.")
    for name, what, failure in failed:
        lines.append("")
        lines.append(f"{name} ({what}): not trained: {failure}")
    table = "\n".join(lines) + "\n"
    with open(os.path.join(a.out, "ablations.json.tmp"), "w") as f:
        json.dump({"arguments": vars(a), "rows": rows, "failed": failed}, f, indent=2)
    os.replace(os.path.join(a.out, "ablations.json.tmp"), os.path.join(a.out, "ablations.json"))
    with open(os.path.join(a.out, "ablations.md"), "w") as f:
        f.write(table)
    print(table)


if __name__ == "__main__":
    main()
