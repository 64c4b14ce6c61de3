#!/usr/bin/env python3
"""Side-by-side throughput of the original PyTorch SGAN generator and ours, on the same scenes
with the same number of threads (see bench/README.md).

The PyTorch model below is Social GAN's `TrajectoryGenerator` (agrimgupta92/sgan, `sgan/models.py`)
restricted to what the released SGAN-20VP-20 / SGAN-20V-20 checkpoints use (pool_net or no
pooling, global noise, no batch norm, dropout 0, one LSTM layer), with the original parameter
names, so the released weights in data/sgan-released/ load with `strict=True`.
`--check-golden` runs it on the golden vectors of data/sgan-released/golden/.

PyTorch is timed two ways:
  * `original`: K = 20 generator calls per scene, as SGAN's evaluate_model.py does;
  * `batched`: one call with the scene repeated K times as K sequences in the batch (the same work
    our predictors do in one pass; a stronger baseline than the original code).
Ours: the `sgan-compare` binary (bench/sgan-compare), one scene per predict call per worker thread.

Requires: torch, safetensors (pip install torch safetensors), cargo.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import torch
import torch.nn as nn
from safetensors import safe_open
from safetensors.torch import load_file

ROOT = Path(__file__).resolve().parent.parent
REFERENCE = ROOT / "data" / "sgan-released"


def make_mlp(dims):
    """SGAN's make_mlp with batch_norm off, ReLU after every Linear, dropout 0."""
    layers = []
    for a, b in zip(dims[:-1], dims[1:]):
        layers += [nn.Linear(a, b), nn.ReLU()]
    return nn.Sequential(*layers)


class Encoder(nn.Module):
    def __init__(self, embedding_dim=16, h_dim=32):
        super().__init__()
        self.h_dim = h_dim
        self.encoder = nn.LSTM(embedding_dim, h_dim, 1)
        self.spatial_embedding = nn.Linear(2, embedding_dim)

    def forward(self, obs_traj):
        batch = obs_traj.size(1)
        emb = self.spatial_embedding(obs_traj.reshape(-1, 2)).view(-1, batch, self.spatial_embedding.out_features)
        state = (torch.zeros(1, batch, self.h_dim), torch.zeros(1, batch, self.h_dim))
        _, state = self.encoder(emb, state)
        return state[0]


class Decoder(nn.Module):
    def __init__(self, seq_len, embedding_dim=16, h_dim=32):
        super().__init__()
        self.seq_len = seq_len
        self.embedding_dim = embedding_dim
        self.decoder = nn.LSTM(embedding_dim, h_dim, 1)
        self.spatial_embedding = nn.Linear(2, embedding_dim)
        self.hidden2pos = nn.Linear(h_dim, 2)

    def forward(self, last_pos_rel, state_tuple):
        batch = last_pos_rel.size(0)
        out = []
        decoder_input = self.spatial_embedding(last_pos_rel).view(1, batch, self.embedding_dim)
        for _ in range(self.seq_len):
            output, state_tuple = self.decoder(decoder_input, state_tuple)
            rel_pos = self.hidden2pos(output.view(-1, output.size(2)))
            decoder_input = self.spatial_embedding(rel_pos).view(1, batch, self.embedding_dim)
            out.append(rel_pos.view(batch, -1))
        return torch.stack(out, dim=0)


class PoolHiddenNet(nn.Module):
    def __init__(self, embedding_dim=16, h_dim=32, mlp_dim=512, bottleneck_dim=8):
        super().__init__()
        self.h_dim = h_dim
        self.spatial_embedding = nn.Linear(2, embedding_dim)
        self.mlp_pre_pool = make_mlp([embedding_dim + h_dim, mlp_dim, bottleneck_dim])

    @staticmethod
    def repeat(tensor, num_reps):
        col_len = tensor.size(1)
        return tensor.unsqueeze(dim=1).repeat(1, num_reps, 1).view(-1, col_len)

    def forward(self, h_states, seq_start_end, end_pos):
        pool_h = []
        for start, end in seq_start_end:
            num_ped = end - start
            curr_hidden = h_states.view(-1, self.h_dim)[start:end]
            curr_end_pos = end_pos[start:end]
            curr_hidden_1 = curr_hidden.repeat(num_ped, 1)
            curr_end_pos_1 = curr_end_pos.repeat(num_ped, 1)
            curr_end_pos_2 = self.repeat(curr_end_pos, num_ped)
            curr_rel_pos = curr_end_pos_1 - curr_end_pos_2
            curr_rel_embedding = self.spatial_embedding(curr_rel_pos)
            mlp_h_input = torch.cat([curr_rel_embedding, curr_hidden_1], dim=1)
            curr_pool_h = self.mlp_pre_pool(mlp_h_input)
            curr_pool_h = curr_pool_h.view(num_ped, num_ped, -1).max(1)[0]
            pool_h.append(curr_pool_h)
        return torch.cat(pool_h, dim=0)


class TrajectoryGenerator(nn.Module):
    def __init__(self, args):
        super().__init__()
        emb, he, hd = args["embedding_dim"], args["encoder_h_dim_g"], args["decoder_h_dim_g"]
        noise_dim = args["noise_dim"]
        self.noise_dim = noise_dim[0] if isinstance(noise_dim, (list, tuple)) else noise_dim
        self.h_dim = he
        self.pred_len = args["pred_len"]
        self.encoder = Encoder(emb, he)
        self.decoder = Decoder(self.pred_len, emb, hd)
        pooling = args.get("pooling_type")
        self.pool_net = None
        input_dim = he
        if pooling == "pool_net":
            self.pool_net = PoolHiddenNet(emb, he, 512, args["bottleneck_dim"])
            input_dim = he + args["bottleneck_dim"]
        elif pooling not in (None, "none"):
            raise ValueError(f"pooling_type {pooling} not supported here")
        self.mlp_decoder_context = make_mlp([input_dim, args["mlp_dim"], hd - self.noise_dim])

    def forward(self, obs_traj, obs_traj_rel, seq_start_end, noise):
        """noise: (S, noise_dim), one z per sequence (global noise, as `user_noise`)."""
        batch = obs_traj_rel.size(1)
        final_h = self.encoder(obs_traj_rel)
        ctx_in = final_h.view(-1, self.h_dim)
        if self.pool_net is not None:
            pool_h = self.pool_net(final_h, seq_start_end, obs_traj[-1])
            ctx_in = torch.cat([ctx_in, pool_h], dim=1)
        ctx = self.mlp_decoder_context(ctx_in)
        z = torch.cat([noise[i].view(1, -1).repeat(int(e - s), 1) for i, (s, e) in enumerate(seq_start_end)], 0)
        decoder_h = torch.cat([ctx, z], dim=1).unsqueeze(0)
        decoder_c = torch.zeros(1, batch, decoder_h.size(2))
        return self.decoder(obs_traj_rel[-1], (decoder_h, decoder_c))


def load_generator(path):
    with safe_open(str(path), "pt") as f:
        meta = f.metadata()
    args = json.loads(meta["args"])
    gen = TrajectoryGenerator(args)
    gen.load_state_dict(load_file(str(path)), strict=True)
    gen.eval()
    return gen, args


def check_golden():
    worst = 0.0
    for name in ["sgan-20vp-20_zara1_12", "sgan-20v-20_zara1_12", "sgan-20vp-20_eth_8"]:
        path = REFERENCE / "golden" / f"{name}.safetensors"
        with safe_open(str(path), "pt") as f:
            meta = f.metadata()
        gold = load_file(str(path))
        gen, _ = load_generator(REFERENCE / f"{meta['weights']}.safetensors"
                                if not meta["weights"].endswith(".safetensors")
                                else REFERENCE / meta["weights"])
        cases = sorted({k.split(".")[0] for k in gold})
        for c in cases:
            sse = [(int(a), int(b)) for a, b in gold[f"{c}.seq_start_end"].tolist()]
            with torch.no_grad():
                rel = gen(gold[f"{c}.obs_traj"], gold[f"{c}.obs_traj_rel"], sse, gold[f"{c}.noise"])
            d = (rel - gold[f"{c}.pred_traj_fake_rel"]).abs().max().item()
            print(f"golden {name:<24} {c:<7} max |diff| {d:.2e}")
            worst = max(worst, d)
    print(f"golden worst {worst:.2e}")
    if worst > 1e-5:
        sys.exit("the PyTorch model does not reproduce the golden vectors")


def make_scenes(count, agents, obs_len, seed):
    """Walkers with random start, heading and speed (0.2-0.6 m per 0.4 s step), small jitter."""
    g = torch.Generator().manual_seed(seed)
    scenes = []
    for _ in range(count):
        start = torch.rand(agents, 2, generator=g) * 16 - 8
        ang = torch.rand(agents, generator=g) * 2 * math.pi
        speed = 0.2 + 0.4 * torch.rand(agents, generator=g)
        v = torch.stack([speed * torch.cos(ang), speed * torch.sin(ang)], 1)
        frames = [start + v * t + 0.02 * torch.randn(agents, 2, generator=g) for t in range(obs_len)]
        scenes.append(torch.stack(frames, 0).double())  # (T, P, 2)
    return scenes


def time_torch(gen, scenes, k, seconds, mode, noise_dim):
    """Scenes per second and median per-scene latency of the PyTorch generator."""
    inputs = []
    for s in scenes:
        obs = s.float()
        rel = torch.zeros_like(s)
        rel[1:] = s[1:] - s[:-1]
        rel = rel.float()
        p = s.shape[1]
        if mode == "batched":
            obs_b, rel_b = obs.repeat(1, k, 1), rel.repeat(1, k, 1)
            sse = [(i * p, (i + 1) * p) for i in range(k)]
            inputs.append((obs_b, rel_b, sse))
        else:
            inputs.append((obs, rel, [(0, p)]))
    def one(obs, rel, sse):
        if mode == "batched":
            gen(obs, rel, sse, torch.randn(k, noise_dim))
        else:
            for _ in range(k):
                gen(obs, rel, sse, torch.randn(1, noise_dim))

    lat = []
    with torch.no_grad():
        # warm-up: first calls pay one-time initialisation (allocator, kernels, thread pool)
        t_warm = time.perf_counter() + min(1.0, seconds / 4)
        j = 0
        while time.perf_counter() < t_warm or j < 2:
            one(*inputs[j % len(inputs)])
            j += 1
    t_end = time.perf_counter() + seconds
    i = 0
    with torch.no_grad():
        while time.perf_counter() < t_end:
            obs, rel, sse = inputs[i % len(inputs)]
            t0 = time.perf_counter()
            one(obs, rel, sse)
            lat.append(time.perf_counter() - t0)
            i += 1
    lat.sort()
    return len(lat) / sum(lat), lat[len(lat) // 2] * 1e6, len(lat)


def _torch_worker(job):
    """One single-threaded PyTorch process (for --torch-mode processes)."""
    weights, scenes, k, seconds, mode = job
    torch.set_num_threads(1)
    gen, _ = load_generator(weights)
    return time_torch(gen, scenes, k, seconds, mode, gen.noise_dim)


def time_torch_processes(weights, scenes, k, seconds, mode, procs):
    """`procs` single-threaded processes side by side (like our one worker per core): summed
    scenes/s, median of the per-process median latencies."""
    import multiprocessing as mp
    with mp.get_context("spawn").Pool(procs) as pool:
        parts = pool.map(_torch_worker, [(weights, scenes, k, seconds, mode)] * procs)
    return sum(p[0] for p in parts), sorted(p[1] for p in parts)[len(parts) // 2], sum(p[2] for p in parts)


def build_ours():
    env = dict(os.environ, CARGO_TARGET_DIR=str(ROOT / "target"))
    subprocess.run(["cargo", "build", "--release", "--quiet", "--manifest-path",
                    str(ROOT / "bench" / "sgan-compare" / "Cargo.toml")], check=True, env=env)
    return ROOT / "target" / "release" / "sgan-compare"


def run_ours(binary, model, scenes_json, threads, seconds, backend):
    env = dict(os.environ, RAYON_NUM_THREADS="1")
    out = subprocess.run([str(binary), str(model), str(scenes_json), str(threads), str(seconds), backend],
                         check=True, capture_output=True, text=True, env=env)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--weights", default=str(REFERENCE / "sgan-20vp-20" / "zara1_12.safetensors"),
                    help="released SGAN checkpoint (safetensors) for the PyTorch side and for our `sgan` row")
    ap.add_argument("--ours", action="append", default=None,
                    help="model file(s) for our side (default: --weights and models/default.safetensors)")
    ap.add_argument("--agents", type=int, default=10)
    ap.add_argument("--samples", type=int, default=20)
    ap.add_argument("--scenes", type=int, default=64, help="distinct scenes, cycled")
    ap.add_argument("--threads", type=int, default=2, help="torch intra-op threads = our worker threads")
    ap.add_argument("--seconds", type=float, default=5.0, help="per measurement")
    ap.add_argument("--torch-mode", choices=["threads", "processes"], default="threads",
                    help="PyTorch on --threads cores: one process with that many intra-op threads, or that "
                         "many single-threaded processes side by side (as our workers)")
    ap.add_argument("--check-golden", action="store_true", help="only check the PyTorch model against the golden vectors")
    ap.add_argument("--skip-golden", action="store_true")
    a = ap.parse_args()

    torch.set_num_threads(a.threads)
    if a.check_golden:
        check_golden()
        return
    if not a.skip_golden:
        check_golden()
    gen, args = load_generator(a.weights)
    obs_len = args["obs_len"]
    scenes = make_scenes(a.scenes, a.agents, obs_len, seed=20180618)
    ours = a.ours or [a.weights, str(ROOT / "models" / "default.safetensors")]
    binary = build_ours()
    with tempfile.TemporaryDirectory() as tmp:
        scenes_json = Path(tmp) / "scenes.json"
        scenes_json.write_text(json.dumps({
            "obs_len": obs_len, "samples": a.samples, "horizon": args["pred_len"],
            "scenes": [s.tolist() for s in scenes],
        }))
        print(f"scenes: {a.scenes} x {a.agents} agents, K = {a.samples}, pred {args['pred_len']}, "
              f"threads {a.threads} (torch: {a.torch_mode}), {a.seconds} s each; torch {torch.__version__}")
        rows = []
        for mode in ["original", "batched"]:
            if a.torch_mode == "processes" and a.threads > 1:
                sps, p50, n = time_torch_processes(a.weights, scenes, a.samples, a.seconds, mode, a.threads)
            else:
                sps, p50, n = time_torch(gen, scenes, a.samples, a.seconds, mode, gen.noise_dim)
            rows.append((f"pytorch sgan ({mode})", sps, p50))
            print(f"{rows[-1][0]:<44} {sps:10.1f} scenes/s   p50 {p50:9.0f} us   ({n} scenes)")
        base = {m: s for (m, s, _) in rows}
        for model in ours:
            for backend in ["candle", "fast"]:
                r = run_ours(binary, model, scenes_json, a.threads, a.seconds, backend)
                label = f"ours {Path(model).parent.name}/{Path(model).stem} ({backend})"
                print(f"{label:<44} {r['scenes_per_s']:10.1f} scenes/s   p50 {r['p50_us']:9.0f} us   "
                      f"x{r['scenes_per_s'] / base['pytorch sgan (original)']:.1f} vs original, "
                      f"x{r['scenes_per_s'] / base['pytorch sgan (batched)']:.1f} vs batched")


if __name__ == "__main__":
    main()
