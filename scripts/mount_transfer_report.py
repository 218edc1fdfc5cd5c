#!/usr/bin/python3
"""The results of scripts/mount_transfer.sh from its intermediate folder: OUT/mount_transfer.json, OUT/report.md and
OUT/mount_b_breakdown.png (bag-eval's AbsRel per true pitch bin of the four models on the mount-B bag).

Usage: scripts/mount_transfer_report.py --work OUT/intermediate --out OUT

mount_transfer.json holds exactly {"mount_a": [h, pitch], "mount_b": [h, pitch], "steps": N, "models":
{NAME: {"mount_a": {"abs_rel": x, "delta1": y}, "mount_b": {...}}}} for the names parent_cpp_pda,
parent_vanilla, finetuned_cpp_pda, finetuned_vanilla: bag-eval's pooled figures (depth 1-10 m, the frames
every model was scored on). The report adds the targets (docs/MOUNT_TRANSFER.md) and whether each holds,
frames, sizes, wall times and the machine. Standard library only (no torch).
"""
import argparse
import datetime
import json
import os
import platform
import shutil
import sys

MODELS = ["parent_cpp_pda", "parent_vanilla", "finetuned_cpp_pda", "finetuned_vanilla"]
MOUNTS = ["mount_a", "mount_b"]


def fail(msg):
    print("mount_transfer_report: " + msg, file=sys.stderr)
    sys.exit(1)


def read_config(work):
    cfg = {}
    path = os.path.join(work, "config.txt")
    if not os.path.exists(path):
        fail("no %s: not a mount_transfer.sh intermediate folder" % path)
    with open(path, encoding="utf-8") as f:
        for line in f:
            if "=" in line:
                k, v = line.rstrip("\n").split("=", 1)
                cfg[k] = v
    return cfg


def read_eval(work, mount):
    path = os.path.join(work, "evals", "test_" + mount[-1], "metrics.json")
    if not os.path.exists(path):
        fail("no %s (the bag-eval step of %s)" % (path, mount))
    with open(path, encoding="utf-8") as f:
        return path, json.load(f)


def scores(metrics, path):
    out = {}
    for m in metrics["models"]:
        pooled = m["metrics"]["pooled"]
        out[m["label"]] = {"abs_rel": pooled["abs_rel"], "delta1": pooled["delta1"],
                           "frames": m["counts"]["frames_scored"]}
    missing = [n for n in MODELS if n not in out]
    if missing:
        fail("%s has no score for %s" % (path, ", ".join(missing)))
    for n in MODELS:
        if out[n]["abs_rel"] is None or out[n]["frames"] == 0:
            fail("%s: %s scored no frame" % (path, n))
    return out


def pitch_bins(metrics, label):
    for m in metrics["models"]:
        if m["label"] == label:
            return [(b["label"], b["frames_used"]) for b in m["metrics"]["breakdown"]["pitch"] if b["frames_used"]]
    return []


def step_times(work):
    times = []
    path = os.path.join(work, "logs", "times.txt")
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            for line in f:
                name, _, secs = line.rstrip("\n").rpartition("\t")
                if name:
                    times.append((name, int(secs)))
    return times


def load_range(work):
    loads = []
    path = os.path.join(work, "logs", "progress.log")
    if os.path.exists(path):
        with open(path, encoding="utf-8") as f:
            for line in f:
                parts = line.split()
                if len(parts) > 2 and parts[1] == "load":
                    try:
                        loads.append(float(parts[2]))
                    except ValueError:
                        pass
    return loads


def cpu_model():
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    cfg = read_config(a.work)
    evals = {m: read_eval(a.work, m) for m in MOUNTS}
    s = {m: scores(evals[m][1], evals[m][0]) for m in MOUNTS}

    mount_a = [float(cfg["HA"]), float(cfg["PA"])]
    mount_b = [float(cfg["HB"]), float(cfg["PB"])]
    result = {"mount_a": mount_a, "mount_b": mount_b, "steps": int(cfg["STEPS"]),
              "models": {n: {m: {"abs_rel": s[m][n]["abs_rel"], "delta1": s[m][n]["delta1"]} for m in MOUNTS}
                         for n in MODELS}}

    def ar(n, m):
        return s[m][n]["abs_rel"]

    # The targets of docs/MOUNT_TRANSFER.md.
    targets = [
        ("fine-tuning on A improves the CPP model on A",
         ar("finetuned_cpp_pda", "mount_a") < ar("parent_cpp_pda", "mount_a"),
         "%.4f -> %.4f" % (ar("parent_cpp_pda", "mount_a"), ar("finetuned_cpp_pda", "mount_a"))),
        ("fine-tuning on A improves the RGB-only model on A",
         ar("finetuned_vanilla", "mount_a") < ar("parent_vanilla", "mount_a"),
         "%.4f -> %.4f" % (ar("parent_vanilla", "mount_a"), ar("finetuned_vanilla", "mount_a"))),
        ("on B the fine-tuned CPP model's AbsRel is >= 25 % below the fine-tuned RGB-only model's",
         ar("finetuned_cpp_pda", "mount_b") <= 0.75 * ar("finetuned_vanilla", "mount_b"),
         "%.4f vs %.4f: %+.1f %%" % (ar("finetuned_cpp_pda", "mount_b"), ar("finetuned_vanilla", "mount_b"),
                                     100.0 * (ar("finetuned_cpp_pda", "mount_b") / ar("finetuned_vanilla", "mount_b") - 1))),
        ("on B the fine-tuned CPP model is not worse than its parent by more than 5 %",
         ar("finetuned_cpp_pda", "mount_b") <= 1.05 * ar("parent_cpp_pda", "mount_b"),
         "%.4f vs parent %.4f: %+.1f %%" % (ar("finetuned_cpp_pda", "mount_b"), ar("parent_cpp_pda", "mount_b"),
                                            100.0 * (ar("finetuned_cpp_pda", "mount_b") / ar("parent_cpp_pda", "mount_b") - 1))),
    ]

    os.makedirs(a.out, exist_ok=True)
    png = os.path.join(a.work, "evals", "test_b", "breakdown.png")
    if os.path.exists(png):
        shutil.copyfile(png, os.path.join(a.out, "mount_b_breakdown.png"))

    times = step_times(a.work)
    total = sum(t for _, t in times)
    loads = load_range(a.work)
    frames_a = s["mount_a"]["parent_cpp_pda"]["frames"]
    frames_b = s["mount_b"]["parent_cpp_pda"]["frames"]
    md = []
    md.append("# Mount transfer: mount A %.2f m / %.0f deg -> mount B %.2f m / %.0f deg\n" % tuple(mount_a + mount_b))
    md.append("Fine-tuned on mount A for %d steps (batch %s, `--lr 1e-4 --freeze-bn`), seed %s. bag-eval, pooled over "
              "the frames of each test bag (pose from the simulated IMU, depth 1-10 m): mount A %d frames, mount B %d "
              "frames, both in a room the training never saw.\n" % (result["steps"], cfg["BATCH"], cfg["SEED"],
                                                                   frames_a, frames_b))
    md.append("| model | mount A AbsRel | mount A delta1 | mount B AbsRel | mount B delta1 |")
    md.append("|---|---|---|---|---|")
    for n in MODELS:
        md.append("| %s | %.4f | %.4f | %.4f | %.4f |" % (n, ar(n, "mount_a"), s["mount_a"][n]["delta1"],
                                                          ar(n, "mount_b"), s["mount_b"][n]["delta1"]))
    md.append("\n## Targets\n")
    for text, ok, figures in targets:
        md.append("- %s: **%s** (%s)" % (text, "holds" if ok else "does not hold", figures))
    md.append("\n## AbsRel per true pitch bin on mount B\n")
    md.append("![AbsRel per pitch bin, mount B](mount_b_breakdown.png)\n")
    bins = pitch_bins(evals["mount_b"][1], "parent_cpp_pda")
    md.append("Frames per pitch bin on mount B: " + ", ".join("%s: %d" % b for b in bins) +
              " (a rigid mount: the base's tilt on the uneven floor spreads the pitch by a degree or two).\n")
    md.append("## Run\n")
    md.append("- sizes: %s training room(s) x %s s, test bags %s s, %s Hz, %sx%s, validation every %s steps" %
              (cfg["TRAIN_ROOMS"], cfg["TRAIN_SECONDS"], cfg["TEST_SECONDS"], cfg["RATE"], cfg["WIDTH"],
               cfg["HEIGHT"], cfg["VAL_EVERY"]))
    md.append("- wall time of the steps: %.1f min in all; %s" %
              (total / 60.0, ", ".join("%s %d s" % t for t in times)))
    if loads:
        md.append("- machine load (1-min average at each step's start): %.1f to %.1f" % (min(loads), max(loads)))
    md.append("- machine: %s, %d cores, %s %s; report written %s" %
              (cpu_model(), os.cpu_count() or 0, platform.system(), platform.machine(),
               datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")))
    md.append("- per-model details (pose error, coverage, every frame): `intermediate/evals/test_a/`, `intermediate/evals/test_b/`")

    with open(os.path.join(a.out, "report.md"), "w", encoding="utf-8") as f:
        f.write("\n".join(md) + "\n")
    tmp = os.path.join(a.out, "mount_transfer.json.tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        json.dump(result, f, indent=1)
        f.write("\n")
    os.replace(tmp, os.path.join(a.out, "mount_transfer.json"))
    print("\n".join(md[2:2 + len(MODELS) + 2]))
    for text, ok, figures in targets:
        print("%s: %s (%s)" % ("holds" if ok else "DOES NOT HOLD", text, figures))


if __name__ == "__main__":
    main()
