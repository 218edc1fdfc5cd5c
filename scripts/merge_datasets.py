#!/usr/bin/env python3
"""Merge dataset folders (docs/DATASET.md) into one, for training on several pose distributions at once.

Usage: scripts/merge_datasets.py --out DIR SRC [SRC ...] [--splits train,val,test] [--copy]

Frames are renumbered 0, 1, ... in the order of the sources; scene ids are shifted per source so that
scenes of different sources stay apart and the split-by-scene rule still holds. Image files are hard
links to the sources' (a copy with --copy or where a link is impossible), so the merged folder costs no
disk. Each split list named in --splits (default train,val,test) that a source has is merged into
splits/NAME.txt, renumbered. meta.json records every source's meta.json (under "sources", with the
SHA-256 of its frames.csv) and a dataset_id built from them, which model contracts record. All sources
must be of one camera: every frame's intrinsics (frames.csv fx, fy, cx, cy, width_px, height_px) must be
those of the first source's first frame; the merge refuses otherwise. The check reads the frames, not
meta.json's "intrinsics", which `padepth synth` writes and `padepth bag-to-dataset` leaves null: a
robot's recording merges with generated frames of the same camera (the rehearsal of docs/ROBOT_DATA.md).

The robot recipe's second stage (scripts/train_robot_models.sh) trains on Natural + Uniform merged so.
"""
import argparse
import csv
import hashlib
import json
import os
import shutil
import sys


def fail(msg):
    print("merge_datasets: " + msg, file=sys.stderr)
    sys.exit(2)


def read_list(path):
    ids = []
    with open(path, encoding="utf-8") as f:
        for line in f:
            t = line.strip()
            if t and not t.startswith("#"):
                ids.append(int(t))
    return ids


INTRINSICS = ("fx", "fy", "cx", "cy", "width_px", "height_px")


def frame_camera(src, columns, row):
    """The row's intrinsics as a tuple of floats, in INTRINSICS order (columns: their indices)."""
    try:
        return tuple(float(row[c]) for c in columns)
    except (ValueError, IndexError):
        fail(f"{src}/frames.csv: frame {row[0] if row else '?'} has no readable {', '.join(INTRINSICS)}")


def same_camera(a, b):
    return all(abs(x - y) <= 1e-6 * max(1.0, abs(x)) for x, y in zip(a, b))


def describe(camera):
    return ", ".join(f"{k} {v:g}" for k, v in zip(INTRINSICS, camera))


def link_or_copy(src, dst, copy):
    if not copy:
        try:
            os.link(src, dst)
            return
        except OSError:
            pass
    shutil.copyfile(src, dst)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", required=True, help="merged dataset folder (must not exist)")
    ap.add_argument("--splits", default="train,val,test", help="split lists to merge (comma list)")
    ap.add_argument("--copy", action="store_true", help="copy the image files instead of hard-linking them")
    ap.add_argument("sources", nargs="+", help="dataset folders, in order")
    a = ap.parse_args()

    if os.path.exists(a.out):
        fail(f"{a.out} exists; the merge writes a new folder (remove it or name another)")
    metas, rows_per_source, digests, header = [], [], [], None
    for src in a.sources:
        for need in ("frames.csv", "meta.json", "rgb", "depth"):
            if not os.path.exists(os.path.join(src, need)):
                fail(f"{src}: no {need}; each source must be a dataset folder (docs/DATASET.md)")
        with open(os.path.join(src, "meta.json"), encoding="utf-8") as f:
            metas.append(json.load(f))
        with open(os.path.join(src, "frames.csv"), "rb") as f:
            raw = f.read()
        digests.append(hashlib.sha256(raw).hexdigest())
        rows = list(csv.reader(raw.decode("utf-8").splitlines()))
        if not rows or rows[0][:2] != ["id", "scene_id"]:
            fail(f"{src}/frames.csv: expected a header starting 'id,scene_id'")
        if header is None:
            header = rows[0]
        elif rows[0] != header:
            fail(f"{src}/frames.csv: its columns differ from {a.sources[0]}/frames.csv")
        rows_per_source.append(rows[1:])
    # Every source has the first one's columns (checked above), so one lookup serves all rows.
    missing = [k for k in INTRINSICS if k not in header]
    if missing:
        fail(f"{a.sources[0]}/frames.csv: no column {', '.join(missing)} (docs/DATASET.md)")
    columns = [header.index(k) for k in INTRINSICS]
    camera = None
    for src, rows in zip(a.sources, rows_per_source):
        for r in rows:
            c = frame_camera(src, columns, r)
            if camera is None:
                camera, first = c, f"{a.sources[0]} frame {r[0]}"
            elif not same_camera(c, camera):
                fail(f"{src}: frame {r[0]} has intrinsics ({describe(c)}) that differ from {first}'s "
                     f"({describe(camera)}); merge folders of one camera, or re-render / re-import one of them")
    # meta.json's summary of the camera: a source's own where it has one, else built from the frames.
    intr = next((m["intrinsics"] for m in metas if m.get("intrinsics")), None)
    if intr is None and camera is not None:
        intr = {"cx": camera[2], "cy": camera[3], "fx": camera[0], "fy": camera[1],
                "height": int(camera[5]), "width": int(camera[4])}

    tmp = a.out + ".tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    for d in ("rgb", "depth", "splits"):
        os.makedirs(os.path.join(tmp, d))
    out_rows, new_id_of, scene_offset, next_id = [], [], 0, 0
    sources_meta = []
    for src, rows, meta, digest in zip(a.sources, rows_per_source, metas, digests):
        mapping = {}
        max_scene = -1
        for r in rows:
            old_id, scene = int(r[0]), int(r[1])
            mapping[old_id] = next_id
            for kind in ("rgb", "depth"):
                link_or_copy(os.path.join(src, kind, f"{old_id:06d}.png"),
                             os.path.join(tmp, kind, f"{next_id:06d}.png"), a.copy)
            out_rows.append([str(next_id), str(scene + scene_offset)] + r[2:])
            max_scene = max(max_scene, scene)
            next_id += 1
        sources_meta.append({"name": os.path.basename(os.path.normpath(src)), "frames": len(rows),
                             "first_id": next_id - len(rows), "scene_id_offset": scene_offset,
                             "frames_csv_sha256": digest, "meta": meta})
        new_id_of.append(mapping)
        scene_offset += max_scene + 1

    with open(os.path.join(tmp, "frames.csv"), "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(header)
        w.writerows(out_rows)
    merged_splits = {}
    for name in [s for s in a.splits.split(",") if s]:
        ids, parts = [], []
        for src, mapping in zip(a.sources, new_id_of):
            p = os.path.join(src, "splits", name + ".txt")
            if os.path.isfile(p):
                got = [mapping[i] for i in read_list(p) if i in mapping]
                ids += got
                parts.append(f"{os.path.basename(os.path.normpath(src))}: {len(got)}")
        if ids:
            with open(os.path.join(tmp, "splits", name + ".txt"), "w", encoding="utf-8") as f:
                f.write(f"# {name} frames merged from " + ", ".join(parts) + "\n")
                f.writelines(f"{i}\n" for i in ids)
            merged_splits[name] = len(ids)
    ident = hashlib.sha256("".join(s["frames_csv_sha256"] for s in sources_meta).encode()).hexdigest()[:16]
    meta = {k: metas[0][k] for k in ("depth", "format", "format_version", "rgb") if k in metas[0]}
    meta.update({"dataset_id": "merged-" + "+".join(s["name"] for s in sources_meta) + "-" + ident,
                 "frames": len(out_rows), "generator": "scripts/merge_datasets.py", "intrinsics": intr,
                 "splits": merged_splits, "sources": sources_meta})
    with open(os.path.join(tmp, "meta.json"), "w", encoding="utf-8") as f:
        json.dump(meta, f, indent=2)
        f.write("\n")
    os.rename(tmp, a.out)
    print(f"merge_datasets: {len(out_rows)} frames from {len(a.sources)} folders -> {a.out} "
          f"(splits: {', '.join(f'{k} {v}' for k, v in merged_splits.items())})")


if __name__ == "__main__":
    main()
