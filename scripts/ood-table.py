#!/usr/bin/env python3
"""Issue 26's held-out ETH/UCY table: every model and baseline on the five leave-one-out test
scenes through `neurosym-train eval`, the joint samples under the scene protocol (best of 20) and
per-person modes at K = 1, 6, 10, 20 reduced from M = 200 draws by the server's rule
(farthest-point on the endpoints, cluster mean), with MR and brier-minFDE. Plain mean over the five
scenes, then the mean over training seeds. Writes one JSON line per (row, scene) to
runs/ood/table-test-<pred>.jsonl and prints Markdown. Nothing here chooses anything: the choices
were made on val (scripts/ood-select.py).

Usage: scripts/ood-table.py PRED [--append | --table-only] [--per-scene PREFIX]
"""
import argparse, json, os, subprocess, statistics

p = argparse.ArgumentParser()
p.add_argument("pred", type=int)
p.add_argument("--bin", default="target/release/neurosym-train")
p.add_argument("--append", action="store_true", help="keep the JSONL; evaluate only missing rows")
p.add_argument("--table-only", action="store_true")
p.add_argument("--per-scene", metavar="PREFIX",
               help="also print each scene's numbers for the rows whose name starts with PREFIX")
a = p.parse_args()
SCENES = ["eth", "hotel", "univ", "zara1", "zara2"]
jsonl = f"runs/ood/table-test-{a.pred}.jsonl"

# (row name, model with {scene}/{pred}, samples, extra eval flags)
rows = [
    ("CV, K = 1", "cv", 1, []),
    ("CV-S tuned for the scene protocol", "cv", 20, []),
    # The agent protocol's tuning (ConstantVelocity::tuned), scored like every row.
    ("CV-S tuned for the agent protocol", "cv", 20,
     ["--cv-angle-std", "15", "--cv-speed-std", "0.25"] if a.pred == 12 else
     ["--cv-angle-std", "12", "--cv-speed-std", "0.175"]),
    ("fixed fan (`fan`)", "fan", 20, []),
    ("speed-only CV fan (`speed-fan`)", "speed-fan", 20, []),
    ("released SGAN-20V-20", "data/sgan-released/sgan-20v-20/{scene}_{pred}.safetensors", 20, []),
]

def seeded(name, path):
    """Rows `<name>, seed 0..2` of the model files `path % seed` ({scene} and {pred} filled later)."""
    rows.extend((f"{name}, seed {s}", path % s, 20, []) for s in range(3))


seeded("previous default's recipe (gated, λ = 0)",
       "runs/recipe/{scene}_{pred}_recipe_gate0.2_4000_s%d.safetensors" if a.pred == 12 else
       "runs/recipe/{scene}_{pred}_recipe_gate0.2_s%d.safetensors")
seeded("new recipe (λ = 2, café ×4)", "runs/ood/{scene}_{pred}_l2_nogate_c4_s%d.safetensors")
# The budget the defaults had until session 16 (4,000 iterations); rows appear once all five
# scenes of a seed are trained.
seeded("λ = 2, café ×4, 4,000 iterations (the default until session 16)",
       "runs/ood/{scene}_{pred}_l2_nogate_c4_4000_s%d.safetensors")
# The budget chosen on val in session 14 (8,000 iterations): models/default.safetensors and
# default-8 since session 16.
seeded("shipped recipe (λ = 2, café ×4, 8,000 iterations)",
       "runs/ood/{scene}_{pred}_l2_nogate_c4_8000_s%d.safetensors")
# Session 18: the shipped recipe's models sampling with the noise scale σ chosen on val
# (`neurosym-train tune-noise --candidates σ`, docs/results.md): 0.6 at pred 12, 0.85 at pred 8.
sigma = {12: "0.6", 8: "0.85"}[a.pred]
if a.pred == 12:
    # Session 17: the shipped recipe with the generator's rate decayed (cosine to 1e-5), a tie
    # with the constant rate on val (docs/results.md).
    seeded("shipped recipe with cosine decay of the rate",
           "runs/ood/{scene}_{pred}_l2_nogate_c4_8000_cos_s%d.safetensors")
seeded(f"shipped recipe sampling with σ = {sigma} (chosen on val)",
       f"runs/noise/{{scene}}_{{pred}}_l2_nogate_c4_8000_s%d-s{sigma}.safetensors")
if a.pred == 8:
    # Session 20: default-8 samples with σ = 0.75 (chosen on val over two seeds, docs/results.md
    # "Second pred-8 seeds"); its leave-one-out files were trained again for these rows.
    seeded("shipped recipe sampling with σ = 0.75 (default-8 since session 20)",
           "runs/noise/{scene}_{pred}_l2_nogate_c4_8000_s%d-s0.75.safetensors")
if a.pred == 12:
    # Session 19: the same copies drawing their noise as a scrambled Sobol set
    # (`tune-noise --draws sobol`, docs/results.md "Scrambled Sobol draws").
    seeded(f"shipped recipe, σ = {sigma}, Sobol draws",
           f"runs/noise/{{scene}}_{{pred}}_l2_nogate_c4_8000_s%d-s{sigma}-sobol.safetensors")
    # Session 19: the recipe the val rule picked over three seeds (best-k 10), as trained and
    # sampling with its σ (0.75); the default since session 19 (default-8 is not: docs/results.md).
    seeded("best-k 10 recipe", "runs/ood/{scene}_{pred}_l2_nogate_c4_8000_k10_s%d.safetensors")
    seeded("best-k 10 recipe sampling with σ = 0.75 (the default in sessions 19–20)",
           "runs/noise/{scene}_{pred}_l2_nogate_c4_8000_k10_s%d-s0.75.safetensors")
    # Session 20: the same recipe with speed augmentation (`--augment-speed 2`, docs/training.md).
    seeded("best-k 10 with speed augmentation ×2",
           "runs/ood/{scene}_{pred}_l2_nogate_c4_8000_k10_sp2_s%d.safetensors")
    seeded("best-k 10 with speed augmentation ×2, σ = 0.75",
           "runs/noise/{scene}_{pred}_l2_nogate_c4_8000_k10_sp2_s%d-s0.75.safetensors")
    # Session 21: up only on the ETH/UCY windows, the café's unscaled (`--augment-speed-up-only
    # --augment-speed-skip-cafe`), sampling with σ = 0.6: the default since session 21.
    seeded("up-only speed augmentation, σ = 0.6 (the default since session 21)",
           "runs/noise/{scene}_{pred}_l2_nogate_c4_8000_k10_spu2c_s%d-s0.6.safetensors")

done = {}
if a.append or a.table_only:
    if os.path.exists(jsonl):
        for line in open(jsonl):
            r = json.loads(line)
            done[(r["row"], r["scene"])] = r
else:
    open(jsonl, "w").close()

if not a.table_only:
    for name, model, k, extra in rows:
        for scene in SCENES:
            path = model.format(scene=scene, pred=a.pred)
            if (name, scene) in done or (path.endswith(".safetensors") and not os.path.exists(path)):
                continue
            cmd = [a.bin, "eval", "--model", path, "--dataset", scene, "--split", "test",
                   "--pred-len", str(a.pred), "--samples", str(k), "--seed", "0",
                   "--format", "json"] + extra
            # One sample is deterministic CV: drawing M for modes would make it CV-S.
            if k > 1:
                cmd += ["--modes", "1,6,10,20", "--draws", "200"]
            out = subprocess.run(cmd, check=True, capture_output=True, text=True,
                                 env={**os.environ, "RAYON_NUM_THREADS": "1"}).stdout
            r = json.loads(out)
            row = {"row": name, "scene": scene, "model": path, "command": " ".join(cmd),
                   "scene_protocol": r["scenes"][scene],
                   "modes": r.get("modes", {}).get("scenes", {}).get(scene)}
            done[(name, scene)] = row
            with open(jsonl, "a") as f:
                f.write(json.dumps(row) + "\n")


def avg(name, scenes=SCENES):
    rs = [done.get((name, s)) for s in scenes]
    if any(r is None for r in rs):
        return None
    out = {"ade": statistics.mean(r["scene_protocol"]["ade"] for r in rs),
           "fde": statistics.mean(r["scene_protocol"]["fde"] for r in rs)}
    if any(r["modes"] is None for r in rs):
        return out
    for i, k in enumerate([1, 6, 10, 20]):
        for f in ["min_ade", "min_fde", "miss_rate", "brier_min_fde"]:
            out[f"{f}_{k}"] = statistics.mean(r["modes"][i][f] for r in rs)
    return out


def line(label, v):
    if "min_fde_1" not in v:
        # One deterministic path (CV, K = 1): no modes but itself.
        return f"| {label} | {v['ade']:.3f} / {v['fde']:.3f} | — | — | — | — | — | {v['fde']:.3f} |"
    return (f"| {label} | {v['ade']:.3f} / {v['fde']:.3f} | {v['min_ade_20']:.3f} / {v['min_fde_20']:.3f} | "
            f"{v['min_ade_6']:.3f} / {v['min_fde_6']:.3f} | {v['brier_min_fde_6']:.3f} | {100 * v['miss_rate_6']:.1f} | "
            f"{v['min_fde_10']:.3f} / {v['brier_min_fde_10']:.3f} | {v['min_fde_1']:.3f} |")


print(f"ETH/UCY leave-one-out test, pred {a.pred}, AVG of the five scenes; modes from 200 draws\n")
print("| model | scene protocol ADE / FDE (joint, best of 20) | K = 20 minADE / minFDE | K = 6 minADE / minFDE | brier-minFDE_6 | MR_6 % | K = 10 minFDE / brier | K = 1 minFDE |")
print("|---|---|---|---|---|---|---|---|")
groups = {}
for name, *_ in rows:
    v = avg(name)
    if v is None:
        continue
    base = name.split(", seed")[0]
    if ", seed" in name:
        groups.setdefault(base, []).append(v)
    print(line(name, v))
for base, vs in groups.items():
    if len(vs) > 1:
        mean = {k: statistics.mean(v[k] for v in vs) for k in vs[0]}
        print(line(f"**{base}, mean of {len(vs)} seeds**", mean))
if a.per_scene:
    for scene in SCENES:
        print(f"\n{scene}:\n")
        for name, *_ in rows:
            v = avg(name, [scene])
            if name.startswith(a.per_scene) and v is not None:
                print(line(name, v))
