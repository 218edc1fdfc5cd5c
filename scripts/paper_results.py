#!/usr/bin/python3
"""Helper of scripts/reproduce_paper.sh (standard library only; run with /usr/bin/python3).

Subcommands:
  prepare   merge the benchmark's subset CSVs into one pose file to render (each pool row once) and
            write one frame list per subset; checks that training, validation and test scenes are
            disjoint and that no subset came back short.
  collect   read the plan (plan.tsv), the eval JSONs, logs and timings of a work folder and write
            the results markdown (docs/RESULTS.md) with its SVG figures and copied PNG plots.
  selftest  run `collect` on a small made-up work folder and check the markdown it writes
            (used by `reproduce_paper.sh --dry-run`; no padepth needed).

The plan is written by reproduce_paper.sh: one tab-separated row per training or evaluation,
columns PLAN_COLUMNS below. Nothing here trains or evaluates; numbers come only from eval JSONs.
"""
import argparse
import csv
import datetime
import glob
import json
import math
import os
import re
import shutil
import statistics
import sys
import tempfile

PLAN_COLUMNS = ["kind", "name", "table", "method", "arch", "mode", "trainset", "seed", "testset",
                "variant", "level", "model", "json", "steps", "batch"]
METRICS = [("abs_rel", "AbsRel", False), ("sq_rel", "SqRel", False), ("rmse", "RMSE", False),
           ("rms_log", "RMSlog", False), ("delta1", "δ<1.25", True), ("delta2", "δ<1.25²", True),
           ("delta3", "δ<1.25³", True)]
SHORT_METRICS = [m for m in METRICS if m[0] in ("abs_rel", "rmse", "delta1")]
NOT_RUN = "*not yet run*"
TESTSET_TITLE = {"natural_test": "Natural test", "uniform_test": "Uniform test",
                 "restricted_test": "Restricted test"}
SUBSET_ROLES = {"train": "train", "val": "validation", "test": "test"}
FINDINGS_FILE = "findings.md"
# ----------------------------------------------------------------------------------------------
# The paper's figures, transcribed from its tables: Zhao, Kong, Fowlkes, "Camera Pose Matters: Improving
# Depth Prediction by Mitigating Pose Distribution Bias", CVPR 2021 (Tables 1-4 as the paper numbers them,
# and the supplement's CPP vs CPP-Clip table). Every entry is one row of the paper as it prints it, three
# decimals: AbsRel, SqRel, RMSlog, delta1, delta2 (the paper gives no RMSE in metres and no delta3 there).
# Keys are our method names, so a paper row lines up with ours; the InteriorNet rows (synthetic renders)
# are the ones set beside our synthetic benchmark, ScanNet and Table 4 (synthetic -> real) where they fit.
# ----------------------------------------------------------------------------------------------
PAPER_CITATION = 'Zhao, Kong, Fowlkes, "Camera Pose Matters", CVPR 2021'
PAPER_KEYS = ("abs_rel", "sq_rel", "rms_log", "delta1", "delta2")


def paper_rows(testsets, rows):
    """rows: method -> one 'AbsRel SqRel RMSlog delta1 delta2' string per test set (the paper's order)."""
    out = {}
    for method, per_test in rows.items():
        out[method] = {}
        for ts, text in zip(testsets, per_test):
            vals = [float(x) for x in text.split()]
            if len(vals) != len(PAPER_KEYS) or len(per_test) != len(testsets):
                raise ValueError("paper figures of %s: expected %d values per test set" % (method, len(PAPER_KEYS)))
            out[method][ts] = dict(zip(PAPER_KEYS, vals))
    return out


T1_TESTS = ("natural_test", "uniform_test")
T2_TESTS = ("restricted_test", "natural_test")
PAPER = {
    # Table 1: trained on Natural, tested on Natural and Uniform.
    "t1": {
        "InteriorNet": paper_rows(T1_TESTS, {
            "Vanilla": (".154 .148 .229 .803 .945", ".183 .146 .250 .724 .926"),
            "+RS": (".192 .203 .267 .726 .918", ".210 .174 .272 .661 .906"),
            "+CDA": (".142 .137 .222 .825 .950", ".172 .125 .238 .738 .934"),
            "+PDA": (".138 .123 .207 .834 .957", ".168 .122 .229 .757 .942"),
            "+Naive": (".132 .145 .219 .835 .944", ".137 .116 .213 .810 .944"),
            "+CPP": (".108 .120 .199 .872 .958", ".106 .088 .183 .876 .961"),
            "+Both": (".095 .101 .180 .898 .966", ".091 .069 .161 .903 .973")}),
        "ScanNet": paper_rows(T1_TESTS, {
            "Vanilla": (".125 .068 .186 .837 .962", ".177 .121 .265 .711 .928"),
            "+RS": (".216 .158 .279 .619 .889", ".218 .168 .300 .630 .881"),
            "+CDA": (".116 .062 .179 .853 .964", ".174 .121 .264 .727 .922"),
            "+PDA": (".115 .059 .171 .860 .970", ".166 .110 .248 .752 .938"),
            "+Naive": (".120 .069 .184 .846 .959", ".173 .127 .255 .755 .923"),
            "+CPP": (".108 .060 .171 .871 .965", ".154 .106 .239 .781 .943"),
            "+Both": (".102 .052 .160 .882 .973", ".143 .097 .230 .809 .952")}),
    },
    # Table 2: trained on Restricted, tested on Restricted and Natural (poses never seen in training).
    "t2": {
        "InteriorNet": paper_rows(T2_TESTS, {
            "Vanilla": (".150 .234 .296 .819 .916", ".265 .368 .412 .538 .767"),
            "+CPP": (".149 .237 .301 .820 .915", ".264 .350 .397 .548 .782"),
            "+CDA": (".139 .228 .286 .830 .922", ".227 .279 .336 .637 .845"),
            "+PDA": (".136 .178 .239 .833 .935", ".237 .266 .295 .652 .878"),
            "+Both": (".131 .170 .237 .839 .936", ".216 .231 .286 .666 .894")}),
        "ScanNet": paper_rows(T2_TESTS, {
            "Vanilla": (".177 .131 .259 .705 .897", ".317 .304 .390 .444 .748"),
            "+CPP": (".169 .125 .258 .726 .897", ".301 .283 .384 .464 .756"),
            "+CDA": (".163 .121 .259 .724 .904", ".289 .266 .371 .467 .771"),
            "+PDA": (".160 .112 .244 .729 .914", ".283 .251 .353 .493 .795"),
            "+Both": (".155 .108 .228 .731 .918", ".277 .245 .348 .504 .804")}),
    },
    # Table 3: state-of-the-art predictors without and with CPP + PDA, trained and tested on Natural;
    # the paper's Table 3 gives AbsRel only (its intermediate one-technique rows are not transcribed).
    "t3": {
        "InteriorNet": {"DORN": {"natural_test": {"abs_rel": .128}},
                        "DORN + CPP + PDA": {"natural_test": {"abs_rel": .085}},
                        "VNL": {"natural_test": {"abs_rel": .131}},
                        "VNL + CPP + PDA": {"natural_test": {"abs_rel": .086}}},
        "ScanNet": {"DORN": {"natural_test": {"abs_rel": .112}},
                    "DORN + CPP + PDA": {"natural_test": {"abs_rel": .093}},
                    "VNL": {"natural_test": {"abs_rel": .115}},
                    "VNL + CPP + PDA": {"natural_test": {"abs_rel": .095}}},
    },
    # Table 4: synthetic to real, trained on InteriorNet Natural, tested on ScanNet Natural / Uniform.
    "t4": {
        "InteriorNet → ScanNet": paper_rows(T1_TESTS, {
            "Vanilla": (".242 .204 .315 .570 .852", ".305 .259 .364 .457 .797"),
            "CDA": (".246 .205 .321 .568 .843", ".316 .288 .391 .433 .771"),
            "PDA": (".239 .198 .311 .575 .857", ".298 .252 .359 .461 .804"),
            "PDA + CPP_pred": (".219 .190 .305 .586 .866", ".273 .231 .346 .548 .835"),
            "PDA + CPP": (".208 .170 .282 .677 .893", ".245 .228 .315 .620 .858")}),
    },
    # Supplement: CPP against CPP-Clip, trained on Natural (AbsRel). Its Vanilla and CPP columns repeat
    # Table 1, which the selftest uses as a check of the transcription.
    "supp": {
        "InteriorNet": {"Vanilla": {"natural_test": {"abs_rel": .154}, "uniform_test": {"abs_rel": .183}},
                        "CPP-Clip": {"natural_test": {"abs_rel": .109}, "uniform_test": {"abs_rel": .111}},
                        "+CPP": {"natural_test": {"abs_rel": .108}, "uniform_test": {"abs_rel": .106}}},
        "ScanNet": {"Vanilla": {"natural_test": {"abs_rel": .125}, "uniform_test": {"abs_rel": .177}},
                    "CPP-Clip": {"natural_test": {"abs_rel": .110}, "uniform_test": {"abs_rel": .157}},
                    "+CPP": {"natural_test": {"abs_rel": .108}, "uniform_test": {"abs_rel": .154}}},
    },
}
PAPER_TABLE_NAME = {"t1": "Table 1", "t2": "Table 2", "t3": "Table 3", "t4": "Table 4", "supp": "supplement"}


def paper_num(v):
    """A paper figure as the paper prints it: three decimals, no leading zero (.091)."""
    s = "%.3f" % v
    return s[1:] if s.startswith("0.") else s


def paper_value(table, dataset, method, testset, key="abs_rel"):
    return PAPER[table][dataset][method][testset][key]


def paper_metric_cells(figures, metrics):
    """Our columns for one paper row: the paper's figure where it has the metric, else empty."""
    return [paper_num(figures[k]) if figures and k in figures else "" for k, _, _ in metrics]


def paper_method_rows(table, testset, methods, metrics, dataset="InteriorNet"):
    """The *paper* rows of a method table (our Table 1 or 2 layout: method, seeds, then metrics)."""
    return [["*paper* " + m, ""] + paper_metric_cells(PAPER[table][dataset][m][testset], metrics)
            for m in methods if m in PAPER[table][dataset]]


def paper_table_caption(table):
    """The line under a table with *paper* rows: which of the paper's tables and rows they are."""
    text = {
        "t1": "%s, Table 1, InteriorNet rows (synthetic renders, the paper's setting nearest ours; trained on its "
              "Natural split). The paper gives no RMSE or δ<1.25³ there, so those cells are empty." % PAPER_CITATION,
        "t2": "%s, Table 2, InteriorNet rows (trained on its Restricted split). The paper gives no RMSE or "
              "δ<1.25³ there, so those cells are empty." % PAPER_CITATION,
        "t3": "%s, Table 3, InteriorNet: two other predictors (DORN, VNL) without and with CPP + PDA, trained "
              "and tested on Natural; the paper's Table 3 gives AbsRel only and has no Uniform test (our Table 3 "
              "tests a compact UNet instead)." % PAPER_CITATION,
        "t4": "%s, Table 4, synthetic to real (trained on InteriorNet Natural, tested on real ScanNet frames), "
              "the paper's only CPP_pred figures; its CPP models also use PDA. The paper gives no RMSE there."
              % PAPER_CITATION,
    }[table]
    return "*paper* rows: " + text + "\n"


def paper_pair(table, dataset, testset, ref, method, label=lambda m: m):
    """(ref figure, method figure, 'REF a → METHOD b, +x %') for the paper's AbsRel; x as our verdicts count it."""
    a, b = paper_value(table, dataset, ref, testset), paper_value(table, dataset, method, testset)
    return a, b, "%s %s → %s %s, %+.0f %%" % (label(ref), paper_num(a), label(method), paper_num(b),
                                               100.0 * (b - a) / a)


def paper_claim(table, testset, ref, method, expect_lower=True):
    """The summary's *paper* cell: the paper's AbsRel of ref -> method on the test set (InteriorNet,
    ScanNet in brackets), and whether its InteriorNet figures show the claim (method lower than ref, or
    higher where the claim is that a method helps less)."""
    def short(m):
        return m.lstrip("+")

    a, b, text = paper_pair(table, "InteriorNet", testset, ref, method, short)
    yes = (b < a) if expect_lower else (b > a)
    s = "%s: %s AbsRel %s (%s, InteriorNet" % ("yes" if yes else "no", TESTSET_TITLE[testset].split()[0], text,
                                               PAPER_TABLE_NAME[table])
    if "ScanNet" in PAPER[table]:
        sa, sb = paper_value(table, "ScanNet", ref, testset), paper_value(table, "ScanNet", method, testset)
        s += "; ScanNet %s → %s" % (paper_num(sa), paper_num(sb))
    return s + ")"


def paper_claim_architectures():
    """The summary's *paper* cell for another architecture: the paper's Table 3 (DORN, VNL; Natural test)."""
    parts, scan = [], []
    for arch in ("DORN", "VNL"):
        a = paper_value("t3", "InteriorNet", arch, "natural_test")
        b = paper_value("t3", "InteriorNet", arch + " + CPP + PDA", "natural_test")
        parts.append("%s %s → %s, %+.0f %%" % (arch, paper_num(a), paper_num(b), 100.0 * (b - a) / a))
        scan.append("%s → %s" % (paper_num(paper_value("t3", "ScanNet", arch, "natural_test")),
                                 paper_num(paper_value("t3", "ScanNet", arch + " + CPP + PDA", "natural_test"))))
    ok = all(paper_value("t3", "InteriorNet", a + " + CPP + PDA", "natural_test") <
             paper_value("t3", "InteriorNet", a, "natural_test") for a in ("DORN", "VNL"))
    return ("%s: Natural AbsRel, adding CPP + PDA: %s (Table 3, InteriorNet; ScanNet %s; the paper tests these "
            "on Natural only)" % ("yes" if ok else "no", "; ".join(parts), ", ".join(scan)))


def paper_claim_predicted_pose():
    """The summary's *paper* cell for CPP_pred: the paper's only such figures, synthetic to real (Table 4)."""
    a, b, text = paper_pair("t4", "InteriorNet → ScanNet", "uniform_test", "Vanilla", "PDA + CPP_pred")
    pda = paper_value("t4", "InteriorNet → ScanNet", "PDA", "uniform_test")
    return ("%s: Uniform AbsRel %s (Table 4, InteriorNet → ScanNet; its model also has PDA, which alone gives %s)"
            % ("yes" if b < a else "no", text, paper_num(pda)))


PAPER_NO_ROW = "not in the paper's Tables 1–4"


def paper_figures_note(cfg):
    """The summary's opening paragraph: where the paper figures come from and how the settings differ."""
    g = cfg.get
    return (
        "Paper figures: the *paper* column and the *paper* rows of the tables quote %s, Tables 1–4 as the paper "
        "numbers them (transcribed into `scripts/paper_results.py`). Beside our synthetic benchmark stand the "
        "paper's InteriorNet rows (synthetic renders, like ours), its ScanNet figures in brackets, and its "
        "synthetic → real Table 4 (InteriorNet → ScanNet) for the predicted pose; the paper's Table 3 compares "
        "other predictors (DORN, VNL) than ours. The settings differ: the paper trains on InteriorNet / ScanNet, "
        "10,800 training images at 240 x 320 px, on a GPU, to convergence (200 epochs in the authors' code); we "
        "train on generated rooms at %s x %s px for %s optimiser steps on a CPU, small UNets (base width %s). "
        "Absolute errors are "
        "therefore not comparable, only the direction and rough size of each effect. Verdicts compare pooled "
        "AbsRel means; the noise band is explained under [Discussion](#discussion).\n"
        % (PAPER_CITATION, g("W", "?"), g("H", "?"), g("STEPS", "?"), g("BASE", "?")))


# Facts about the authors' own protocol, from their public code (github.com/yunhan-zhao/CPP: README.md,
# train.py, training/PDA_training.py, pda_aug.py), for the comparison of training budgets.
PAPER_PROTOCOL = (
    "- *The authors' protocol* (their public code, github.com/yunhan-zhao/CPP: README, `train.py`, "
    "`training/PDA_training.py`, `pda_aug.py`): InteriorNet subsets of 10 800 training and 1 080 test images "
    "at 240 x 320 px, 200 epochs (batch 12 in the README's command, 16 by default), Adam lr 1e-3, betas "
    "0.5 / 0.999, L1 on depth normalised to [-1, 1] over 1–10 m. PDA perturbs the three Euler angles by "
    "U[-0.1, 0.1] rad and trains on the original and the warped view in the same step — the scheme and "
    "scale we use. Their training script keeps the checkpoint with the lowest loss on the test list it is "
    "given; we select on a validation list instead.\n")
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#17becf"]


# ----------------------------------------------------------------------------------------------
# prepare
# ----------------------------------------------------------------------------------------------
def read_pose_csv(path):
    """Returns (meta lines, header line, rows as dict id -> (scene_id, raw line))."""
    meta, header, rows = [], None, {}
    with open(path, newline="") as f:
        for line in f:
            line = line.rstrip("\r\n")
            if not line.strip():
                continue
            if header is None and line.startswith("#"):
                meta.append(line)
                continue
            if header is None:
                header = line
                cols = [c.strip() for c in header.split(",")]
                if cols[:2] != ["id", "scene_id"]:
                    sys.exit("paper_results prepare: %s: expected a header starting id,scene_id" % path)
                continue
            fields = line.split(",")
            rows[int(fields[0])] = (int(fields[1]), line)
    if header is None:
        sys.exit("paper_results prepare: %s: no header row" % path)
    return meta, header, rows


def read_pose_header(path):
    meta = []
    with open(path, newline="") as f:
        for line in f:
            line = line.rstrip("\r\n")
            if line.startswith("#"):
                meta.append(line)
            elif line.strip():
                return meta, line
    sys.exit("paper_results prepare: %s: no header row" % path)


def cmd_prepare(a):
    pool_meta, pool_header = read_pose_header(a.pool)
    union = {}
    scenes = {}
    counts = {}
    for spec in a.subset:
        name, _, path = spec.partition("=")
        meta, header, rows = read_pose_csv(path)
        if header != pool_header:
            sys.exit("paper_results prepare: %s has another column header than the pool" % path)
        want = None
        for m in meta:
            if m.startswith("# subset.count="):
                want = int(m.split("=", 1)[1])
        if want is not None and len(rows) != want:
            sys.exit("paper_results prepare: %s holds %d rows but %d were asked for" % (path, len(rows), want))
        counts[name] = len(rows)
        scenes[name] = set(s for s, _ in rows.values())
        os.makedirs(a.lists_dir, exist_ok=True)
        with open(os.path.join(a.lists_dir, name + ".txt"), "w") as f:
            f.write("# %s: %d frames in %d scenes, from %s\n" % (name, len(rows), len(scenes[name]),
                                                                 os.path.basename(path)))
            for i in sorted(rows):
                f.write("%d\n" % i)
        for i, (s, line) in rows.items():
            if i in union and union[i][1] != line:
                sys.exit("paper_results prepare: pool row %d differs between subsets" % i)
            union[i] = (s, line)
    # Scene-wise disjointness: every training / validation subset against every test subset, and
    # training against validation (CONVENTIONS.md: train and test from disjoint scenes).
    role = {n: n.rsplit("_", 1)[-1] for n in scenes}
    problems = []
    for n1 in scenes:
        for n2 in scenes:
            if n1 < n2 and role[n1] != role[n2]:
                shared = scenes[n1] & scenes[n2]
                if shared:
                    problems.append("%s and %s share %d scene(s), e.g. %d" % (n1, n2, len(shared), min(shared)))
    if problems:
        sys.exit("paper_results prepare: subsets are not split by scene: " + "; ".join(problems))
    tmp = a.union + ".tmp"
    with open(tmp, "w") as f:
        for m in pool_meta:
            f.write(m + "\n")
        f.write("# benchmark.subsets=%s\n" % ",".join("%s:%d" % (n, counts[n]) for n in sorted(counts)))
        f.write(pool_header + "\n")
        for i in sorted(union):
            f.write(union[i][1] + "\n")
    os.replace(tmp, a.union)
    print("paper_results prepare: %d distinct frames to render (%s); scenes disjoint across train / val / test"
          % (len(union), ", ".join("%s %d" % (n, counts[n]) for n in sorted(counts))))


# ----------------------------------------------------------------------------------------------
# collect: loading
# ----------------------------------------------------------------------------------------------
def read_plan(path):
    rows = []
    if not os.path.isfile(path):
        return rows
    with open(path) as f:
        for line in f:
            line = line.rstrip("\n")
            if not line or line.startswith("#"):
                continue
            fields = line.split("\t")
            if len(fields) != len(PLAN_COLUMNS):
                sys.exit("paper_results: %s: %d fields, expected %d: %r" % (path, len(fields), len(PLAN_COLUMNS), line))
            rows.append(dict(zip(PLAN_COLUMNS, fields)))
    return rows


def read_kv(path):
    out = {}
    if os.path.isfile(path):
        with open(path) as f:
            for line in f:
                if "=" in line and not line.startswith("#"):
                    k, v = line.rstrip("\n").split("=", 1)
                    out[k.strip()] = v.strip()
    return out


def load_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def metric(doc, key, baseline=False):
    try:
        m = doc["baseline"]["metrics"] if baseline else doc["metrics"]
        v = m["pooled"][key]
        return None if v is None else float(v)
    except (KeyError, TypeError):
        return None


def read_times(path):
    """times.tsv: label, start_epoch, wall_s, user_s, sys_s, rc (one row per command run)."""
    out = []
    if os.path.isfile(path):
        with open(path) as f:
            for line in f:
                p = line.rstrip("\n").split("\t")
                if len(p) >= 6 and p[0] != "label":
                    try:
                        out.append({"label": p[0], "start": float(p[1]), "wall": float(p[2]),
                                    "user": float(p[3]), "sys": float(p[4]), "rc": int(p[5])})
                    except ValueError:
                        pass
    return out


STEP_RE = re.compile(r"per step: ([0-9.]+) s compute, ([0-9.]+) s waiting for data.*validation ([0-9.]+) s")
FIN_RE = re.compile(r"(finished|interrupted) after (\d+) steps .* in ([0-9.]+) s")


def train_log_stats(path):
    """Per-step compute / wait, validation seconds and steps of each run recorded in a training log."""
    runs = []
    if not os.path.isfile(path):
        return runs
    cur = {}
    with open(path, errors="replace") as f:
        for line in f:
            m = FIN_RE.search(line)
            if m:
                cur = {"status": m.group(1), "steps_total": int(m.group(2)), "wall": float(m.group(3))}
            m = STEP_RE.search(line)
            if m and cur:
                cur.update(compute=float(m.group(1)), wait=float(m.group(2)), validation=float(m.group(3)))
                runs.append(cur)
                cur = {}
    return runs


# ----------------------------------------------------------------------------------------------
# collect: statistics and formatting
# ----------------------------------------------------------------------------------------------
def mean_sd(values):
    vals = [v for v in values if v is not None and not math.isnan(v)]
    if not vals:
        return None, None, 0
    if len(vals) == 1:
        return vals[0], None, 1
    return statistics.mean(vals), statistics.stdev(vals), len(vals)


def fmt_num(v, key):
    if v is None:
        return "n/a"
    if key.startswith("delta"):
        return "%.3f" % v
    if key == "rmse":
        return "%.3f" % v
    return "%.4f" % v


def fmt_ms(vals, key):
    m, sd, n = mean_sd(vals)
    if n == 0:
        return NOT_RUN
    if sd is None:
        return fmt_num(m, key)
    return "%s ± %s" % (fmt_num(m, key), fmt_num(sd, key))


def md_table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    for r in rows:
        out.append("| " + " | ".join(str(c) for c in r) + " |")
    return "\n".join(out) + "\n"


def same(key, have, want):
    if key == "level":
        try:
            return abs(float(have) - float(want)) < 1e-9
        except (TypeError, ValueError):
            return False
    return have == str(want)


class Results:
    def __init__(self, work):
        self.work = work
        self.plan = read_plan(os.path.join(work, "plan.tsv"))
        self.docs = {}
        for r in self.plan:
            if r["kind"] == "eval":
                d = load_json(r["json"])
                if d is not None:
                    self.docs[r["name"]] = d

    def evals(self, **match):
        out = []
        for r in self.plan:
            if r["kind"] != "eval":
                continue
            if all(same(k, r.get(k), v) for k, v in match.items()):
                out.append(r)
        return out

    def values(self, key, baseline=False, **match):
        """(values over seeds that have a result, number of planned seeds)."""
        rows = self.evals(**match)
        vals = [metric(self.docs[r["name"]], key, baseline) for r in rows if r["name"] in self.docs]
        return [v for v in vals if v is not None], len(rows)

    def cell(self, key, baseline=False, **match):
        vals, planned = self.values(key, baseline, **match)
        if planned == 0:
            return "—"
        s = fmt_ms(vals, key)
        if vals and len(vals) < planned:
            s += " (%d/%d seeds)" % (len(vals), planned)
        return s

    def seeds_cell(self, **match):
        rows = self.evals(**match)
        done = sum(1 for r in rows if r["name"] in self.docs)
        return "%d/%d" % (done, len(rows)) if rows else "—"


def compare(res, key, method, ref, **match):
    """Difference method - ref of the metric mean with a rough noise band (see the Discussion text)."""
    return compare_sets(res, key, dict(match, method=method), dict(match, method=ref))


def compare_sets(res, key, match_a, match_b):
    a, _ = res.values(key, **match_a)
    b, _ = res.values(key, **match_b)
    if not a or not b:
        return None
    ma, sa, ka = mean_sd(a)
    mb, sb, kb = mean_sd(b)
    pooled = [s for s in (sa, sb) if s is not None]
    if not pooled:
        return {"delta": ma - mb, "rel": (ma - mb) / mb if mb else float("nan"), "band": None,
                "n": (ka, kb)}
    sd = max(pooled)  # a single-seed configuration borrows the other side's seed spread
    band = 2.0 * math.sqrt((sa if sa is not None else sd) ** 2 / ka + (sb if sb is not None else sd) ** 2 / kb)
    return {"delta": ma - mb, "rel": (ma - mb) / mb if mb else float("nan"), "band": band, "n": (ka, kb)}


def verdict_text(c, higher_better=False):
    if c is None:
        return NOT_RUN
    better = c["delta"] > 0 if higher_better else c["delta"] < 0
    word = "lower error" if better else "higher error"
    if c["delta"] == 0:
        word = "no change"
    s = "%s by %.1f %% (Δ %+.4f" % (word, abs(100.0 * c["rel"]), c["delta"])
    if c["band"] is None:
        s += "; single seed on both sides, no spread)"
    elif abs(c["delta"]) > c["band"]:
        s += ", beyond the seed-noise band ±%.4f)" % c["band"]
    else:
        s += ", within the seed-noise band ±%.4f: not distinguishable)" % c["band"]
    return s


# ----------------------------------------------------------------------------------------------
# collect: figures (hand-written SVG; no plotting library)
# ----------------------------------------------------------------------------------------------
def svg_line_chart(path, title, xlabel, ylabel, series, bars=None, bar_label=None, hlines=None, xticks=None):
    """series: list of (name, [(x, y)]) ; bars: [(x_lo, x_hi, fraction)] drawn in grey behind;
    hlines: [(name, y)] dashed reference lines."""
    W, H, L, R, T, B = 760, 400, 70, 170, 40, 50
    xs = [x for _, pts in series for x, _ in pts] + ([b[0] for b in bars] + [b[1] for b in bars] if bars else [])
    ys = [y for _, pts in series for _, y in pts] + ([y for _, y in hlines] if hlines else [])
    if not xs or not ys:
        return False
    x0, x1 = min(xs), max(xs)
    if x1 == x0:
        x1 = x0 + 1
    y0, y1 = 0.0, max(ys) * 1.1 or 1.0

    def px(x):
        return L + (x - x0) / (x1 - x0) * (W - L - R)

    def py(y):
        return H - B - (y - y0) / (y1 - y0) * (H - T - B)

    e = ['<svg xmlns="http://www.w3.org/2000/svg" width="%d" height="%d" font-family="sans-serif" font-size="12">'
         % (W, H), '<rect width="100%" height="100%" fill="white"/>',
         '<text x="%d" y="22" font-size="14" font-weight="bold">%s</text>' % (L, esc(title))]
    if bars:
        top = max(b[2] for b in bars) or 1.0
        for lo, hi, frac in bars:
            h = frac / top * (H - T - B) * 0.9
            e.append('<rect x="%.1f" y="%.1f" width="%.1f" height="%.1f" fill="#dddddd"/>'
                     % (px(lo) + 1, H - B - h, max(0.5, px(hi) - px(lo) - 2), h))
    # axes and grid
    for i in range(6):
        yv = y0 + (y1 - y0) * i / 5
        e.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="#eeeeee"/>' % (L, py(yv), W - R, py(yv)))
        e.append('<text x="%d" y="%.1f" text-anchor="end">%.3g</text>' % (L - 6, py(yv) + 4, yv))
    for xv in (xticks if xticks is not None else sorted(set(x for _, pts in series for x, _ in pts))):
        e.append('<text x="%.1f" y="%d" text-anchor="middle">%g</text>' % (px(xv), H - B + 16, xv))
    e.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="black"/>' % (L, H - B, W - R, H - B))
    e.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="black"/>' % (L, T, L, H - B))
    e.append('<text x="%.1f" y="%d" text-anchor="middle">%s</text>' % ((L + W - R) / 2, H - 10, esc(xlabel)))
    e.append('<text x="16" y="%.1f" text-anchor="middle" transform="rotate(-90 16 %.1f)">%s</text>'
             % ((T + H - B) / 2, (T + H - B) / 2, esc(ylabel)))
    legend_y = T + 10
    for k, (name, yv) in enumerate(hlines or []):
        c = COLOURS[(len(series) + k) % len(COLOURS)]
        e.append('<line x1="%d" y1="%.1f" x2="%d" y2="%.1f" stroke="%s" stroke-dasharray="6,4"/>'
                 % (L, py(yv), W - R, py(yv), c))
        e.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="%s" stroke-dasharray="6,4"/>'
                 % (W - R + 10, legend_y, W - R + 30, legend_y, c))
        e.append('<text x="%d" y="%d">%s</text>' % (W - R + 35, legend_y + 4, esc(name)))
        legend_y += 18
    for k, (name, pts) in enumerate(series):
        c = COLOURS[k % len(COLOURS)]
        pts = sorted(pts)
        if len(pts) > 1:
            e.append('<polyline fill="none" stroke="%s" stroke-width="2" points="%s"/>'
                     % (c, " ".join("%.1f,%.1f" % (px(x), py(y)) for x, y in pts)))
        for x, y in pts:
            e.append('<circle cx="%.1f" cy="%.1f" r="3" fill="%s"/>' % (px(x), py(y), c))
        e.append('<line x1="%d" y1="%d" x2="%d" y2="%d" stroke="%s" stroke-width="2"/>'
                 % (W - R + 10, legend_y, W - R + 30, legend_y, c))
        e.append('<text x="%d" y="%d">%s</text>' % (W - R + 35, legend_y + 4, esc(name)))
        legend_y += 18
    if bars and bar_label:
        e.append('<rect x="%d" y="%d" width="20" height="10" fill="#dddddd"/>' % (W - R + 10, legend_y - 5))
        e.append('<text x="%d" y="%d">%s</text>' % (W - R + 35, legend_y + 4, esc(bar_label)))
    e.append("</svg>")
    with open(path, "w") as f:
        f.write("\n".join(e) + "\n")
    return True


def esc(s):
    return str(s).replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def pitch_hist(frames_csv, list_path):
    """10-degree pitch bin -> frame count for the frames of a list (CONVENTIONS.md binning)."""
    if not (os.path.isfile(frames_csv) and os.path.isfile(list_path)):
        return {}
    ids = set()
    with open(list_path) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                ids.add(int(line))
    hist = {}
    with open(frames_csv, newline="") as f:
        for row in csv.DictReader(f):
            if int(row["id"]) in ids:
                b = int(math.floor(math.degrees(float(row["pitch_rad"])) / 10.0))
                hist[b] = hist.get(b, 0) + 1
    return hist


def list_stats(frames_csv, list_path):
    if not (os.path.isfile(frames_csv) and os.path.isfile(list_path)):
        return None
    ids = set()
    with open(list_path) as f:
        for line in f:
            line = line.strip()
            if line and not line.startswith("#"):
                ids.add(int(line))
    pitch, height, roll, scenes = [], [], [], set()
    with open(frames_csv, newline="") as f:
        for row in csv.DictReader(f):
            if int(row["id"]) in ids:
                pitch.append(math.degrees(float(row["pitch_rad"])))
                roll.append(math.degrees(float(row["roll_rad"])))
                height.append(float(row["cam_height_m"]))
                scenes.add(int(row["scene_id"]))
    if not pitch:
        return None
    return {"frames": len(pitch), "scenes": len(scenes), "pitch": (min(pitch), statistics.mean(pitch), max(pitch)),
            "roll_sd": statistics.pstdev(roll), "height": (min(height), statistics.mean(height), max(height)),
            "tilted": sum(1 for p in pitch if p < 60 or p > 120) / len(pitch)}


# ----------------------------------------------------------------------------------------------
# collect: the document
# ----------------------------------------------------------------------------------------------
def cmd_collect(a):
    work = os.path.abspath(a.work)
    res = Results(work)
    cfg = read_kv(os.path.join(work, "config.txt"))
    quick = cfg.get("MODE", a.mode) == "quick"
    out_md = os.path.abspath(a.out)
    assets = os.path.abspath(a.assets)
    os.makedirs(assets, exist_ok=True)
    rel_assets = os.path.relpath(assets, os.path.dirname(out_md))
    data_dir = os.path.join(work, "bench", "data")
    lists = os.path.join(work, "bench", "lists")
    frames_csv = os.path.join(data_dir, "frames.csv")
    evals_planned = [r for r in res.plan if r["kind"] == "eval"]
    trains_planned = [r for r in res.plan if r["kind"] in ("train", "pose")]
    trains_done = [r for r in trains_planned if os.path.isfile(r["model"] + ".done")]
    L = []
    w = L.append

    # ---- title and status ----
    if quick:
        w("# Paper reproduction — SMOKE RUN (`--quick`), NOT RESULTS\n")
        w("> **This is a smoke test of `scripts/reproduce_paper.sh --quick`:** tiny sets (%s training frames), "
          "%s optimiser steps per model, one seed. It shows that every stage of the pipeline runs end to end "
          "and how long each step takes; **its numbers say nothing about the paper's claims** and must not "
          "be quoted. The real results are `docs/RESULTS.md` (full run).\n"
          % (cfg.get("N_NAT_TRAIN", "?"), cfg.get("STEPS", "?")))
    else:
        w("# Reproducing *Camera Pose Matters* (Zhao, Kong, Fowlkes, CVPR 2021) on the synthetic benchmark\n")
    done_evals = sum(1 for r in evals_planned if r["name"] in res.docs)
    w("Status: **%d of %d evaluations** and **%d of %d trainings** done (work folder `%s`). Written by "
      "`scripts/paper_results.py collect` on %s UTC; every number below is read from an eval JSON of "
      "`padepth eval`. Cells marked %s have no result yet.\n"
      % (done_evals, len(evals_planned), len(trains_done), len(trains_planned), display_path(work),
         datetime.datetime.utcnow().strftime("%Y-%m-%d %H:%M"), NOT_RUN))
    if not quick and done_evals < len(evals_planned):
        w("> **Incomplete: %d of %d evaluations not yet run.** Tables, verdicts and figures below cover only "
          "what has finished; `scripts/reproduce_paper.sh` continues the run.\n" % (len(evals_planned) - done_evals,
                                                                                   len(evals_planned)))
    if not res.plan:
        w("**No plan found** (`%s/plan.tsv`): run `scripts/reproduce_paper.sh%s` first.\n"
          % (display_path(work), " --quick" if quick else ""))

    # ---- claims summary ----
    w("## Summary: the paper's claims against ours\n")
    w(paper_figures_note(cfg))
    claims = [
        ("CPP lowers the error on a test set whose pose distribution differs from training",
         paper_claim("t1", "uniform_test", "Vanilla", "+CPP"),
         compare(res, "abs_rel", "+CPP", "Vanilla", table="t1", testset="uniform_test")),
        ("PDA lowers the error on that test set",
         paper_claim("t1", "uniform_test", "Vanilla", "+PDA"),
         compare(res, "abs_rel", "+PDA", "Vanilla", table="t1", testset="uniform_test")),
        ("CPP + PDA together (Both) beat each alone (vs +CPP)",
         paper_claim("t1", "uniform_test", "+CPP", "+Both"),
         compare(res, "abs_rel", "+Both", "+CPP", table="t1", testset="uniform_test")),
        ("Resampling (RS) by pitch helps on the uniform test", paper_claim("t1", "uniform_test", "Vanilla", "+RS"),
         compare(res, "abs_rel", "+RS", "Vanilla", table="t1", testset="uniform_test")),
        ("Crop augmentation (CDA) helps less than PDA (CDA vs PDA)",
         paper_claim("t1", "uniform_test", "+PDA", "+CDA", expect_lower=False),
         compare(res, "abs_rel", "+CDA", "+PDA", table="t1", testset="uniform_test")),
        ("Naive pose channels help less than CPP (Naive vs CPP)",
         paper_claim("t1", "uniform_test", "+CPP", "+Naive", expect_lower=False),
         compare(res, "abs_rel", "+Naive", "+CPP", table="t1", testset="uniform_test")),
        ("Never-seen poses: Restricted-trained Both beats Vanilla on the Natural test",
         paper_claim("t2", "natural_test", "Vanilla", "+Both"),
         compare(res, "abs_rel", "+Both", "Vanilla", table="t2", testset="natural_test")),
        ("Another architecture (compact): CPP + PDA beats its vanilla (uniform test)",
         paper_claim_architectures(),
         compare(res, "abs_rel", "Compact +Both", "Compact Vanilla", table="t3", testset="uniform_test")),
        ("The pose alone carries depth: blind model beats the average depth map (natural test)",
         PAPER_NO_ROW, compare_blind(res, "natural_test")),
        ("A predicted pose still helps: CPP_pred vs Vanilla (uniform test)", paper_claim_predicted_pose(),
         compare_sets(res, "abs_rel", dict(table="pred", testset="uniform_test"),
                      dict(table="t1", method="Vanilla", testset="uniform_test"))),
    ]
    w(md_table(["question", "paper", "ours (pooled AbsRel)"], [(q, p, verdict_text(c)) for q, p, c in claims]))
    if quick:
        w("\n*(Smoke run: these verdicts are computed from %s-step models and mean nothing.)*\n" % cfg.get("STEPS", "?"))
    elif os.path.isfile(os.path.join(assets, FINDINGS_FILE)):
        # The verdicts only compare the tables' models; what was learned beyond them is hand-written.
        w("\nThese verdicts compare the tables' models, all trained for the same %s steps. The hand-written "
          "*Findings* section below explains them and adds what the tables cannot show (experiments "
          "outside the plan, such as longer training).\n" % cfg.get("STEPS", "?"))

    # ---- setup ----
    w("## Setup\n")
    w(setup_text(cfg, quick))
    st_rows = []
    for name in ["natural_train", "natural_val", "natural_test", "uniform_test", "restricted_train",
                 "restricted_val", "restricted_test"]:
        s = list_stats(frames_csv, os.path.join(lists, name + ".txt"))
        if s is None:
            st_rows.append((name, NOT_RUN, "", "", "", "", ""))
        else:
            st_rows.append((name, s["frames"], s["scenes"], "%.1f / %.1f / %.1f" % s["pitch"],
                            "%.1f %%" % (100 * s["tilted"]), "%.2f" % s["roll_sd"], "%.2f / %.2f / %.2f" % s["height"]))
    w("Benchmark subsets as rendered (from `bench/data/frames.csv` and the lists):\n")
    w(md_table(["subset", "frames", "scenes", "pitch min / mean / max (deg)", "pitch <60 or >120 deg",
                "roll sd (deg)", "height min / mean / max (m)"], st_rows))
    w("\n")

    # ---- tables ----
    def method_table(table, testset, methods, metrics=METRICS):
        rows = []
        for mth in methods:
            rows.append([mth, res.seeds_cell(table=table, method=mth, testset=testset)] +
                        [res.cell(k, table=table, method=mth, testset=testset) for k, _, _ in metrics])
        rows += paper_method_rows(table, testset, methods, metrics)
        hdr = ["method", "seeds"] + ["%s %s" % (lab, "↑" if up else "↓") for _, lab, up in metrics]
        return md_table(hdr, rows)

    t1 = ["Vanilla", "+RS", "+CDA", "+PDA", "+Naive", "+CPP", "+Both"]
    w("## Table 1: trained on Natural, tested on Natural and Uniform\n")
    w("UNet, pooled metrics over all valid pixels of the test set (the paper's headline), mean ± sample "
      "standard deviation over seeds (no ± = one seed).\n")
    for ts in ["natural_test", "uniform_test"]:
        w("**%s**\n\n" % TESTSET_TITLE[ts])
        w(method_table("t1", ts, t1))
        w(paper_table_caption("t1"))
        w("\n")
    w("## Table 2: trained on Restricted, tested on Restricted and Natural\n")
    w("Restricted = pitch 85–95 deg, |roll| ≤ 5 deg, height 1.45–1.55 m; the Natural test holds poses "
      "never seen in training.\n")
    for ts in ["restricted_test", "natural_test"]:
        w("**%s**\n\n" % TESTSET_TITLE[ts])
        w(method_table("t2", ts, ["Vanilla", "+CPP", "+CDA", "+PDA", "+Both"]))
        w(paper_table_caption("t2"))
        w("\n")
    w("## Table 3: a second architecture (compact, depthwise-separable UNet)\n")
    rows = []
    for mth, tab in [("Vanilla", "t1"), ("+Both", "t1"), ("Compact Vanilla", "t3"), ("Compact +Both", "t3")]:
        row = [mth if tab == "t3" else "UNet " + mth, res.seeds_cell(table=tab, method=mth, testset="natural_test")]
        for ts in ["natural_test", "uniform_test"]:
            row += [res.cell(k, table=tab, method=mth, testset=ts) for k, _, _ in SHORT_METRICS]
        rows.append(row)
    for mth, figs in PAPER["t3"]["InteriorNet"].items():
        rows.append(["*paper* " + mth, ""] + [c for ts in ["natural_test", "uniform_test"]
                                              for c in paper_metric_cells(figs.get(ts), SHORT_METRICS)])
    w(md_table(["model", "seeds"] + ["%s %s" % (TESTSET_TITLE[ts].split()[0], lab) for ts in
                                      ["natural_test", "uniform_test"] for _, lab, _ in SHORT_METRICS], rows))
    w(paper_table_caption("t3"))
    w("\nThe UNet rows repeat Table 1 for comparison (same runs).\n\n")

    # ---- blind ----
    w("## Blind predictor (CPP map only) vs the average depth map\n")
    w("The blind model sees only the CPP map of the true pose, no image. The average depth map is the "
      "per-pixel mean depth of the Natural training frames (`padepth eval --baseline-list`), scored on the "
      "same test frames.\n\n")
    rows = []
    for label, kw, base in [("Blind (CPP only)", {"table": "blind"}, False),
                            ("Average depth map (training set)", {"table": "blind"}, True),
                            ("Vanilla (RGB), for reference", {"table": "t1", "method": "Vanilla"}, False)]:
        row = [label]
        for ts in ["natural_test", "uniform_test"]:
            row += [res.cell(k, baseline=base, testset=ts, **kw) for k, _, _ in SHORT_METRICS]
        rows.append(row)
    rows.append(["*paper*", PAPER_NO_ROW] + [""] * 5)
    w(md_table(["predictor"] + ["%s %s" % (TESTSET_TITLE[ts].split()[0], lab) for ts in
                                ["natural_test", "uniform_test"] for _, lab, _ in SHORT_METRICS], rows))
    w("\n")

    # ---- noise ----
    w("## Noise resilience of CPP (trained on Natural)\n")
    w("Uniform noise in [−x, +x] added to the true pitch or height given to the CPP model at test time "
      "(`--pose-noise-pitch-deg`, `--pose-noise-height-m`, noise seed 1); binning and scoring by the true pose. "
      "Pooled AbsRel, mean ± SD over the CPP seeds.\n\n")
    noise_svgs = []
    for variant, unit, title in [("noise_pitch", "deg", "pitch noise"), ("noise_height", "m", "height noise")]:
        levels = sorted(set(float(r["level"]) for r in res.evals(table="noise", variant=variant)))
        rows = []
        for ts in ["natural_test", "uniform_test"]:
            row = [TESTSET_TITLE[ts], res.cell("abs_rel", table="t1", method="Vanilla", testset=ts),
                   res.cell("abs_rel", table="t1", method="+CPP", testset=ts)]
            for lv in levels:
                row.append(res.cell("abs_rel", table="noise", variant=variant, level=fmt_level(lv), testset=ts))
            rows.append(row)
        w("**%s** (x in %s)\n\n" % (title.capitalize(), unit))
        w(md_table(["test set", "Vanilla", "CPP, no noise"] + ["x = %g" % lv for lv in levels], rows))
        w("\n")
        series, hl = [], []
        for ts in ["natural_test", "uniform_test"]:
            pts = []
            clean, _ = res.values("abs_rel", table="t1", method="+CPP", testset=ts)
            if clean:
                pts.append((0.0, mean_sd(clean)[0]))
            for lv in levels:
                v, _ = res.values("abs_rel", table="noise", variant=variant, level=fmt_level(lv), testset=ts)
                if v:
                    pts.append((lv, mean_sd(v)[0]))
            if pts:
                series.append(("CPP, " + TESTSET_TITLE[ts], pts))
            van, _ = res.values("abs_rel", table="t1", method="Vanilla", testset=ts)
            if van:
                hl.append(("Vanilla, " + TESTSET_TITLE[ts], mean_sd(van)[0]))
        fn = "noise_%s.svg" % variant.split("_")[1]
        if series and svg_line_chart(os.path.join(assets, fn), "CPP under %s" % title, "noise half-range x (%s)" % unit,
                                     "pooled AbsRel", series, hlines=hl, xticks=[0.0] + levels):
            noise_svgs.append(fn)
    for fn in noise_svgs:
        w("![%s](%s/%s)\n" % (fn, rel_assets, fn))
    if not noise_svgs:
        w("Figure: %s\n" % NOT_RUN)
    w("\n")

    # ---- CPP_pred ----
    w("## CPP_pred: the pose from the pose regressor instead of the true pose\n")
    w("The CPP models of Table 1 evaluated with `--pose-source predicted` (the pose regressor, `padepth train-pose`, "
      "trained on the same Natural training / validation lists).\n\n")
    rows = []
    for label, kw in [("Vanilla", {"table": "t1", "method": "Vanilla"}),
                      ("CPP, true pose", {"table": "t1", "method": "+CPP"}),
                      ("CPP_pred, predicted pose", {"table": "pred"})]:
        row = [label]
        for ts in ["natural_test", "uniform_test"]:
            row += [res.cell(k, testset=ts, **kw) for k, _, _ in SHORT_METRICS]
        rows.append(row)
    for label, mth in [("Vanilla", "Vanilla"), ("PDA + CPP, true pose", "PDA + CPP"),
                       ("PDA + CPP_pred, predicted pose", "PDA + CPP_pred")]:
        figs = PAPER["t4"]["InteriorNet → ScanNet"][mth]
        rows.append(["*paper* " + label] + [c for ts in ["natural_test", "uniform_test"]
                                             for c in paper_metric_cells(figs[ts], SHORT_METRICS)])
    w(md_table(["model"] + ["%s %s" % (TESTSET_TITLE[ts].split()[0], lab) for ts in
                            ["natural_test", "uniform_test"] for _, lab, _ in SHORT_METRICS], rows))
    w(paper_table_caption("t4"))
    perr = []
    for r in res.evals(table="pred"):
        d = res.docs.get(r["name"])
        if d:
            e = d.get("pose_source", {}).get("mean_abs_error", {})
            perr.append((TESTSET_TITLE.get(r["testset"], r["testset"]), r["seed"], e.get("pitch_deg"),
                         e.get("roll_deg"), e.get("height_m")))
    if perr:
        w("\nPose regressor, mean absolute error on the test frames (same regressor for every seed's CPP model):\n\n")
        seen = set()
        rows = []
        for ts, _, p, ro, h in perr:
            if ts not in seen:
                seen.add(ts)
                rows.append((ts, "%.2f" % p, "%.2f" % ro, "%.3f" % h))
        w(md_table(["test set", "pitch (deg)", "roll (deg)", "height (m)"], rows))
    else:
        w("\nPose regressor errors: %s\n" % NOT_RUN)
    w("\n")

    # ---- breakdown ----
    w("## Per-pitch breakdown (trained on Natural)\n")
    w("Pooled AbsRel per 10-degree pitch bin of the true pose (mean over seeds), with the Natural training "
      "set's pitch histogram in grey: the error of Vanilla grows away from the training poses.\n\n")
    train_hist = pitch_hist(frames_csv, os.path.join(lists, "natural_train.txt"))
    total = float(sum(train_hist.values())) or 1.0
    for ts in ["uniform_test", "natural_test"]:
        series, table_bins = [], {}
        for mth in ["Vanilla", "+PDA", "+CPP", "+Both"]:
            acc = {}
            for r in res.evals(table="t1", method=mth, testset=ts):
                d = res.docs.get(r["name"])
                if not d:
                    continue
                for b in d["metrics"]["breakdown"]["pitch"]:
                    v = b["pooled"]["abs_rel"]
                    if v is not None:
                        acc.setdefault((b["lower"], b["upper"]), []).append(float(v))
                        table_bins.setdefault((b["lower"], b["upper"]), {})["n"] = b.get("frames_used")
            pts = [((lo + hi) / 2.0, statistics.mean(v)) for (lo, hi), v in sorted(acc.items())]
            for (lo, hi), v in acc.items():
                table_bins.setdefault((lo, hi), {})[mth] = statistics.mean(v)
            if pts:
                series.append((mth, pts))
        fn = "pitch_breakdown_%s.svg" % ts.split("_")[0]
        bars = [(b * 10.0, b * 10.0 + 10.0, n / total) for b, n in sorted(train_hist.items())]
        if series and svg_line_chart(os.path.join(assets, fn), "AbsRel per pitch bin, %s" % TESTSET_TITLE[ts],
                                     "pitch of the true pose (deg)", "pooled AbsRel", series, bars=bars,
                                     bar_label="training frames", xticks=list(range(0, 181, 20))):
            w("![%s](%s/%s)\n\n" % (fn, rel_assets, fn))
            rows = []
            for (lo, hi) in sorted(table_bins):
                tb = table_bins[(lo, hi)]
                rows.append(["[%g, %g)" % (lo, hi), tb.get("n", "")] +
                            ["%.4f" % tb[m] if m in tb else "" for m in ["Vanilla", "+PDA", "+CPP", "+Both"]])
            w("<details><summary>%s: per-bin AbsRel table</summary>\n\n" % TESTSET_TITLE[ts])
            w(md_table(["pitch bin (deg)", "test frames", "Vanilla", "+PDA", "+CPP", "+Both"], rows))
            w("\n</details>\n\n")
        else:
            w("Figure (%s): %s\n\n" % (TESTSET_TITLE[ts], NOT_RUN))
    pngs = []
    for mth in ["Vanilla", "+PDA", "+CPP", "+Both"]:
        for r in res.evals(table="t1", method=mth, testset="uniform_test", seed="1"):
            src = r["json"][:-5] + ".png"
            if os.path.isfile(src):
                dst = "eval_%s_%s.png" % (r["model"].split("/")[-1].replace(".pt", ""), r["testset"])
                shutil.copyfile(src, os.path.join(assets, dst))
                pngs.append((mth, dst))
    if pngs:
        w("Per-model figures of `padepth eval --plot` (seed 1, Uniform test):\n\n")
        for mth, dst in pngs:
            w("- %s: ![%s](%s/%s)\n" % (mth, mth, rel_assets, dst))
        w("\n")

    # ---- discussion ----
    w("## Discussion\n")
    w(discussion(res, quick, cfg))
    # Written by hand once the numbers are in (what agrees with the paper, what does not, and why); it
    # lives beside the figures so that a rerun of the collector keeps it. The smoke run has none.
    findings = os.path.join(assets, FINDINGS_FILE)
    if not quick and os.path.isfile(findings):
        with open(findings, encoding="utf-8") as f:
            w(f.read())

    # ---- reproduction ----
    w("## Reproduction: commands, versions, wall times\n")
    w(reproduction(work, res, cfg, quick, assets, rel_assets))
    # One blank line between chunks: headings, paragraphs and tables stay separate blocks.
    text = "\n".join(x.rstrip("\n") + "\n" for x in L if x.strip())
    tmp = out_md + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, out_md)
    print("paper_results collect: wrote %s (%d/%d evaluations)" % (out_md, done_evals, len(evals_planned)))


def display_path(p):
    home = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
    if p.startswith(home + "/"):
        return os.path.relpath(p, home)
    return p


def fmt_level(v):
    return ("%g" % v)


def compare_blind(res, testset):
    a, _ = res.values("abs_rel", table="blind", testset=testset)
    b, _ = res.values("abs_rel", baseline=True, table="blind", testset=testset)
    if not a or not b:
        return None
    ma, mb = mean_sd(a)[0], mean_sd(b)[0]
    return {"delta": ma - mb, "rel": (ma - mb) / mb if mb else float("nan"), "band": None, "n": (len(a), len(b))}


def setup_text(cfg, quick):
    g = cfg.get
    s = []
    s.append("- **Pose pool**: `padepth poses --preset %s --count %s --seed %s` (InteriorNet-like: mostly level, "
             "long tail of tilted views; docs/POSE_PRESETS.md). Scene-wise split of the pool with `padepth subset "
             "--split train|validation|test --split-seed %s` (85 / 15 train / test scenes, validation = 10 %% of the "
             "training scenes): every subset below comes from its part only, so test scenes never appear in "
             "training or validation (checked by `paper_results.py prepare`)."
             % (g("PRESET", "?"), g("POOL_COUNT", "?"), g("POOL_SEED", "?"), g("SPLIT_SEED", "?")))
    s.append("- **Subsets** (CONVENTIONS.md): Natural = uniform random rows (keeps the pool's bias); Uniform = "
             "equal counts per pitch bin, then roll, then height; Restricted = pitch 85–95 deg, |roll| ≤ 5 deg, "
             "height 1.45–1.55 m. Sizes: Natural train / val / test %s / %s / %s, Uniform test %s, Restricted "
             "train / val / test %s / %s / %s frames. Only these frames are rendered (`padepth synth --poses`, "
             "one dataset folder holding each pool row once; synth's own `splits/` are not used)."
             % (g("N_NAT_TRAIN"), g("N_NAT_VAL"), g("N_NAT_TEST"), g("N_UNI_TEST"), g("N_RES_TRAIN"),
                g("N_RES_VAL"), g("N_RES_TEST")))
    s.append("- **Images**: %s x %s px, fx = fy = %s px (the 320 x 240 / f = 300 field of view), no sensor noise; "
             "the model input is the rendered size, so there is no resize." % (g("W"), g("H"), g("FX")))
    s.append("- **Models**: UNet (`--arch unet`, base width %s, %s poolings); Table 3's compact variant "
             "(`--arch compact`, depthwise-separable, same widths). Pose regressor: posenet, base %s."
             % (g("BASE"), g("POOLINGS"), g("BASE")))
    try:
        epochs = "%.2f" % (int(g("STEPS")) * int(g("BATCH")) / float(g("N_NAT_TRAIN")))
        epochs_r = "%.2f" % (int(g("STEPS")) * int(g("BATCH")) / float(g("N_RES_TRAIN")))
    except (TypeError, ValueError):
        epochs = epochs_r = "?"
    s.append("- **Training**: L1 on normalised depth, Adam (lr %s, betas 0.5 / 0.999), batch %s frames (PDA "
             "modes: each frame as original + warped view, 2 x %s inputs), random flip, **%s optimiser steps** "
             "(%s epochs of Natural train, %s of Restricted train), validation every %s steps (0: after each epoch "
             "and at the end) on the validation list; the saved model is the one with the lowest **validation** loss (never the test set). One "
             "LibTorch thread per training, two trainings side by side. PDA scale 0.1 rad (paper default). "
             "Pose regressor: %s steps, batch %s."
             % (g("LR"), g("BATCH"), g("BATCH"), g("STEPS"), epochs, epochs_r, g("VAL_EVERY"),
                g("POSE_STEPS"), g("POSE_BATCH")))
    s.append("- **Seeds**: %s for Vanilla, PDA, CPP and Both (Tables 1 and 2), %s for the others; Table 3: %s."
             % (len(g("SEEDS_MAIN", "").split()), len(g("SEEDS_OTHER", "").split()), len(g("SEEDS_T3", "").split())))
    s.append("- **Evaluation**: `padepth eval` at the ground truth's resolution on pixels with depth in [1, 10] m; "
             "pooled metrics (AbsRel, SqRel, RMSE, RMSlog, δ thresholds; CONVENTIONS.md). Noise levels: pitch %s "
             "deg, height %s m." % (g("NOISE_PITCH"), g("NOISE_HEIGHT")))
    if quick:
        s.append("- **Smoke run**: the sizes above are the `--quick` sizes; the full run's are in the header of "
                 "`scripts/reproduce_paper.sh`.")
    return "\n".join(s) + "\n\n"


def discussion(res, quick, cfg):
    s = []
    if quick:
        s.append("**Smoke run: nothing here is a finding.** With %s steps per model the networks are barely past "
                 "initialisation (the pose-sensitivity lines below show, for one, whether the CPP model uses its pose "
                 "at all); the text below is the template the full run fills in.\n"
                 % cfg.get("STEPS", "?"))
    s.append("How to read the verdicts: for two configurations with seed SDs s_a, s_b over n_a, n_b seeds, a "
             "difference of means is called *beyond the seed-noise band* when it exceeds 2·sqrt(s_a²/n_a + "
             "s_b²/n_b); a single-seed configuration borrows the other side's SD. This is a rule of thumb for "
             "3 seeds, not a significance test; differences inside the band are reported as not distinguishable.\n")
    items = []

    def item(title, c, extra=""):
        items.append("- **%s**: %s%s" % (title, verdict_text(c), extra))

    for ts in ["natural_test", "uniform_test"]:
        for m in ["+RS", "+CDA", "+PDA", "+Naive", "+CPP", "+Both"]:
            item("Table 1, %s, %s vs Vanilla" % (TESTSET_TITLE[ts], m),
                 compare(res, "abs_rel", m, "Vanilla", table="t1", testset=ts))
    for ts in ["restricted_test", "natural_test"]:
        for m in ["+CPP", "+CDA", "+PDA", "+Both"]:
            item("Table 2, %s, %s vs Vanilla" % (TESTSET_TITLE[ts], m),
                 compare(res, "abs_rel", m, "Vanilla", table="t2", testset=ts))
    for ts in ["natural_test", "uniform_test"]:
        item("Table 3, %s, compact +Both vs compact Vanilla" % TESTSET_TITLE[ts],
             compare(res, "abs_rel", "Compact +Both", "Compact Vanilla", table="t3", testset=ts))
        item("Blind vs average depth map, %s" % TESTSET_TITLE[ts], compare_blind(res, ts))
        item("CPP_pred vs Vanilla, %s" % TESTSET_TITLE[ts],
             compare_sets(res, "abs_rel", dict(table="pred", testset=ts),
                          dict(table="t1", method="Vanilla", testset=ts)))
        item("CPP_pred vs CPP with the true pose, %s" % TESTSET_TITLE[ts],
             compare_sets(res, "abs_rel", dict(table="pred", testset=ts),
                          dict(table="t1", method="+CPP", testset=ts)))
    # Does the CPP model use its pose channel at all? If the largest pose noise leaves its error unchanged,
    # its difference to Vanilla is not a pose effect (e.g. an undertrained model, or a scale shift).
    for variant, unit in [("noise_pitch", "deg"), ("noise_height", "m")]:
        levels = sorted(set(float(r["level"]) for r in res.evals(table="noise", variant=variant)))
        if not levels:
            continue
        for ts in ["natural_test", "uniform_test"]:
            c = compare_sets(res, "abs_rel", dict(table="noise", variant=variant, level=fmt_level(levels[-1]),
                                                  testset=ts), dict(table="t1", method="+CPP", testset=ts))
            item("Pose sensitivity: CPP with %s noise x = %g %s vs without, %s (near zero = the model ignores "
                 "its pose channel)" % (variant.split("_")[1], levels[-1], unit, TESTSET_TITLE[ts]), c)
    s.append("Measured differences (pooled AbsRel; negative Δ = lower error than the reference):\n")
    s.append("\n".join(items) + "\n")
    s.append("What can differ from the paper, and why (to be checked against the full run's numbers, not assumed):\n")
    s.append("- *Data*: procedural rooms (boxes, cylinders, procedural textures), not InteriorNet renders; the pose "
             "preset imitates InteriorNet's pitch bias but the scene statistics (room sizes, furniture layout, "
             "ceiling heights) are ours. If CPP does not help, first look at whether floor / ceiling geometry "
             "dominates the depth (then the blind model is strong) or furniture does (then the pose prior carries "
             "less).\n"
             "- *Scale*: small UNets at %s x %s px trained for %s steps on a CPU, against the paper's full-size "
             "networks trained to convergence on GPUs; absolute errors are not comparable, only the direction and "
             "rough size of the differences.\n"
             "- *Seeds*: 3 seeds for the main methods, 1 for the others; single-seed rows carry no spread of their "
             "own.\n"
             "- *Model selection*: best validation loss on a validation list of held-out training scenes; the test "
             "lists were never used for any choice (sizes, steps and noise levels were fixed before any result "
             "existed).\n" % (cfg.get("W", "?"), cfg.get("H", "?"), cfg.get("STEPS", "?")))
    s.append(PAPER_PROTOCOL)
    missing = [r for r in res.plan if r["kind"] == "eval" and r["name"] not in res.docs]
    if missing:
        by = {}
        for r in missing:
            by.setdefault(r["table"], []).append(r)
        s.append("**Not yet run** (%d evaluations): %s. Rerun `scripts/reproduce_paper.sh%s` with the same work "
                 "folder to continue; finished steps are skipped.\n"
                 % (len(missing), ", ".join("%s %d" % (t, len(v)) for t, v in sorted(by.items())),
                    " --quick" if quick else ""))
    return "\n".join(s) + "\n"


def reproduction(work, res, cfg, quick, assets, rel_assets):
    s = []
    vers = os.path.join(work, "logs", "versions.txt")
    cmds_run = []
    if os.path.isfile(vers):
        with open(vers) as f:
            for line in f:
                if line.startswith("command: ") and line[9:].strip() not in cmds_run:
                    cmds_run.append(line[9:].strip())
    if not cmds_run and cfg.get("INVOCATION"):
        cmds_run.append(cfg["INVOCATION"])
    if cmds_run:
        s.append("Everything above was produced by (every distinct invocation on this work folder):\n\n```\n%s\n```\n"
                 % "\n".join(cmds_run))
    else:
        s.append("Not yet run. The command is:\n\n```\nscripts/reproduce_paper.sh%s   # repeat until it exits 0; "
                 "each call continues where the last stopped\n```\n" % (" --quick" if quick else ""))
    if os.path.isfile(vers):
        with open(vers) as f:
            s.append("Versions (first session; later sessions are appended in `logs/versions.txt`):\n\n```\n%s```\n"
                     % first_block(f.read()))
    sess = os.path.join(work, "logs", "sessions.tsv")
    if os.path.isfile(sess):
        rows = []
        total = 0.0
        with open(sess) as f:
            for line in f:
                p = line.rstrip("\n").split("\t")
                if len(p) >= 6 and p[0] != "start_utc":
                    rows.append(p[:6])
                    try:
                        total += float(p[2])
                    except ValueError:
                        pass
        s.append("Sessions of this work folder (wall time of each invocation):\n")
        s.append(md_table(["start (UTC)", "end (UTC)", "wall (s)", "exit", "load avg at start", "load avg at end"], rows))
        s.append("\nTotal wall time over sessions: **%.0f s (%.2f h)**.\n" % (total, total / 3600))
    times = read_times(os.path.join(work, "logs", "times.tsv"))
    if times:
        kinds = {}
        for t in times:
            k = t["label"].split(":")[0]
            e = kinds.setdefault(k, [0, 0.0, 0.0])
            e[0] += 1
            e[1] += t["wall"]
            e[2] += t["user"] + t["sys"]
        s.append("Wall and CPU time by kind of step (sums over commands; two commands run side by side, so the "
                 "sum of walls exceeds the elapsed time):\n")
        s.append(md_table(["step", "commands", "wall (s)", "CPU user+sys (s)", "CPU / wall"],
                          [(k, v[0], "%.0f" % v[1], "%.0f" % v[2], "%.2f" % (v[2] / v[1] if v[1] else 0))
                           for k, v in sorted(kinds.items())]))
        s.append("\n")
    if not quick:
        s.append("Time budget: the sizes were chosen from the step and frame times measured by the smoke run "
                 "(`scripts/reproduce_paper.sh --quick`, same resolution and architectures); its "
                 "`docs/RESULTS_quick.md` holds those measurements and the projected wall time of this run.\n")
    s.append(timing_section(work, res, cfg, quick))
    cmds = os.path.join(work, "logs", "commands.log")
    if os.path.isfile(cmds):
        seen, lines = set(), []
        with open(cmds) as f:
            for line in f:
                p = line.rstrip("\n").split("\t", 1)
                if len(p) == 2 and p[1] not in seen:
                    seen.add(p[1])
                    lines.append(p[1].replace(work, "$WORK").replace(display_root(), "$ROOT"))
        s.append("<details><summary>Every command run (%d distinct; $WORK = the work folder, $ROOT = the "
                 "repository; `--resume` added where a checkpoint existed)</summary>\n\n```\n%s\n```\n</details>\n"
                 % (len(lines), "\n".join(lines)))
    fails = os.path.join(work, "logs", "failed.txt")
    if os.path.isfile(fails) and os.path.getsize(fails) > 0:
        with open(fails) as f:
            s.append("**Failed steps** (see their logs in `logs/`):\n\n```\n%s```\n" % f.read())
    warns = []
    for name, d in res.docs.items():
        for wtext in d.get("warnings", []) or []:
            warns.append("%s: %s" % (name, wtext))
    s.append("Eval warnings (a test frame in a model's training or validation list would appear here): %s\n"
             % ("none" if not warns else "\n\n```\n" + "\n".join(warns) + "\n```"))
    return "\n".join(s) + "\n"


def display_root():
    return os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))


def first_block(text):
    blocks = text.split("\n\n")
    return blocks[0].strip("\n") + "\n"


def timing_section(work, res, cfg, quick):
    """Measured per-step and per-frame times; with plan_full.tsv, the projected full-run time."""
    times = {t["label"]: t for t in read_times(os.path.join(work, "logs", "times.tsv"))}
    per_class = {}  # (arch, pda) -> list of per-step compute seconds (wall, at the load of the run)
    cpu_ratio = []
    overheads = []
    for r in res.plan:
        if r["kind"] not in ("train", "pose"):
            continue
        runs = train_log_stats(r["model"] + ".log")
        t = times.get("train:" + r["name"])
        for run in runs:
            if run.get("compute"):  # a resumed run that had no step left to do reports 0
                cls = train_class(r)
                per_class.setdefault(cls, []).append(run["compute"] + run["wait"])
        if t and runs and t["wall"] > 0:
            cpu_ratio.append((t["user"] + t["sys"]) / t["wall"])
            run = runs[-1]
            overheads.append(max(0.0, t["wall"] - run["steps_total"] * (run["compute"] + run["wait"]) - run["validation"]))
    eval_pf, eval_oh = [], []
    for r in res.plan:
        if r["kind"] != "eval" or r["name"] not in res.docs:
            continue
        d = res.docs[r["name"]]
        n = d.get("counts", {}).get("frames_listed") or 0
        ws = d.get("run", {}).get("wall_s")
        t = times.get("eval:" + r["name"])
        if n and ws:
            eval_pf.append(ws / n)
            if t:
                eval_oh.append(max(0.0, t["wall"] - ws))
    s = []
    share = statistics.mean(cpu_ratio) if cpu_ratio else None
    if per_class:
        rows = [(cls, len(v), "%.3f" % statistics.mean(v), "%.3f" % min(v), "%.3f" % max(v),
                 "%.2f" % (statistics.mean(v) * share) if share else "n/a")
                for cls, v in sorted(per_class.items())]
        s.append("Measured training step times (wall seconds per optimiser step at the load of this run, "
                 "from the trainers' summaries; the last column scales the mean by the CPU share the training "
                 "processes got, i.e. the step time on a free core):\n")
        s.append(md_table(["model class", "runs", "mean s/step", "min", "max", "≈ CPU s/step"], rows))
        s.append("\n")
    if eval_pf:
        s.append("Measured evaluation: %.4f s per test frame (mean over %d evals), %.1f s fixed cost per eval "
                 "command (process start, model and dataset loading).\n"
                 % (statistics.mean(eval_pf), len(eval_pf), statistics.mean(eval_oh) if eval_oh else 0.0))
    if cpu_ratio:
        s.append("Training processes got %.2f CPU seconds per wall second on average (1.0 = a whole core); "
                 "load average during the run: see the sessions table.\n" % statistics.mean(cpu_ratio))
    full_plan = read_plan(os.path.join(work, "plan_full.tsv"))
    if quick and full_plan and per_class and eval_pf:
        fcfg = read_kv(os.path.join(work, "config_full.txt"))
        jobs = int(cfg.get("JOBS", "2"))
        oh = statistics.mean(overheads) if overheads else 15.0
        pf = statistics.mean(eval_pf)
        eoh = statistics.mean(eval_oh) if eval_oh else 3.0
        total_train = 0.0
        n_train = 0
        for r in full_plan:
            if r["kind"] not in ("train", "pose"):
                continue
            cls = train_class(r)
            if cls in per_class:
                step = statistics.mean(per_class[cls])
            else:
                step = statistics.mean([x for v in per_class.values() for x in v])
            steps = int(r["steps"])
            vals = steps // max(1, int(fcfg.get("VAL_EVERY", "0") or steps)) if fcfg.get("VAL_EVERY", "0") != "0" else 1
            nval = int(fcfg.get("N_RES_VAL" if r["trainset"] == "restricted" else "N_NAT_VAL", "0") or 0)
            total_train += steps * step + oh + vals * nval * pf
            n_train += 1
        total_eval = 0.0
        n_eval = 0
        for r in full_plan:
            if r["kind"] != "eval":
                continue
            n = int(fcfg.get({"natural_test": "N_NAT_TEST", "uniform_test": "N_UNI_TEST",
                              "restricted_test": "N_RES_TEST"}.get(r["testset"], "N_NAT_TEST"), "0") or 0)
            total_eval += n * pf + eoh
            n_eval += 1
        data_s = sum(t["wall"] for k, t in times.items() if k.startswith("data:"))
        nq = int(cfg.get("N_TOTAL_FRAMES", "1") or 1)
        nf = int(fcfg.get("N_TOTAL_FRAMES", "1") or 1)
        data_full = data_s * max(1.0, nf / float(nq))
        wall = (total_train + total_eval) / jobs + data_full
        ratio = statistics.mean(cpu_ratio) if cpu_ratio else 1.0
        s.append("\n**Projected full run** (plan of `reproduce_paper.sh` without `--quick`: %d trainings, %d "
                 "evaluations), from the step and frame times measured here: training %.0f s + evaluation %.0f s "
                 "of single-thread work at this run's load, %d side by side, plus data ≈ **%.1f h at this run's "
                 "load**; with each process on a free core (this run's processes got %.2f of one) about "
                 "**%.1f h**; at a CPU share of 0.7 about %.1f h. The quick run's steps include start-up and "
                 "the first steps, so these lean high.\n"
                 % (n_train, n_eval, total_train, total_eval, jobs, wall / 3600.0, ratio,
                    wall * min(1.0, ratio) / 3600.0, wall * min(1.0, ratio) / 0.7 / 3600.0))
    return "\n".join(s) + "\n"


def train_class(r):
    if r["kind"] == "pose":
        return "posenet"
    pda = r["mode"] in ("pda", "both")
    return "%s %s" % (r["arch"], "PDA (2 inputs per frame)" if pda else "no PDA")


# ----------------------------------------------------------------------------------------------
# selftest
# ----------------------------------------------------------------------------------------------
def fake_eval(path, value, baseline=None):
    bins = [{"bin": b, "label": "[%d, %d) deg" % (b * 10, b * 10 + 10), "lower": b * 10.0, "upper": b * 10.0 + 10,
             "unit": "deg", "frames_used": 5, "pooled": {"abs_rel": value * (1 + abs(b - 9) / 10.0)}}
            for b in range(5, 14)]
    pooled = {"abs_rel": value, "sq_rel": value / 2, "rmse": value * 5, "rms_log": value * 1.2,
              "delta1": 1 - value, "delta2": 1 - value / 2, "delta3": 1 - value / 4}
    d = {"format": "pose_aware_depth.eval/1", "metrics": {"pooled": pooled, "breakdown": {"pitch": bins}},
         "counts": {"frames_listed": 10}, "run": {"wall_s": 1.0}, "warnings": [],
         "pose_source": {"mean_abs_error": {"pitch_deg": 3.0, "roll_deg": 1.0, "height_m": 0.1}},
         "baseline": {"metrics": {"pooled": dict(pooled, abs_rel=baseline)}} if baseline else None}
    with open(path, "w") as f:
        json.dump(d, f)


def table_cells(text, section, subsection, label):
    """The cells of the markdown table row starting with `label` in the first table after the heading
    `section` (and the line `subsection`, if given), keyed by the table's header; None if absent."""
    start = text.find("\n" + section)
    if start < 0:
        return None
    if subsection is not None:
        start = text.find("\n" + subsection, start)
        if start < 0:
            return None
    header = None
    for line in text[start:].split("\n")[1:]:
        if not line.startswith("|"):
            if header is not None:
                return None
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if header is None:
            header = cells
        elif cells[0] == label:
            return dict(zip(header[1:], cells[1:])) if len(cells) == len(header) else None
    return None


def cmd_selftest(a):
    tmp = tempfile.mkdtemp(prefix="paper_results_selftest_")
    try:
        os.makedirs(os.path.join(tmp, "evals"))
        os.makedirs(os.path.join(tmp, "logs"))
        rows = []
        k = 0
        for table, method, mode, seeds in [("t1", "Vanilla", "vanilla", 3), ("t1", "+CPP", "cpp", 3),
                                           ("t1", "+RS", "rs", 1), ("t2", "Vanilla", "vanilla", 2),
                                           ("noise", "+CPP", "cpp", 2)]:
            for seed in range(1, seeds + 1):
                for ts in ["natural_test", "uniform_test"]:
                    k += 1
                    name = "%s-%s-s%d-%s" % (table, mode, seed, ts)
                    js = os.path.join(tmp, "evals", name + ".json")
                    variant, level = ("noise_pitch", "5") if table == "noise" else ("clean", "0")
                    if not (table == "t2" and seed == 2):  # one missing result: must show as partial
                        fake_eval(js, 0.2 - (0.05 if mode == "cpp" else 0.0) + 0.001 * seed)
                    rows.append(["eval", name, table, method, "unet", mode, "natural", str(seed), ts, variant,
                                 level, os.path.join(tmp, "m.pt"), js, "0", "0"])
        with open(os.path.join(tmp, "plan.tsv"), "w") as f:
            f.write("#" + "\t".join(PLAN_COLUMNS) + "\n")
            for r in rows:
                f.write("\t".join(r) + "\n")
        with open(os.path.join(tmp, "config.txt"), "w") as f:
            f.write("MODE=full\nSTEPS=10\nBATCH=8\nN_NAT_TRAIN=100\nN_RES_TRAIN=50\nW=128\nH=96\nBASE=16\n")
        out = os.path.join(tmp, "RESULTS.md")
        os.makedirs(os.path.join(tmp, "assets"))
        with open(os.path.join(tmp, "assets", FINDINGS_FILE), "w") as f:
            f.write("## Findings\n\nhand-written marker 7f3a\n")
        cmd_collect(argparse.Namespace(work=tmp, out=out, assets=os.path.join(tmp, "assets"), mode="full"))
        text = open(out).read()

        def cells(section, subsection, label):
            return table_cells(text, section, subsection, label) or {}

        checks = [("Table 1 header", "## Table 1" in text),
                  ("mean ± sd of 3 seeds", "0.1520 ± 0.0010" in text),
                  ("single seed without ±", "| +RS | 1/1 | 0.2010 |" in text),
                  ("partial seeds marked", "(1/2 seeds)" in text),
                  ("placeholders", NOT_RUN in text),
                  # The paper's figures sit in the columns of the same metric (AbsRel, SqRel, RMSlog,
                  # delta1, delta2; empty RMSE and delta3), in the section of the right test set.
                  ("paper row, Table 1 Uniform +Both", cells("## Table 1", "**Uniform test**", "*paper* +Both")
                   == {"AbsRel ↓": ".091", "SqRel ↓": ".069", "RMSE ↓": "", "RMSlog ↓": ".161",
                       "δ<1.25 ↑": ".903", "δ<1.25² ↑": ".973", "δ<1.25³ ↑": "", "seeds": ""}),
                  ("paper row, Table 1 Natural +Both",
                   cells("## Table 1", "**Natural test**", "*paper* +Both").get("AbsRel ↓") == ".095"),
                  ("paper row, Table 2 Natural Vanilla",
                   cells("## Table 2", "**Natural test**", "*paper* Vanilla").get("RMSlog ↓") == ".412"),
                  ("paper row, Table 2 Restricted +PDA",
                   cells("## Table 2", "**Restricted test**", "*paper* +PDA").get("δ<1.25² ↑") == ".935"),
                  ("paper row, Table 3 DORN on Natural only", cells("## Table 3", None, "*paper* DORN")
                   == {"seeds": "", "Natural AbsRel": ".128", "Natural RMSE": "", "Natural δ<1.25": "",
                       "Uniform AbsRel": "", "Uniform RMSE": "", "Uniform δ<1.25": ""}),
                  ("paper row, Table 4 CPP_pred", cells("## CPP_pred", None, "*paper* PDA + CPP_pred, predicted pose")
                   .get("Uniform δ<1.25") == ".548"),
                  ("paper rows cited", text.count("*paper* rows: " + PAPER_CITATION) == 6),
                  ("summary quotes the paper's figure", "| yes: Uniform AbsRel Vanilla .183 → CPP .106, -42 % "
                                                        "(Table 1, InteriorNet; ScanNet .177 → .154) |" in text),
                  ("summary says no where the paper's figures do",
                   "| no: Uniform AbsRel Vanilla .183 → RS .210" in text),
                  ("figures note replaces the old one", "10,800 training images" in text
                   and "we train on generated rooms at 128 x 96 px for 10 optimiser steps" in text
                   and "none are quoted" not in text and "not quoted: read" not in text),
                  ("transcription: supplement repeats Table 1",
                   all(PAPER["supp"][d][m][ts]["abs_rel"] == PAPER["t1"][d][m][ts]["abs_rel"]
                       for d in ("InteriorNet", "ScanNet") for m in ("Vanilla", "+CPP") for ts in T1_TESTS)),
                  ("CPP verdict computed", "lower error by" in text),
                  ("hand-written findings included", "hand-written marker 7f3a" in text),
                  ("summary points to the findings", "all trained for the same 10 steps" in text),
                  ("breakdown figure", os.path.isfile(os.path.join(tmp, "assets", "pitch_breakdown_uniform.svg"))),
                  ("noise figure", os.path.isfile(os.path.join(tmp, "assets", "noise_pitch.svg")))]
        bad = [n for n, ok in checks if not ok]
        if bad:
            print("paper_results selftest: FAILED: " + ", ".join(bad) + " (output kept in %s)" % tmp)
            sys.exit(1)
        print("paper_results selftest: ok (%d checks)" % len(checks))
    finally:
        if "bad" in locals() and not bad:
            shutil.rmtree(tmp, ignore_errors=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    p = sub.add_parser("prepare", help="merge subsets into one pose file to render, write the frame lists")
    p.add_argument("--pool", required=True, help="the pose pool CSV (its metadata goes into the union)")
    p.add_argument("--union", required=True, help="pose CSV to write: every subset row once, sorted by id")
    p.add_argument("--lists-dir", required=True, help="folder for NAME.txt frame lists")
    p.add_argument("subset", nargs="+", help="NAME=subset.csv; NAME ends in _train, _val or _test")
    p.set_defaults(func=cmd_prepare)
    p = sub.add_parser("collect", help="write the results markdown from a work folder")
    p.add_argument("--work", required=True)
    p.add_argument("--out", required=True, help="markdown file to write")
    p.add_argument("--assets", required=True, help="folder for the figures the markdown links")
    p.add_argument("--mode", default="full", choices=["full", "quick"])
    p.set_defaults(func=cmd_collect)
    p = sub.add_parser("selftest", help="check collect on a made-up work folder")
    p.set_defaults(func=cmd_selftest)
    a = ap.parse_args()
    a.func(a)


if __name__ == "__main__":
    main()
