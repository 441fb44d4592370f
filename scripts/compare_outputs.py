#!/usr/bin/python3
"""Compares the outputs two builds wrote into two folders (scripts/same-outputs.sh).

  /usr/bin/python3 scripts/compare_outputs.py DIR_A DIR_B

Files are matched by name.
- HDF5: the same objects; every dataset of the same type and shape, numbers
  bit for bit (NaN equal to NaN); every attribute equal, except provenance
  (PROVENANCE below, the configuration text, and any whose name ends in "_s":
  timings).
- JSON: equal once provenance keys are dropped; bench* output: the same keys
  (its values are timings).
- Other files: byte for byte, else line by line without the lines that name a
  version, a commit, a duration, a speed, the machine's load or a path.
Prints each difference and a count; exit status 1 when there is any.
"""
import json
import os
import re
import sys

import h5py
import numpy as np

PROVENANCE = {"command", "git", "version", "compiler", "flags", "cpu", "creator", "created",
              "wall_seconds", "seconds", "elapsed", "date", "host", "threads", "config_path"}
VOLATILE_LINE = re.compile(r"other tasks? (is|are) running|stepping on|threads \(|git|version|"
                           r"[0-9]+(\.[0-9]+)?\s*(s|ms|min)\b|seconds|M/s|steps/s|elapsed|ETA|"
                           r"/tmp/|/work/|/home/")


def kept_attrs(obj):
    return {k for k in obj.attrs if k not in PROVENANCE and k != "config" and not k.endswith("_s")}


def compare_attrs(where, a, b, diffs):
    ka, kb = kept_attrs(a), kept_attrs(b)
    if ka != kb:
        diffs.append("%s: attributes only in A %s, only in B %s"
                     % (where, sorted(ka - kb), sorted(kb - ka)))
    for k in sorted(ka & kb):
        va, vb = a.attrs[k], b.attrs[k]
        same = va == vb if isinstance(va, (bytes, str)) else \
            np.array_equal(np.asarray(va), np.asarray(vb))
        if not same:
            diffs.append("%s: attribute %s: %r against %r" % (where, k, va, vb))


def compare_h5(name, fa, fb, diffs):
    na, nb = [], []
    fa.visit(na.append)
    fb.visit(nb.append)
    if set(na) != set(nb):
        diffs.append("%s: objects only in A %s, only in B %s"
                     % (name, sorted(set(na) - set(nb))[:10], sorted(set(nb) - set(na))[:10]))
    compare_attrs(name + ":/", fa, fb, diffs)
    for path in sorted(set(na) & set(nb)):
        if path.split("/")[-1] in PROVENANCE or path.endswith("config"):
            continue
        a, b = fa[path], fb[path]
        where = "%s:%s" % (name, path)
        compare_attrs(where, a, b, diffs)
        if not isinstance(a, h5py.Dataset):
            continue
        va, vb = a[()], b[()]
        if a.dtype != b.dtype or np.shape(va) != np.shape(vb):
            diffs.append("%s: type or shape %s %s against %s %s"
                         % (where, a.dtype, np.shape(va), b.dtype, np.shape(vb)))
        elif a.dtype.kind in "fiu":
            if not np.array_equal(va, vb, equal_nan=a.dtype.kind == "f"):
                d = np.nanmax(np.abs(va.astype(float) - vb.astype(float)))
                diffs.append("%s: values differ (largest |difference| %g)" % (where, d))
        elif not np.array_equal(va, vb):
            diffs.append("%s: values differ" % where)


def without_provenance(o):
    if isinstance(o, dict):
        return {k: without_provenance(v) for k, v in o.items() if k not in PROVENANCE}
    if isinstance(o, list):
        return [without_provenance(v) for v in o]
    return o


def compare_text(name, a, b, diffs):
    la = [l for l in a.splitlines() if not VOLATILE_LINE.search(l)]
    lb = [l for l in b.splitlines() if not VOLATILE_LINE.search(l)]
    if la == lb:
        return
    for x, y in zip(la + [""] * len(lb), lb + [""] * len(la)):
        if x != y:
            diffs.append("%s: line %r against %r" % (name, x[:120], y[:120]))
            return


def compare_file(name, pa, pb, diffs):
    if name.startswith("bench"):
        ta, tb = open(pa).read(), open(pb).read()
        try:
            ja, jb = json.loads(ta or "{}"), json.loads(tb or "{}")
        except ValueError:
            compare_text(name, ta, tb, diffs)
            return
        if set(ja) != set(jb):
            diffs.append("%s: keys %s against %s" % (name, sorted(ja), sorted(jb)))
    elif name.endswith(".h5"):
        with h5py.File(pa, "r") as fa, h5py.File(pb, "r") as fb:
            compare_h5(name, fa, fb, diffs)
    elif name.endswith(".json"):
        with open(pa) as fa, open(pb) as fb:
            if without_provenance(json.load(fa)) != without_provenance(json.load(fb)):
                diffs.append("%s: JSON differs" % name)
    else:
        ta, tb = open(pa, "rb").read(), open(pb, "rb").read()
        if ta == tb:
            return
        try:
            compare_text(name, ta.decode(), tb.decode(), diffs)
        except UnicodeDecodeError:
            diffs.append("%s: bytes differ" % name)


def main(argv):
    if len(argv) != 2:
        print(__doc__, file=sys.stderr)
        return 2
    a, b = argv
    names_a, names_b = set(os.listdir(a)), set(os.listdir(b))
    diffs = []
    if names_a != names_b:
        diffs.append("files only in A %s, only in B %s"
                     % (sorted(names_a - names_b), sorted(names_b - names_a)))
    common = sorted(names_a & names_b)
    for name in common:
        compare_file(name, os.path.join(a, name), os.path.join(b, name), diffs)
    for d in diffs:
        print(d)
    print("%d files, %d differences" % (len(common), len(diffs)))
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
