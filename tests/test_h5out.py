#!/usr/bin/python3
"""Test of the HDF5 output's crash safety, read by h5py (Debian's /usr/bin/python3).

  test_h5out.py TEST_H5OUT H5OUT_CRASH

(1) h5out_crash writes frames forever, flushing after each and printing the
    count; it is killed with SIGKILL once it reported >= 5 frames, and in
    three more runs after seeded random sleeps (0.02 to 0.4 s, so the kill
    lands anywhere in a frame; a writer at ~10 ms per frame is mostly
    writing). For each killed file:
    - h5py opens it read-only with swmr=True as it is, and (on a copy) after
      `h5clear -s --increment=0` without swmr (a kill in the middle of a
      flush can leave data past the end the superblock records: `-s` alone
      then fails on 3 of 150 random kills, measured; --increment=0 moves the
      recorded end to the file's); plain read-only opening of the file as left is
      reported, not required (HDF5 1.10 refuses it: the writer's mark is set);
    - every frame reported flushed (K) is there and bit for bit what the
      writer computed from the frame number (formulas in h5out_crash.c), as are
      the 3 K rows and the contacts of those frames;
    - the H5MD groups and attributes exist (h5md version [1, 1], creator name,
      author, box dimension 2 and boundary none/none, /parameters config text)
      and every value dataset has its unit;
    - the XDMF sidecar parses (xml.etree), has a temporal collection whose
      grids reference only datasets of the file and frames it holds;
    - `h5out_crash PATH resume K` (h5out_reopen at K frames) continues the
      killed file: it then holds exactly K + 2 frames and 3 (K + 2) rows, all
      exact, and opens without swmr (closed cleanly).
(2) test_h5out DIR writes the synthetic file; scripts/plot_biaxial.py draws
    both figures from it: two valid, non-empty PNG files.
"""
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checklist import FAILS, check, command, text  # noqa: E402

N, ROWS_PER_FRAME, MAXC = 500, 3, 40
HERE = os.path.dirname(os.path.abspath(__file__))
PLOT = os.path.join(HERE, "..", "scripts", "plot_biaxial.py")


def expected_frame(k):
    """The frame writer's values for frame k (h5out_crash.c)."""
    i = np.arange(N, dtype=float)[:, None]
    pos = 4096.0 * k + 4.0 * i + np.arange(2.0) + 0.5
    vel = -(4096.0 * k + 4.0 * i + np.arange(2.0)) / 8.0
    omega = k + np.arange(N, dtype=float) / 16.0
    stress = 4096.0 * k + 4.0 * i + np.arange(3.0) + 0.25
    nc = (13 * k) % MAXC + 1
    m = np.arange(nc)
    contacts = dict(i=m, j=m + 1 + k % 5, fn=k + m / 2.0, ft=-(k + m / 4.0), xi=m / 8.0 - k,
                    theta_r=m / 16.0 + k)
    walls = np.array([-(k + 1.0), -(k + 2.0), k + 1.0, k + 2.0])
    return pos, vel, omega, stress, walls, contacts


def same(a, b):
    """Equal bit for bit (shape and every value)."""
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and a.tobytes() == b.astype(a.dtype).tobytes()


def check_frames(f, what, nframes, exact_count=False):
    """Frames [0, nframes) and rows [0, 3 nframes) of f are the writer's."""
    g = f["particles/grains"]
    have = g["position/value"].shape[0]
    if exact_count:
        check(have == nframes, "%s: %d frames, exactly the %d expected" % (what, have, nframes))
    else:
        check(have >= nframes, "%s: %d frames, at least the %d flushed" % (what, have, nframes))
    off = f["contacts/offset"][()]
    check(off[0] == 0, "%s: contacts offset[0] = %d, 0" % (what, off[0]))
    bad = 0
    for k in range(min(have, nframes)):
        pos, vel, omega, stress, walls, con = expected_frame(k)
        ok = (same(g["position/value"][k], pos) and same(g["velocity/value"][k], vel)
              and same(f["grains/omega/value"][k], omega) and same(f["grains/stress/value"][k], stress)
              and same(g["box/walls/value"][k], walls)
              and same(g["box/edges/value"][k], [walls[2] - walls[0], walls[3] - walls[1]])
              and g["position/step"][k] == 10 * k and g["position/time"][k] == k / 8.0
              and same(g["velocity/step"][k], g["position/step"][k]))
        if ok:
            a, b = off[k], off[k + 1]
            ok = b - a == len(con["i"]) and all(same(f["contacts"][n][a:b], con[n]) for n in con)
        bad += not ok
    check(bad == 0, "%s: %d of the %d flushed frames differ from what was written (none)" % (what, bad, nframes))
    nrows = ROWS_PER_FRAME * nframes
    rows = f["observables/step"].shape[0]
    if exact_count:
        check(rows == nrows, "%s: %d rows, exactly the %d expected" % (what, rows, nrows))
    else:
        check(rows >= nrows, "%s: %d rows, at least the %d flushed" % (what, rows, nrows))
    r = np.arange(min(rows, nrows), dtype=float)
    obs = f["observables"]
    ok = (same(obs["step"][: len(r)], 5 * r.astype(np.int64)) and same(obs["time"][: len(r)], r / 16.0)
          and same(obs["eps_yy/value"][: len(r)], r / 2.0) and same(obs["eps_v/value"][: len(r)], (0.0 - r) / 4.0)
          and same(obs["sigma_yy/value"][: len(r)], r + 0.125)
          and same(obs["eps_v/time"][: len(r)], r / 16.0))
    check(ok, "%s: the time-series rows are those written" % what)  # -0.0 would differ too
    print("  %s: %d frames (%d flushed) and %d rows hold the values written" % (what, have, nframes, rows))


def check_layout(f, what):
    """H5MD groups and attributes, provenance and units."""
    h = f.get("h5md")
    if not check(h is not None, "%s: /h5md" % what):
        return
    check(list(h.attrs.get("version", [])) == [1, 1], "%s: /h5md version %s" % (what, h.attrs.get("version")))
    check("creator" in h and text(h["creator"].attrs.get("name", "")) == "eshelby",
          "%s: /h5md/creator name" % what)
    check("version" in h["creator"].attrs, "%s: /h5md/creator version" % what)
    check("author" in h and "name" in h["author"].attrs, "%s: /h5md/author name" % what)
    box = f["particles/grains/box"]
    check(int(box.attrs.get("dimension", 0)) == 2, "%s: box dimension" % what)
    check([text(s) for s in box.attrs.get("boundary", [])] == ["none", "none"], "%s: box boundary" % what)
    par = f["parameters"].attrs
    check("mu = 0.5" in text(par.get("config", "")), "%s: /parameters config text" % what)
    for key in ("version", "git", "compiler", "flags", "command", "threads", "seed"):
        check(key in par, "%s: /parameters has %s" % (what, key))
    units = {"particles/grains/position/value": "L0", "particles/grains/velocity/value": "L0/T0",
             "grains/omega/value": "1/T0", "grains/stress/value": "p0", "grains/radius": "L0",
             "particles/grains/position/time": "T0", "particles/grains/box/walls/value": "L0",
             "particles/grains/box/edges/value": "L0", "contacts/fn": "p0*L0", "contacts/ft": "p0*L0",
             "contacts/xi": "L0", "contacts/theta_r": "1", "observables/eps_yy/value": "1",
             "observables/sigma_yy/value": "p0", "observables/time": "T0"}
    for path, unit in units.items():
        check(path in f and text(f[path].attrs.get("unit", "")) == unit, "%s: %s unit" % (what, path))


def check_xdmf(f, h5path, what):
    """The sidecar parses and references only what the file holds."""
    xpath = h5path[:-3] + ".xdmf"
    if not check(os.path.exists(xpath), "%s: XDMF sidecar %s" % (what, xpath)):
        return
    root = ET.parse(xpath).getroot()
    check(root.tag == "Xdmf" and root.get("Version") == "2.0", "%s: XDMF root" % what)
    coll = root.find("Domain/Grid")
    check(coll is not None and coll.get("GridType") == "Collection"
          and coll.get("CollectionType") == "Temporal", "%s: a temporal collection" % what)
    grids = coll.findall("Grid") if coll is not None else []
    bad = []
    check(all(g.find("Time") is not None and g.find("Topology").get("TopologyType") == "Polyvertex"
              and g.find("Topology").get("NumberOfElements") == str(N) for g in grids),
          "%s: every grid's header" % what)
    for g in grids:
        for slab in g.iter("DataItem"):
            if slab.get("ItemType") != "HyperSlab":
                continue
            sel, ref = slab.findall("DataItem")
            frame = int(sel.text.split()[0])
            name, dset = ref.text.strip().split(":")
            if name != os.path.basename(h5path) or dset not in f or frame >= f[dset].shape[0]:
                bad.append((name, dset, frame))
    check(not bad, "%s: XDMF references that the file lacks (none): %s" % (what, bad[:3]))
    print("  %s: XDMF sidecar: %d frames, every reference in the file" % (what, len(grids)))
    return len(grids)


def killed_run(crash, path, sleep_s):
    """Starts the writer, kills it (SIGKILL) at >= 5 reported frames, or after
    sleep_s seconds past its first report; returns the last count reported."""
    p = subprocess.Popen([crash, path], stdout=subprocess.PIPE, text=True)
    last = 0
    t0 = None
    while True:
        line = p.stdout.readline()
        if not line:
            break
        last = int(line)
        if t0 is None:
            t0 = time.monotonic()
        if sleep_s is None and last >= 5:
            break
        if sleep_s is not None:
            time.sleep(sleep_s)
            break
    p.send_signal(signal.SIGKILL)
    rest = p.stdout.read()  # counts printed before the kill are flushed ones too
    p.wait()
    for line in rest.split():
        last = int(line)
    check(p.returncode == -signal.SIGKILL, "writer exit %s: killed by SIGKILL" % p.returncode)
    return last


def crash_case(crash, tmp, name, sleep_s):
    path = os.path.join(tmp, name + ".h5")
    k = killed_run(crash, path, sleep_s)
    print("%s: writer killed after %d flushed frames%s" % (
        name, k, "" if sleep_s is None else " (random sleep %.3f s)" % sleep_s))
    check(k >= 1, "%s: the writer reported a flushed frame" % name)
    try:
        with h5py.File(path, "r"):
            pass
        print("  plain read-only open of the killed file: works")
    except OSError as e:
        print("  plain read-only open of the killed file: refused as expected (%s)" % str(e).split("\n")[0])
    with h5py.File(path, "r", swmr=True) as f:
        check_frames(f, name + " (swmr=True)", k)
        check_layout(f, name)
        check_xdmf(f, path, name)
    h5clear = shutil.which("h5clear")
    if h5clear:
        copy = os.path.join(tmp, name + "-cleared.h5")
        shutil.copyfile(path, copy)
        rc, _, err, _ = command([h5clear, "-s", "--increment=0", copy])
        check(rc == 0, "h5clear -s --increment=0 works: %s" % err)
        with h5py.File(copy, "r") as f:
            check_frames(f, name + " (after h5clear -s --increment=0)", k)
    else:
        print("  h5clear not found: that check skipped")
    rc, out, err, _ = command([crash, path, "resume", str(k)])
    check(rc == 0, "%s: resume works: %s%s" % (name, out, err))
    print("  resume at %d frames: %s" % (k, out.strip()))
    with h5py.File(path, "r") as f:
        check_frames(f, name + " (resumed)", k + 2, exact_count=True)
        check_layout(f, name + " (resumed)")
        grids = check_xdmf(f, path, name + " (resumed)")
        check(grids == k + 2, "%s: XDMF has %s frames after resume, %d expected" % (name, grids, k + 2))


def plot_case(test_h5out, tmp):
    d = os.path.join(tmp, "synthetic")
    os.mkdir(d)
    rc, out, err, _ = command([test_h5out, d])
    check(rc == 0, "test_h5out %s works:\n%s%s" % (d, out, err))
    h5 = os.path.join(d, "synthetic.h5")
    with h5py.File(h5, "r") as f:
        check(isinstance(f["parameters"].attrs["config"], str), "config attribute read as str")
        check(f["observables/eps_yy/value"].shape == (13,), "synthetic file: eps_yy rows")
    prefix = os.path.join(d, "plot")
    rc, out, err, _ = command([sys.executable, PLOT, h5, "-o", prefix])
    check(rc == 0, "plot_biaxial.py works:\n%s%s" % (out, err))
    for suffix in ("-stress.png", "-volume.png"):
        p = prefix + suffix
        ok = os.path.exists(p) and os.path.getsize(p) > 0
        if ok:
            with open(p, "rb") as fh:
                ok = fh.read(8) == b"\x89PNG\r\n\x1a\n"
        check(ok and p in out, "%s: a PNG, reported" % p)
        if ok:
            print("plot: %s is a PNG of %d bytes" % (p, os.path.getsize(p)))
    rc, out, _, _ = command([sys.executable, PLOT, "--help"])
    check(rc == 0 and "OUT_PREFIX" in out, "plot_biaxial.py --help")


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: test_h5out.py TEST_H5OUT H5OUT_CRASH")
    test_h5out, crash = (os.path.abspath(a) for a in sys.argv[1:])
    tmp = tempfile.mkdtemp(prefix="h5out_py_", dir=os.getcwd())
    try:
        crash_case(crash, tmp, "killed5", None)
        rng = random.Random(20240517)  # seeded: the same sleeps every run
        for run in range(3):
            crash_case(crash, tmp, "killedrandom%d" % run, rng.uniform(0.02, 0.4))
        plot_case(test_h5out, tmp)
    finally:
        if not FAILS:
            shutil.rmtree(tmp, ignore_errors=True)
        else:
            print("files kept in " + tmp)
    if FAILS:
        print("test_h5out.py: %d check(s) failed" % len(FAILS))
        return 1
    print("test_h5out.py: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
