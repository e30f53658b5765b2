#!/usr/bin/env python3
"""The same two networks as railsan-bench-nn, in PyTorch on the CPU with one thread: single-state
inference, one training step (batch 32: forward, Huber loss, backward, Adam), and the whole DQN
update a railsan learner makes per training step: the target network's forward on s', for Double
DQN (fast) the online network's forward on s' as well, the TD targets, the online network's
forward and backward on s with the Huber loss of Q(s, a) for the actions taken, Adam, and the
target sync every target_sync_every updates (250 for fast, 2500 for paper), as in
common/dqn/learner.cpp. Prints one JSON object of median CPU milliseconds (thread time, like
Google Benchmark's CPU column).
    python3 bench/torch_nn.py [REPETITIONS]
"""
import json
import statistics
import sys
import time

import torch
from torch import nn

torch.set_num_threads(1)
torch.manual_seed(0)


def paper():
    # conv 32 8x8/4, conv 64 4x4/2, conv 64 3x3/1, FC 512, 8 outputs, on 2 x 100 x 172.
    return nn.Sequential(nn.Conv2d(2, 32, 8, 4), nn.ReLU(), nn.Conv2d(32, 64, 4, 2), nn.ReLU(),
                         nn.Conv2d(64, 64, 3, 1), nn.ReLU(), nn.Flatten(), nn.Linear(64 * 9 * 18, 512), nn.ReLU(),
                         nn.Linear(512, 8)), (2, 100, 172)


def fast():
    # railsan's fast preset: conv 16 3x3/1 pad 1, conv 32 3x3/2, conv 32 3x3/2, FC 128, 8, on 4 x 21 x 21.
    return nn.Sequential(nn.Conv2d(4, 16, 3, 1, 1), nn.ReLU(), nn.Conv2d(16, 32, 3, 2), nn.ReLU(),
                         nn.Conv2d(32, 32, 3, 2), nn.ReLU(), nn.Flatten(), nn.Linear(32 * 4 * 4, 128), nn.ReLU(),
                         nn.Linear(128, 8)), (4, 21, 21)


PRESETS = {"paper": {"double_dqn": False, "gamma": 0.99, "lr": 2.5e-4, "sync": 2500},
           "fast": {"double_dqn": True, "gamma": 0.95, "lr": 1e-3, "sync": 250}}


def median_ms(fn, seconds=1.0, repetitions=5):
    """Median over repetitions of the mean CPU time of fn over ~seconds of calls."""
    fn()  # warm-up
    means = []
    for _ in range(repetitions):
        n, start = 0, time.thread_time()
        while time.thread_time() - start < seconds or n < 3:
            fn()
            n += 1
        means.append((time.thread_time() - start) / n * 1000.0)
    return statistics.median(means)


def measure(make, preset, repetitions):
    net, shape = make()
    x1 = torch.rand(1, *shape)
    xb = torch.rand(32, *shape)
    target = torch.rand(32, 8)
    adam = torch.optim.Adam(net.parameters(), lr=2.5e-4)

    def infer():
        with torch.no_grad():
            net(x1)

    def train():
        adam.zero_grad()
        loss = nn.functional.smooth_l1_loss(net(xb), target)  # Huber, delta 1
        loss.backward()
        adam.step()

    # The whole update, on a batch already encoded (railsan's own figure includes sampling the
    # replay and encoding the batch, which this one is spared).
    online, _ = make()
    target_net, _ = make()
    target_net.load_state_dict(online.state_dict())
    update_adam = torch.optim.Adam(online.parameters(), lr=preset["lr"])
    s2 = torch.rand(32, *shape)
    actions = torch.randint(0, 8, (32, 1))
    rewards = torch.rand(32) * 2 - 1
    done = (torch.rand(32) < 0.05).float()
    updates = [0]

    def update():
        with torch.no_grad():
            q_next = target_net(s2)
            chooser = online(s2) if preset["double_dqn"] else q_next
            best = chooser.argmax(1, keepdim=True)
            y = rewards + preset["gamma"] * (1.0 - done) * q_next.gather(1, best).squeeze(1)
        q_taken = online(xb).gather(1, actions).squeeze(1)
        loss = nn.functional.smooth_l1_loss(q_taken, y)
        update_adam.zero_grad()
        loss.backward()
        update_adam.step()
        updates[0] += 1
        if updates[0] % preset["sync"] == 0:
            target_net.load_state_dict(online.state_dict())

    return {"inference_ms": median_ms(infer, 0.5, repetitions), "train_step_ms": median_ms(train, 1.0, repetitions),
            "update_ms": median_ms(update, 1.0, repetitions), "params": sum(p.numel() for p in net.parameters())}


if __name__ == "__main__":
    reps = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    print(json.dumps({"torch": torch.__version__, "threads": torch.get_num_threads(),
                      "blas": torch.__config__.show().split("BLAS_INFO=")[-1].split(",")[0] if "BLAS_INFO=" in torch.__config__.show() else "?",
                      "paper": measure(paper, PRESETS["paper"], reps),
                      "fast": measure(fast, PRESETS["fast"], reps)}))
