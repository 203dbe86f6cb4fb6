#!/usr/bin/env python3
"""The PyTorch peer of `vkface train-bench`: one training step (forward, L2 loss, backward, AdaGrad) of the
mouth expression network's shape on a batch of random frames, timed, median printed.

Per frame (now, past) and scale (NCHW [N,3,58,65] and [N,3,29,33]) a tower conv 6x6 -> ReLU -> max pool 2x2 ->
conv 6x6 -> ReLU; the four towers flattened and concatenated -> Linear -> ReLU -> Linear -> ReLU -> Linear.

  /usr/bin/python3 tools/peers/train_step_torch.py --filters 32 --hidden 1000 --threads 2
"""
import argparse
import statistics
import time

import torch
from torch import nn

INPUTS = [(58, 65), (29, 33), (58, 65), (29, 33)]


class Tower(nn.Module):
    def __init__(self, filters):
        super().__init__()
        self.conv1 = nn.Conv2d(3, filters, 6)
        self.pool = nn.MaxPool2d(2)
        self.conv2 = nn.Conv2d(filters, filters, 6)

    def forward(self, x):
        return torch.flatten(torch.relu(self.conv2(self.pool(torch.relu(self.conv1(x))))), 1)


class ExpressionNet(nn.Module):
    def __init__(self, filters, hidden, outputs):
        super().__init__()
        self.towers = nn.ModuleList(Tower(filters) for _ in INPUTS)
        features = sum(filters * ((h - 5) // 2 - 5) * ((w - 5) // 2 - 5) for h, w in INPUTS)
        self.fc1 = nn.Linear(features, hidden)
        self.fc2 = nn.Linear(hidden, hidden)
        self.fc3 = nn.Linear(hidden, outputs)

    def forward(self, frames):
        x = torch.cat([tower(f) for tower, f in zip(self.towers, frames)], 1)
        return self.fc3(torch.relu(self.fc2(torch.relu(self.fc1(x)))))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--filters", type=int, default=32)
    parser.add_argument("--hidden", type=int, default=1000)
    parser.add_argument("--outputs", type=int, default=50)
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--steps", type=int, default=7)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    net = ExpressionNet(args.filters, args.hidden, args.outputs)
    optimizer = torch.optim.Adagrad(net.parameters(), lr=0.01)
    loss_fn = nn.MSELoss()
    frames = [torch.rand(args.batch, 3, h, w) for h, w in INPUTS]
    target = torch.rand(args.batch, args.outputs)
    times, cpu = [], []
    for step in range(args.steps + 1):
        start, start_cpu = time.perf_counter(), time.process_time()
        optimizer.zero_grad()
        loss = loss_fn(net(frames), target)
        loss.backward()
        optimizer.step()
        if step > 0:  # the first step allocates
            times.append(time.perf_counter() - start)
            cpu.append(time.process_time() - start_cpu)
    print(f"pytorch {torch.__version__}, {args.threads} threads: filters {args.filters}, hidden {args.hidden}, "
          f"batch {args.batch}: median {statistics.median(times) * 1000:.1f} ms per training step "
          f"(min {min(times) * 1000:.1f}, {len(times)} steps), process CPU time median "
          f"{statistics.median(cpu) * 1000:.1f} ms, last loss {loss.item():.4f}")


if __name__ == "__main__":
    main()
