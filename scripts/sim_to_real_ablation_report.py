#!/usr/bin/python3
"""Writes the sim-to-real ablation table (docs/SIM_TO_REAL_ABLATION.md) from the work folder of
scripts/ablate_sim_to_real.sh: per variant, its training (steps, best validation loss, wall time) and its
pooled AbsRel and delta1 on the robot models' Natural and Uniform test sets over 1-10 m and 0.25-1 m,
with the change against the variant without either measure. Standard library only:

    /usr/bin/python3 scripts/sim_to_real_ablation_report.py --work build_ablation --out docs/SIM_TO_REAL_ABLATION.md
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from robot_training_report import fmt, metric, parse_log, read_config  # noqa: E402

VARIANTS = [("none", "off", "off"), ("photometric", "off", "all"), ("realism", "all", "off"), ("both", "all", "all")]
TESTS = [("natural_test", "range_1_10", "Natural 1-10 m"), ("uniform_test", "range_1_10", "Uniform 1-10 m"),
         ("natural_test", "range_0.25_1", "Natural 0.25-1 m"), ("uniform_test", "range_0.25_1", "Uniform 0.25-1 m")]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--work", required=True, help="the ablation's work folder")
    ap.add_argument("--robot-work", default=None, help="the robot training's work folder (for its config)")
    ap.add_argument("--out", required=True, help="markdown to write")
    a = ap.parse_args()
    cfg = read_config(a.work)
    rcfg = read_config(a.robot_work) if a.robot_work else {}
    steps = cfg.get("STEPS", "?")

    rows, base = [], {}
    for name, realism, photo in VARIANTS:
        log = parse_log(os.path.join(a.work, "logs", name + ".log"))
        done = os.path.exists(os.path.join(a.work, "models", name + ".pt.done"))
        best = None
        if log and log["vals"]:
            best = min(v[1] for v in log["vals"])
        figures = []
        for ts, tag, _ in TESTS:
            ar, j = metric(os.path.join(a.work, "evals", "%s--%s--%s.json" % (name, ts, tag)))
            d1 = j["metrics"]["pooled"].get("delta1") if j else None
            figures.append((ar, d1))
            if name == "none":
                base[(ts, tag)] = ar
        rows.append((name, realism, photo, log, done, best, figures))

    out = []
    out.append("# Sim-to-real measures: ablation on a short budget\n")
    out.append("Written by `scripts/sim_to_real_ablation_report.py` from the work folder of "
               "`scripts/ablate_sim_to_real.sh` (rerun it to refresh; it resumes). What ran: the robot models' "
               "recipe (CPP + PDA, %s base 16, 3 poolings, 160 x 120, depth 0.25-10 m with log "
               "normalisation, batch 8 frames, Adam, cosine decay from 1e-3 to 1e-5 after a %s-step "
               "warm-up, one LibTorch thread, Natural training data only) for **%s steps** per variant instead of "
               "the robot models' %s Natural steps plus %s Natural + Uniform steps (docs/TRAINING.md), with the "
               "two sim-to-real measures switched on and off:\n" %
               (cfg.get("ARCH", "unet_lite"), cfg.get("WARMUP", "300"), steps, rcfg.get("STAGE1_STEPS", "2500"),
                rcfg.get("STAGE2_STEPS", "3000")))
    out.append("- generator realism: training data rendered with `padepth synth --realism all` "
               "(the robot training's own data) or with synth's defaults (same preset `interiornet`, "
               "%s frames, seed 21);" % rcfg.get("N_NATURAL", "4000"))
    out.append("- photometric augmentation: `padepth train --photometric all` or none.\n")
    out.append("Test sets: the robot models' (`interiornet` seed 23 and `uniform` seed 24, %s frames each, "
               "rendered with synth's defaults), pooled AbsRel (lower is better) and delta1 (higher is "
               "better); the change is against `none`. These tests look like the defaults-look training "
               "data, so they measure what each measure costs or gains on the synthetic domain itself; "
               "the gain the measures are for, on real cameras, is not measurable here. The validation loss is on "
               "each variant's own training data's validation split (defaults or realism look), so it "
               "compares steps of one variant, not variants.\n" %
               rcfg.get("N_TEST", "600"))
    head = "| variant | realism | photometric | steps | best val. loss |"
    sep = "|---|---|---|---|---|"
    for _, _, label in TESTS:
        head += " %s AbsRel (change) | delta1 |" % label
        sep += "---|---|"
    out.append(head)
    out.append(sep)
    for name, realism, photo, log, done, best, figures in rows:
        st = "–" if not log else ("%d%s" % (log["step"], "" if done else " (running)"))
        line = "| `%s` | %s | %s | %s | %s |" % (name, realism, photo, st, fmt(best, 4))
        for (ts, tag, _), (ar, d1) in zip(TESTS, figures):
            b = base.get((ts, tag))
            ch = "" if (ar is None or b is None or name == "none") else " (%+.1f %%)" % (100.0 * (ar / b - 1.0))
            line += " %s%s | %s |" % (fmt(ar), ch, fmt(d1))
        out.append(line)
    walls = ["`%s` %.1f h" % (r[0], r[3]["wall_s"] / 3600.0) for r in rows if r[3] and r[3]["wall_s"] > 0]
    if walls:
        out.append("\nTraining wall time (one thread each, niced, two side by side on 2 cores): " + ", ".join(walls) + ".")
    out.append("\nCommand: `scripts/ablate_sim_to_real.sh` (after `scripts/train_robot_models.sh` has rendered "
               "its data; `STEPS=N` sets the budget).")
    text = "\n".join(out) + "\n"
    tmp = a.out + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, a.out)


if __name__ == "__main__":
    main()
