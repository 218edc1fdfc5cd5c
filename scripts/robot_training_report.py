#!/usr/bin/python3
"""Writes the robot models' training report (docs/ROBOT_TRAINING.md) from a work folder of
scripts/train_robot_models.sh: validation curves from the training logs, interim test figures of the
best weights so far, and the final test figures. Standard library only; run by the training script
after every monitoring round, or by hand:

    /usr/bin/python3 scripts/robot_training_report.py --work build_robot --out docs/ROBOT_TRAINING.md
"""
import argparse
import glob
import json
import os
import re
import sys

# Stage 1 (Natural only) and stage 2 (Natural + Uniform) of the depth models, then the rest.
MODELS = ["default_cpp_pda.stage1", "default_vanilla.stage1", "default_cpp_pda", "default_vanilla",
          "quality_cpp_pda.stage1", "quality_cpp_pda", "pose_regressor"]
DEPTH_MODELS = ["default_cpp_pda", "default_vanilla", "quality_cpp_pda.stage1", "quality_cpp_pda"]
VAL_RE = re.compile(r"validation at step (\d+): loss ([0-9.eE+-]+)(?: \(pitch ([0-9.]+) deg, roll ([0-9.]+) deg, "
                    r"height ([0-9.]+) m\))?")
STEP_RE = re.compile(r"step (\d+)/(\d+)\s.*\s([0-9.]+) samples/s")
FINISH_RE = re.compile(r"(finished|interrupted) after (\d+) steps .* in ([0-9.]+) s")


def read_config(work):
    cfg = {}
    try:
        with open(os.path.join(work, "config.txt")) as f:
            for line in f:
                if "=" in line:
                    k, v = line.rstrip("\n").split("=", 1)
                    cfg[k] = v
    except OSError:
        pass
    return cfg


def parse_log(path):
    vals, last_step, planned, rate, wall = [], 0, 0, None, 0.0
    try:
        with open(path, errors="replace") as f:
            for line in f:
                m = VAL_RE.search(line)
                if m:
                    vals.append((int(m.group(1)), float(m.group(2)), "[best" in line,
                                 tuple(float(g) for g in m.groups()[2:]) if m.group(3) else None))
                    continue
                m = STEP_RE.search(line)
                if m:
                    last_step, planned, rate = int(m.group(1)), int(m.group(2)), float(m.group(3))
                    continue
                m = FINISH_RE.search(line)
                if m:
                    wall += float(m.group(3))
    except OSError:
        return None
    return {"vals": vals, "step": last_step, "planned": planned, "rate": rate, "wall_s": wall}


def metric(path, key="abs_rel"):
    try:
        with open(path) as f:
            j = json.load(f)
        return j["metrics"]["pooled"][key], j
    except (OSError, KeyError, ValueError):
        return None, None


def fmt(v, nd=3):
    return "–" if v is None else ("%.*f" % (nd, v))


def pitch_tables(work):
    """Pooled AbsRel per 10-degree pitch bin of the final 1-10 m evaluations, a table per test set."""
    out = []
    for ts in ("natural", "uniform"):
        rows, labels = [], []
        for m in DEPTH_MODELS:
            _, j = metric(os.path.join(work, "evals", "%s--%s_test--range_1_10.json" % (m, ts)))
            if j is None:
                continue
            bins = {b["label"]: b for b in j["metrics"].get("breakdown", {}).get("pitch", [])}
            for lb in bins:
                if lb not in labels:
                    labels.append(lb)
            rows.append((m, bins))
        if not rows:
            continue
        labels.sort(key=lambda lb: float(lb.strip("[").split(",")[0]))
        out.append("Per pitch bin, %s test, 1-10 m: pooled AbsRel (frames in the bin):\n" % ts.capitalize())
        out.append("| model | " + " | ".join(lb.replace(" deg", "") for lb in labels) + " |")
        out.append("|---|" + "---|" * len(labels))
        for m, bins in rows:
            cells = []
            for lb in labels:
                b = bins.get(lb)
                cells.append("%s (%d)" % (fmt(b["pooled"]["abs_rel"]), b["frames_used"]) if b else "–")
            out.append("| `%s` | %s |" % (m, " | ".join(cells)))
        out.append("")
    return out


TEST_LABELS = {"natural": "Natural", "uniform": "Uniform", "natural_furniture": "Natural (furnished)",
               "uniform_furniture": "Uniform (furnished)"}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()
    work = os.path.abspath(a.work)
    cfg = read_config(work)
    out = []
    out.append("# Robot models: training progress (sim-to-real recipe)\n")
    out.append("Written by `scripts/train_robot_models.sh` (through `scripts/robot_training_report.py`) while the "
               "training runs; the recipe is in [TRAINING.md](TRAINING.md). Nothing here is final until the "
               "model's row says *done*. Figures are on the project's synthetic sets only.\n")
    if cfg:
        out.append("Configuration: " + ", ".join("%s=%s" % (k, v if v else "(none)") for k, v in cfg.items()) + ".\n")
    flags = cfg.get("SYNTH_FLAGS", "")
    out.append("Training data: Natural = `padepth synth --preset interiornet --count %s --seed 21 %s` (320x240, "
               "f = 300 px), Uniform = `padepth synth --preset uniform --count %s --seed 22 %s`; each folder's "
               "scene-wise `splits/` train / val; Natural + Uniform = the two merged by `scripts/merge_datasets.py`. "
               "Depth models: stage 1 (`MODEL.stage1`) on Natural train, selected by Natural val; stage 2 (the "
               "shipped `MODEL`) from stage 1's weights on Natural + Uniform train, selected by Natural + Uniform "
               "val; `quality_cpp_pda` starts from `default_cpp_pda`'s weights at its larger input, one cosine "
               "cycle (`quality_cpp_pda.stage1`), then a second from its weights (`quality_cpp_pda`). The pose "
               "regressor trains on Natural + Uniform train. Test sets (the issue's targets), rendered with "
               "synth's defaults in rooms of other seeds: Natural test = `--preset interiornet --count %s --seed 23`, "
               "Uniform test = `--preset uniform --count %s --seed 24`, every frame.\n"
               % (cfg.get("N_NATURAL", "?"), flags, cfg.get("N_UNIFORM", "?"), flags, cfg.get("N_TEST", "?"),
                  cfg.get("N_TEST", "?")))
    if cfg.get("SCENES", "procedural") != "procedural":
        out.append("Rooms (SCENES=%s, docs/FURNISHED_ROOMS.md): %s. The furnished test sets are the same presets "
                   "and seeds rendered with `--scenes furniture` (Natural (furnished), Uniform (furnished)).\n"
                   % (cfg["SCENES"], "the Natural and Uniform sets above rendered in furnished rooms instead "
                      "(`--scenes furniture %s`, without the procedural realism flags)" % cfg.get("FURNITURE_SYNTH_FLAGS", "")
                      if cfg["SCENES"] == "furniture" else
                      "each training set is the procedural one above and the same preset and seed rendered in "
                      "furnished rooms (`--scenes furniture %s`), merged" % cfg.get("FURNITURE_SYNTH_FLAGS", "")))

    out.append("## Progress\n")
    out.append("| model | state | step / planned | best validation (step) | inputs/s | wall time so far |")
    out.append("|---|---|---|---|---|---|")
    logs = {}
    for m in MODELS:
        lg = parse_log(os.path.join(work, "logs", m + ".log"))
        logs[m] = lg
        done = os.path.exists(os.path.join(work, "models", m + ".pt.done"))
        if lg is None:
            out.append("| `%s` | not started | – | – | – | – |" % m)
            continue
        best = min(lg["vals"], key=lambda v: v[1]) if lg["vals"] else None
        best_txt = "%.4f (%d)" % (best[1], best[0]) if best else "–"
        if best and best[3]:
            best_txt += ": pitch %.2f deg, roll %.2f deg, height %.3f m" % best[3]
        out.append("| `%s` | %s | %d / %d | %s | %s | %.1f h |" % (
            m, "done" if done else "running or interrupted", lg["step"], lg["planned"], best_txt,
            fmt(lg["rate"], 2), lg["wall_s"] / 3600.0))
    out.append("\nWall time counts finished or interrupted runs of the trainer (niced, on a shared 2-core "
               "machine: it stretches with the load). A stage-1 row planned for more than STAGE1_STEPS ran as "
               "the start of a longer run with the same schedule (STAGE1_HORIZON) and was stopped past "
               "STAGE1_STEPS; its saved weights are those of its best validation at or before STAGE1_STEPS, "
               "what the script's own stage 1 saves.\n")

    out.append("## Validation curves\n")
    out.append("Validation loss every %s steps (depth: L1 on log-normalised depth over 0.25-10 m; pose: mean of "
               "|pitch rad|, |roll rad|, |height m|).\n" % cfg.get("VAL_EVERY", "?"))
    curves = [m for m in MODELS if logs.get(m) and logs[m]["vals"]]
    steps = sorted({v[0] for m in curves for v in logs[m]["vals"]})
    if steps:
        out.append("Each stage counts its own steps.\n")
        out.append("| step | " + " | ".join("`%s`" % m for m in curves) + " |")
        out.append("|---|" + "---|" * len(curves))
        for s in steps:
            row = []
            for m in curves:
                v = [x for x in (logs[m]["vals"] if logs.get(m) else []) if x[0] == s]
                row.append("%.4f%s" % (v[-1][1], " *" if v[-1][2] else "") if v else "")
            out.append("| %d | %s |" % (s, " | ".join(row)))
        out.append("\n`*` = new best (saved).\n")
    else:
        out.append("No validation yet.\n")

    out.append("## Interim test figures\n")
    out.append("The best weights so far on the Uniform test set, pooled AbsRel over 1-10 m "
               "(`padepth eval --depth-range 1,10`; the demonstrators' figure is about 0.30):\n")
    rows = []
    for p in sorted(glob.glob(os.path.join(work, "evals", "interim", "*.json"))):
        name = os.path.basename(p)[:-5]
        mm = re.match(r"(.*)--(uniform|uniform_furniture)_test--range_1_10--best_(\d+)$", name)
        if not mm:
            continue
        v, j = metric(p)
        d1, _ = metric(p, "delta1")
        rows.append((mm.group(1), int(mm.group(3)), mm.group(2), v, d1))
    furnished = any(r[2] != "uniform" for r in rows)
    if rows and not furnished:
        out.append("| model | best step | AbsRel | delta1 |")
        out.append("|---|---|---|---|")
        for r in sorted(rows):
            out.append("| `%s` | %d | %s | %s |" % (r[0], r[1], fmt(r[3]), fmt(r[4])))
        out.append("")
    elif rows:
        out.append("| model | best step | test | AbsRel | delta1 |")
        out.append("|---|---|---|---|---|")
        for r in sorted(rows):
            out.append("| `%s` | %d | %s | %s | %s |" % (r[0], r[1], TEST_LABELS[r[2]], fmt(r[3]), fmt(r[4])))
        out.append("")
    else:
        out.append("None yet.\n")

    out.append("## Final test figures\n")
    out.append("Pooled over all scored pixels; fixed sets (seeds above). Ranges: 1-10 m (targets: "
               "`default_cpp_pda` <= 0.22, `quality_cpp_pda` <= 0.18 on Uniform, each >= 25 % below "
               "`default_vanilla`), 0.25-1 m (near obstacles), 0.25-10 m (the models' range).\n")
    any_final = False
    table = ["| model | test | range | AbsRel | RMSE (m) | delta1 |", "|---|---|---|---|---|---|"]
    for m in DEPTH_MODELS:
        for ts in ("natural", "uniform", "natural_furniture", "uniform_furniture"):
            for tag, label in (("range_1_10", "1-10 m"), ("range_0.25_1", "0.25-1 m"), ("range_0.25_10", "0.25-10 m")):
                p = os.path.join(work, "evals", "%s--%s_test--%s.json" % (m, ts, tag))
                v, j = metric(p)
                if v is None and j is None:
                    continue
                any_final = True
                table.append("| `%s` | %s | %s | %s | %s | %s |" % (m, TEST_LABELS[ts], label, fmt(v),
                                                                     fmt(metric(p, "rmse")[0]), fmt(metric(p, "delta1")[0])))
    out.extend(table if any_final else ["None yet (a model is scored when its training is done).\n"])
    out.append("")
    out.extend(pitch_tables(work))
    with open(a.out + ".tmp", "w") as f:
        f.write("\n".join(out) + "\n")
    os.replace(a.out + ".tmp", a.out)
    print("robot_training_report: wrote %s" % a.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
