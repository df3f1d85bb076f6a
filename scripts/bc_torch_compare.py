#!/usr/bin/env python3
"""Epoch time of enap's behaviour-cloning MLP (candle, CPU) beside the same MLP in PyTorch (CPU).

Both train the same network (features -> hidden -> hidden -> action, ReLU, Adam lr 1e-3, MSE on
standardised actions) on the same synthetic data with the same batch size and thread count; the
script prints one JSON object with the seconds per epoch of each (the median of `--repeat` runs,
alternating the two so that both see the same machine load) and their ratio.

    cargo build --release
    pip install numpy torch
    python3 scripts/bc_torch_compare.py --enap target/release/enap --threads 2

The data is written as an enap .npz dataset (`features`, `actions`, `episode_starts`) so that
`enap train bc` reads exactly what PyTorch trains on. enap's time is its own measurement of the
training loop (`train_seconds` of `enap train bc --json`, which excludes reading the file); PyTorch's
is measured around its training loop after one warm-up epoch.
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np


def make_data(steps, episode_len, obs_dim, act_dim, seed):
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.0, 1.0, size=(steps, obs_dim))
    w = rng.normal(size=(obs_dim, act_dim)) / np.sqrt(obs_dim)
    y = np.tanh(x @ w) + 0.05 * rng.normal(size=(steps, act_dim))
    starts = np.arange(0, steps, episode_len, dtype=np.int64)
    return x, y, starts


def torch_epoch_seconds(x, y, hidden, batch, epochs, threads, seed):
    import torch

    torch.set_num_threads(threads)
    torch.manual_seed(seed)
    xs = torch.tensor((x - x.mean(0)) / x.std(0), dtype=torch.float32)
    ys = torch.tensor((y - y.mean(0)) / y.std(0), dtype=torch.float32)
    net = torch.nn.Sequential(
        torch.nn.Linear(x.shape[1], hidden),
        torch.nn.ReLU(),
        torch.nn.Linear(hidden, hidden),
        torch.nn.ReLU(),
        torch.nn.Linear(hidden, y.shape[1]),
    )
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    n = xs.shape[0]

    def epoch():
        perm = torch.randperm(n)
        total = 0.0
        for i in range(0, n, batch):
            idx = perm[i : i + batch]
            loss = torch.nn.functional.mse_loss(net(xs[idx]), ys[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(idx)
        return total / n

    epoch()  # warm-up
    t0 = time.perf_counter()
    for _ in range(epochs):
        loss = epoch()
    return (time.perf_counter() - t0) / epochs, loss, torch.__version__


def enap_epoch_seconds(enap, path, hidden, batch, epochs, threads, seed):
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "bc.policy")
        cmd = [enap, "train", "bc", "--data", path, "--out", out, "--arch", "mlp", "--hidden", str(hidden),
               "--layers", "2", "--batch", str(batch), "--epochs", str(epochs), "--held-out", "0",
               "--seed", str(seed), "--json"]
        env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
        res = subprocess.run(cmd, capture_output=True, text=True, env=env, check=True)
        summary = json.loads(res.stdout)
        return summary["train_seconds"] / summary["epochs_run"], summary["train_loss"]


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--enap", default="target/release/enap")
    ap.add_argument("--steps", type=int, default=40000, help="training steps (400 episodes x 100 steps)")
    ap.add_argument("--episode-len", type=int, default=100)
    ap.add_argument("--obs-dim", type=int, default=20)
    ap.add_argument("--act-dim", type=int, default=4)
    ap.add_argument("--hidden", type=int, default=256)
    ap.add_argument("--batch", type=int, default=256)
    ap.add_argument("--epochs", type=int, default=5)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=3,
                    help="runs of each, alternating enap and PyTorch so that both see the same machine load; "
                         "the medians are reported")
    a = ap.parse_args()

    x, y, starts = make_data(a.steps, a.episode_len, a.obs_dim, a.act_dim, a.seed)
    enap_runs, torch_runs = [], []
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "synthetic.npz")
        np.savez(path, features=x, actions=y, episode_starts=starts)
        for _ in range(a.repeat):
            enap_runs.append(enap_epoch_seconds(a.enap, path, a.hidden, a.batch, a.epochs, a.threads, a.seed))
            torch_runs.append(torch_epoch_seconds(x, y, a.hidden, a.batch, a.epochs, a.threads, a.seed))
    enap_s = float(np.median([r[0] for r in enap_runs]))
    torch_s = float(np.median([r[0] for r in torch_runs]))
    enap_loss, torch_loss, torch_version = enap_runs[-1][1], torch_runs[-1][1], torch_runs[-1][2]
    print(json.dumps({
        "steps": a.steps, "obs_dim": a.obs_dim, "act_dim": a.act_dim, "hidden": a.hidden, "batch": a.batch,
        "epochs": a.epochs, "threads": a.threads, "repeat": a.repeat,
        "candle_epoch_seconds": round(enap_s, 4), "torch_epoch_seconds": round(torch_s, 4),
        "candle_runs": [round(r[0], 4) for r in enap_runs], "torch_runs": [round(r[0], 4) for r in torch_runs],
        "ratio_candle_over_torch": round(enap_s / torch_s, 2),
        "candle_final_train_mse": round(enap_loss, 4), "torch_final_train_mse": round(torch_loss, 4),
        "torch_version": torch_version,
    }, indent=2))


if __name__ == "__main__":
    sys.exit(main())
