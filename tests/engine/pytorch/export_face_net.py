#!/usr/bin/env python3
"""Exports a PyTorch network of the paper's expression-network shape to ONNX, with a random input and
PyTorch's output, for pytorch_test.cpp to compare with the engine.

Per frame (now, past) and scale (65x58, 33x29; NCHW [N,3,58,65] and [N,3,29,33]) a tower conv 6x6 -> ReLU ->
max pool 2x2 -> conv 6x6 -> ReLU; the four towers flattened and concatenated -> Linear -> ReLU -> Linear ->
ReLU -> Linear. Few channels, so that the test stays fast.

Writes into the folder given on the command line:
  model.onnx          torch.onnx.export, opset 13, the batch dimension named "batch"
  <input>.f32         each input, raw little-endian float32, batch first
  weights.f32         PyTorch's output for those inputs
"""
import os
import sys

import torch
from torch import nn

CHANNELS = 4
HIDDEN = 32
OUTPUTS = 9
BATCH = 2
INPUTS = [("now_large", 58, 65), ("now_small", 29, 33), ("past_large", 58, 65), ("past_small", 29, 33)]


class Tower(nn.Module):
    def __init__(self):
        super().__init__()
        self.conv1 = nn.Conv2d(3, CHANNELS, 6)
        self.pool = nn.MaxPool2d(2)
        self.conv2 = nn.Conv2d(CHANNELS, CHANNELS, 6)

    def forward(self, x):
        x = self.pool(torch.relu(self.conv1(x)))
        # torch.flatten(x, 1) exports as one Flatten node (x.view(x.size(0), -1) would add Shape and Gather).
        return torch.flatten(torch.relu(self.conv2(x)), 1)


def tower_features(height, width):
    h, w = (height - 5) // 2 - 5, (width - 5) // 2 - 5
    return CHANNELS * h * w


class ExpressionNet(nn.Module):
    def __init__(self):
        super().__init__()
        self.towers = nn.ModuleList(Tower() for _ in INPUTS)
        features = sum(tower_features(h, w) for _, h, w in INPUTS)
        self.fc1 = nn.Linear(features, HIDDEN)
        self.fc2 = nn.Linear(HIDDEN, HIDDEN)
        self.fc3 = nn.Linear(HIDDEN, OUTPUTS)

    def forward(self, now_large, now_small, past_large, past_small):
        frames = (now_large, now_small, past_large, past_small)
        x = torch.cat([tower(f) for tower, f in zip(self.towers, frames)], 1)
        return self.fc3(torch.relu(self.fc2(torch.relu(self.fc1(x)))))


def main():
    if len(sys.argv) != 2:
        sys.exit(f"usage: {sys.argv[0]} OUTPUT_FOLDER")
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    torch.manual_seed(2016)
    torch.set_num_threads(1)
    model = ExpressionNet().eval()
    inputs = tuple(torch.rand(BATCH, 3, h, w) * 2 - 1 for _, h, w in INPUTS)
    names = [name for name, _, _ in INPUTS]
    with torch.no_grad():
        expected = model(*inputs)
    torch.onnx.export(model, inputs, os.path.join(out, "model.onnx"), opset_version=13, input_names=names,
                      output_names=["weights"], dynamic_axes={n: {0: "batch"} for n in names + ["weights"]},
                      do_constant_folding=True)
    for name, tensor in zip(names, inputs):
        tensor.numpy().astype("<f4").tofile(os.path.join(out, name + ".f32"))
    expected.numpy().astype("<f4").tofile(os.path.join(out, "weights.f32"))


if __name__ == "__main__":
    main()
