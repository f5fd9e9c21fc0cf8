"""Times the PyTorch equivalents of the iil-core network workloads beside ours, in one run.

Workloads (the same as crates/iil-core/benches/workloads.rs):
- MLP 4-16-16-2 (LeakyReLU 0.2, tanh output), Adam(1e-3): forward of one state, one fit on
  1 sample, one fit on a batch of 32, and the D-COACH feedback step's learning (1 + 32).
- CNN 64x64x3 -> conv 16 (8x8/4) -> conv 32 (4x4/2) -> conv 32 (3x3/1) -> 64 -> 6 (the
  KukaReach policy): forward of one image, one Adam training step on a batch of 32.
- The keypoint encoders' parameter-free layers, forward and backward to the input on a batch
  of 32 with a fixed output gradient: the spatial soft-argmax of a 16x16x32 map (softmax over
  the pixels, then the expected coordinates, as robomimic's SpatialSoftmax) and CoordConv's two
  coordinate channels appended to a 64x64x3 image.
A "fit" is zero_grad, forward, MSE, backward, optimizer step, as in `fit_batch`. Samples are
drawn in turn from a fixed pool of 256, as on the Rust side.

Usage (from the repository root; needs a Rust toolchain and a venv with torch):
    python benchmarks/torch_nn.py [--threads N] [--skip-rust]
It builds and runs `cargo run --release -p iil-core --example nn_speed` (JSON timings), times
PyTorch in this process with N intra-op threads (default 1: ours is single-threaded), and
prints one table of medians in microseconds with the ratio torch / ours. Wall and CPU time
(this thread's) are both reported; on a machine shared with other jobs, trust CPU time.
Last, the CNN training step's multiply-adds per CPU second on both sides, as a fraction of
this core's f32 FMA peak (`cargo run --release -p iil-core --example fma_peak`).
"""

import argparse
import json
import subprocess
import time
from pathlib import Path

import torch

POOL = 256
ROOT = Path(__file__).resolve().parent.parent


def time_us(rounds, iters, f):
    """Median over rounds of the mean (wall, thread CPU) time of iters calls, in us."""
    wall, cpu = [], []
    for _ in range(rounds):
        w0, c0 = time.perf_counter_ns(), time.thread_time_ns()
        for _ in range(iters):
            f()
        wall.append((time.perf_counter_ns() - w0) / 1e3 / iters)
        cpu.append((time.thread_time_ns() - c0) / 1e3 / iters)
    return sorted(wall)[rounds // 2], sorted(cpu)[rounds // 2]


class Pool:
    """Fixed random samples, taken in turn like the Rust workloads' pool."""

    def __init__(self, input_shape, output):
        g = torch.Generator().manual_seed(0)
        self.x = torch.rand((POOL, *input_shape), generator=g) * 2 - 1
        self.y = torch.rand((POOL, output), generator=g) * 2 - 1
        self.next = 0

    def take(self, batch):
        if self.next + batch > POOL:
            self.next = 0
        i = self.next
        self.next += batch
        return self.x[i : i + batch], self.y[i : i + batch]


def fitter(net, pool):
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, betas=(0.9, 0.999), eps=1e-8)
    loss_fn = torch.nn.MSELoss()

    def fit(batch):
        x, y = pool.take(batch)
        opt.zero_grad(set_to_none=True)
        loss = loss_fn(net(x), y)
        loss.backward()
        opt.step()
        return loss

    return fit


def forwarder(net, pool):
    def forward():
        x, _ = pool.take(1)
        with torch.inference_mode():
            return net(x)

    return forward


def mlp():
    return torch.nn.Sequential(
        torch.nn.Linear(4, 16),
        torch.nn.LeakyReLU(0.2),
        torch.nn.Linear(16, 16),
        torch.nn.LeakyReLU(0.2),
        torch.nn.Linear(16, 2),
        torch.nn.Tanh(),
    )


def cnn():
    act = lambda: torch.nn.LeakyReLU(0.2)  # noqa: E731
    return torch.nn.Sequential(
        torch.nn.Conv2d(3, 16, 8, stride=4),
        act(),
        torch.nn.Conv2d(16, 32, 4, stride=2),
        act(),
        torch.nn.Conv2d(32, 32, 3, stride=1),
        act(),
        torch.nn.Flatten(),
        torch.nn.Linear(512, 64),
        act(),
        torch.nn.Linear(64, 6),
        torch.nn.Tanh(),
    )


def cnn_step_macs():
    """Multiply-adds of one CNN training step on a batch of 32: the forward pass, the weight
    gradients, and the input gradients of every layer but the first (which training skips)."""
    macs, first = 0, True
    shape = (3, 64, 64)
    for layer in cnn():
        if isinstance(layer, torch.nn.Conv2d):
            k, s = layer.kernel_size[0], layer.stride[0]
            out = (layer.out_channels, (shape[1] - k) // s + 1, (shape[2] - k) // s + 1)
            product = out[0] * out[1] * out[2] * shape[0] * k * k
            shape = out
        elif isinstance(layer, torch.nn.Linear):
            product = layer.in_features * layer.out_features
        else:
            continue
        macs += product * (2 if first else 3)
        first = False
    return 32 * macs


def fma_peak():
    """This core's f32 multiply-add peak in GMAC/s (`examples/fma_peak.rs`)."""
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "iil-core", "--example", "fma_peak"]
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])["gmac_per_s"]


def coordinates(n):
    """numpy.linspace(-1, 1, n), the grid iil-core's layers use."""
    return torch.linspace(-1.0, 1.0, n)


def layer_workload(input_shape, layer):
    """Forward and backward to the input of `layer` on the next 32 samples of a pool."""
    pool = Pool(input_shape, 1)
    out_len = layer(pool.x[:1]).numel()
    grad = torch.rand((32, out_len), generator=torch.Generator().manual_seed(1)) * 2 - 1

    def step():
        x, _ = pool.take(32)
        x = x.detach().requires_grad_()
        layer(x).reshape(32, -1).backward(grad)
        return x.grad

    return step


def soft_argmax(x):
    """(N, C, H, W) -> (N, 2C) keypoints [x0, y0, x1, y1, ...]."""
    n, c, h, w = x.shape
    ys, xs = torch.meshgrid(coordinates(h), coordinates(w), indexing="ij")
    grid = torch.stack([xs.reshape(-1), ys.reshape(-1)], dim=1)  # (H*W, 2)
    weights = torch.softmax(x.reshape(n, c, h * w), dim=-1)
    return torch.matmul(weights, grid).reshape(n, 2 * c)


def coord_channels(x):
    """(N, C, H, W) -> (N, C + 2, H, W), each pixel's x and y in [-1, 1] appended."""
    n, _, h, w = x.shape
    ys, xs = torch.meshgrid(coordinates(h), coordinates(w), indexing="ij")
    return torch.cat([x, torch.stack([xs, ys]).expand(n, 2, h, w)], dim=1)


def torch_timings():
    torch.manual_seed(0)
    mlp_net, cnn_net = mlp(), cnn()
    mlp_pool, cnn_pool = Pool((4,), 2), Pool((3, 64, 64), 6)  # PyTorch is NCHW
    mlp_fit, cnn_fit = fitter(mlp_net, mlp_pool), fitter(cnn_net, cnn_pool)
    mlp_fwd, cnn_fwd = forwarder(mlp_net, mlp_pool), forwarder(cnn_net, cnn_pool)

    def feedback_step():
        mlp_fit(1)
        mlp_fit(32)

    for _ in range(50):  # warm-up: allocator caches, Adam state
        feedback_step()
        mlp_fwd()
    cnn_fit(32)
    cnn_fwd()
    soft_argmax_step = layer_workload((32, 16, 16), soft_argmax)
    coord_step = layer_workload((3, 64, 64), coord_channels)
    soft_argmax_step()
    coord_step()
    return {
        "mlp_forward_1": time_us(21, 2000, mlp_fwd),
        "mlp_adam_fit_1": time_us(21, 500, lambda: mlp_fit(1)),
        "mlp_adam_fit_32": time_us(21, 500, lambda: mlp_fit(32)),
        "dcoach_feedback_step": time_us(21, 250, feedback_step),
        "cnn_forward_1": time_us(11, 100, cnn_fwd),
        "cnn_adam_train_step_32": time_us(7, 5, lambda: cnn_fit(32)),
        "soft_argmax_fwd_bwd_32": time_us(11, 200, soft_argmax_step),
        "coord_channels_fwd_bwd_32": time_us(11, 200, coord_step),
    }


def rust_timings():
    cmd = ["cargo", "run", "--quiet", "--release", "-p", "iil-core", "--example", "nn_speed"]
    out = subprocess.run(cmd, cwd=ROOT, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--threads", type=int, default=1, help="torch intra-op threads")
    parser.add_argument("--skip-rust", action="store_true", help="time PyTorch only")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)

    ours = None if args.skip_rust else rust_timings()
    theirs = torch_timings()
    print(f"torch {torch.__version__}, {args.threads} thread(s); medians in us")
    header = f"{'workload':<24}{'torch wall':>12}{'torch cpu':>12}"
    if ours:
        header += f"{'iil wall':>12}{'iil cpu':>12}{'ratio wall':>12}{'ratio cpu':>12}"
    print(header)
    for name, (wall, cpu) in theirs.items():
        line = f"{name:<24}{wall:>12.2f}{cpu:>12.2f}"
        if ours:
            our_wall, our_cpu = ours["wall_us"][name], ours["cpu_us"][name]
            line += f"{our_wall:>12.2f}{our_cpu:>12.2f}"
            line += f"{wall / our_wall:>11.1f}x{cpu / our_cpu:>11.1f}x"
        print(line)
    if ours:
        peak, macs = fma_peak(), cnn_step_macs()
        step = {
            "torch": theirs["cnn_adam_train_step_32"][1],
            "iil": ours["cpu_us"]["cnn_adam_train_step_32"],
        }
        rates = {side: macs / us / 1e3 for side, us in step.items()}
        print(
            f"CNN training step: {macs / 1e6:.1f} M multiply-adds; per CPU second "
            f"iil {rates['iil']:.1f} GMAC/s ({rates['iil'] / peak:.0%} of the FMA peak), "
            f"torch {rates['torch']:.1f} GMAC/s ({rates['torch'] / peak:.0%}); "
            f"peak {peak:.1f} GMAC/s"
        )
        print(json.dumps({"torch": theirs, "iil": ours, "fma_peak_gmac_per_s": peak}))


if __name__ == "__main__":
    main()
