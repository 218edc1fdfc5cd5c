#!/usr/bin/env python3
"""Keeps the paths of the machine that built a TorchScript model out of the model file.

torch.jit.script records, for its error messages, the file each scripted function came from (the
archive's code/*.debug_pkl), as an absolute path; padepth train keeps those records when it saves
the trained module. A shipped model would so carry the builder's folder layout. This tool rewrites
those file names: below ROOT (default: this repository) to the path relative to it, torch's own
modules to their path in the package (torch/nn/...), others to the bare file name. Every other byte
of the records, and the weights, the code and the contract, are kept.

  model_source_paths.py MODEL.pt ...            rewrite in place
  model_source_paths.py --check MODEL.pt ...    exit 1 naming every absolute path found (the
                                                source records and the contract's strings)
  model_source_paths.py --selftest              check the rewrite on a model scripted here

make_models.py and wrap_model.py call rewrite() on every model they write. Use /usr/bin/python3
for --selftest (it imports torch; the rest does not).
"""

import argparse
import io
import json
import os
import pickle
import struct
import sys
import tempfile
import zipfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CONTRACT_SUFFIX = "/extra/pose_aware_depth_contract.json"


def _is_abs_file(s):
    return isinstance(s, str) and "\n" not in s and os.path.isabs(s)


class _RecordLoader(pickle.Unpickler):
    """Reads torch's source records without torch: its typed-list helpers
    (torch.jit._pickle.build_intlist and the like) become the plain value they wrap."""

    def find_class(self, module, name):
        if module == "torch.jit._pickle":
            return lambda value, *_: value
        raise pickle.UnpicklingError("unexpected global %s.%s in a source record" % (module, name))


def _load_record(data):
    return _RecordLoader(io.BytesIO(data)).load()


def _pickled_string(s):
    """s as torch's pickler (protocol 2) writes it: BINUNICODE, 4-byte little-endian length, UTF-8."""
    b = s.encode("utf-8")
    return b"X" + struct.pack("<I", len(b)) + b


def _walk_strings(obj, out):
    if isinstance(obj, str):
        out.append(obj)
    elif isinstance(obj, (tuple, list)):
        for o in obj:
            _walk_strings(o, out)
    elif isinstance(obj, dict):
        for k, v in obj.items():
            _walk_strings(k, out)
            _walk_strings(v, out)


def _absolute_strings(obj):
    strings = []
    _walk_strings(obj, strings)
    return [s for s in strings if _is_abs_file(s)]


def _relative(path, root):
    real = os.path.realpath(path)
    root = os.path.realpath(root)
    if real == root or real.startswith(root + os.sep):
        return os.path.relpath(real, root)
    for packages in ("/site-packages/", "/dist-packages/"):  # torch's own modules: torch/nn/...
        if packages in path:
            return path.split(packages, 1)[1]
    return os.path.basename(path)


def absolute_paths(model):
    """(entry, path) for every absolute path in MODEL's source records and contract."""
    found = []
    with zipfile.ZipFile(model) as z:
        for name in z.namelist():
            if name.endswith(".debug_pkl"):
                found += [(name, s) for s in _absolute_strings(_load_record(z.read(name)))]
            elif name.endswith(CONTRACT_SUFFIX):
                found += [(name, s) for s in _absolute_strings(json.loads(z.read(name).decode("utf-8")))]
    return found


def rewrite(model, root=ROOT):
    """Rewrites MODEL's source-record file names in place; returns how many strings changed."""
    changed = 0
    buf = io.BytesIO()
    with zipfile.ZipFile(model) as src, zipfile.ZipFile(buf, "w", zipfile.ZIP_STORED) as dst:
        for info in src.infolist():
            data = src.read(info.filename)
            if info.filename.endswith(".debug_pkl"):
                # The string opcodes are replaced in place, everything else is kept byte for byte:
                # re-pickling would lose torch's typed lists, which LibTorch needs to read them back.
                # A pickle holds no offsets (its memo counts objects), so a string may change length.
                try:
                    paths = _absolute_strings(_load_record(data))
                except (pickle.UnpicklingError, EOFError, ValueError, TypeError, struct.error):
                    paths = []  # a record of another layout: kept as it is (--check reports it)
                for path in sorted(set(paths)):
                    old = _pickled_string(path)
                    changed += data.count(old)
                    data = data.replace(old, _pickled_string(_relative(path, root)))
            out = zipfile.ZipInfo(info.filename, date_time=info.date_time)
            out.compress_type = info.compress_type
            dst.writestr(out, data)
    if changed:
        tmp = model + ".tmp"
        with open(tmp, "wb") as f:
            f.write(buf.getvalue())
        os.replace(tmp, model)
    return changed


def selftest():
    import torch  # only here: --check and the rewrite need no torch

    with tempfile.TemporaryDirectory() as d:
        src = os.path.join(d, "tiny_model.py")
        with open(src, "w") as f:
            f.write("import torch\n\nclass Tiny(torch.nn.Module):\n"
                    "    def forward(self, x: torch.Tensor) -> torch.Tensor:\n"
                    "        return torch.tanh(x) * 2.0\n")
        sys.path.insert(0, d)
        try:
            import tiny_model
        finally:
            sys.path.pop(0)
        pt = os.path.join(d, "tiny.pt")
        torch.jit.script(tiny_model.Tiny()).save(pt, _extra_files={"pose_aware_depth_contract.json": "{}"})
        before = absolute_paths(pt)
        if not any(p == src for _, p in before):
            return "the scripted model records no absolute source path (%s): nothing to test" % before
        if rewrite(pt, root=d) == 0:
            return "rewrite changed nothing"
        after = absolute_paths(pt)
        if after:
            return "absolute paths left after the rewrite: %s" % after
        x = torch.linspace(-2, 2, 7)
        loaded = torch.jit.load(pt)
        if not torch.allclose(loaded(x), torch.tanh(x) * 2.0):
            return "the rewritten model computes something else"
        # Saving again reads the source records back (padepth train does so for every checkpoint):
        # LibTorch's unpickler must understand the rewritten ones.
        try:
            loaded.save(os.path.join(d, "again.pt"))
        except RuntimeError as e:
            return "LibTorch cannot read the rewritten source records back: %s" % e
        with zipfile.ZipFile(pt) as z:
            names = [n for n in z.namelist() if n.endswith(".debug_pkl")]
            strings = []
            for n in names:
                _walk_strings(_load_record(z.read(n)), strings)
        if "tiny_model.py" not in strings:
            return "the source record lost its file name (%s)" % names
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("models", nargs="*", metavar="MODEL.pt")
    ap.add_argument("--check", action="store_true", help="report absolute paths, change nothing")
    ap.add_argument("--root", default=ROOT, help="paths below it become relative to it (default: the repository)")
    ap.add_argument("--selftest", action="store_true")
    a = ap.parse_args()
    if a.selftest:
        err = selftest()
        if err:
            sys.exit("model_source_paths selftest: FAILED: " + err)
        print("model_source_paths selftest: ok")
        return
    if not a.models:
        ap.error("name at least one MODEL.pt (or --selftest)")
    bad = 0
    for m in a.models:
        try:
            if a.check:
                found = absolute_paths(m)
                in_code = sorted({p for entry, p in found if entry.endswith(".debug_pkl")})
                in_contract = sorted({p for entry, p in found if not entry.endswith(".debug_pkl")})
                if in_code:
                    print("%s: its source records name %d absolute path(s) (%s); rewrite them with "
                          "scripts/model_source_paths.py %s" % (m, len(in_code), ", ".join(in_code), m),
                          file=sys.stderr)
                if in_contract:
                    print("%s: its contract names %s; rebuild the model with relative names there"
                          % (m, ", ".join(in_contract)), file=sys.stderr)
                bad += bool(found)
            else:
                print("%s: %d source path(s) rewritten" % (m, rewrite(m, a.root)))
        except (OSError, zipfile.BadZipFile, pickle.UnpicklingError, ValueError) as e:
            sys.exit("model_source_paths: %s: %s (is it a TorchScript archive?)" % (m, e))
    if a.check:
        print("%d of %d model(s) carry absolute paths" % (bad, len(a.models)))
        sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
