#!/usr/bin/python3
"""eshelby export and the XDMF sidecars, read back by parsers that share no code
with the writers: ASE for the extended XYZ and the LAMMPS dump, xml.etree and
h5py for the XDMF files.

  /usr/bin/python3 tests/test_export.py ESHELBY WORKDIR

WORKDIR is emptied first. A packing of N = 256 grains and a short biaxial run
(five snapshots up to eps_yy = 2e-3) are made, and a static response of
snapshot 2; about 10 s on one core. Every check states its tolerance; a failed
one is printed and the script exits 1 at the end.

1. extxyz of the packing (its only snapshot) and of snapshot 2 of the run, read
   with ase.io.read(format="extxyz"): N grains, species H; positions, radii,
   velocities, spins (0, 0, omega) and stresses (sxx, syy, sxy) equal the HDF5
   file's within 1e-12 relative (the writer prints %.17g, so they should be
   exact), z components 0; the cell diag(W, H, 2 r_max) from the walls,
   pbc F F F, Origin (left, bottom, -r_max); Step, Time, frame as in the file.
2. --strain EPS picks the snapshot nearest eps_yy = EPS (the time series at
   the snapshots' steps).
3. lammps dump of snapshot 2, read with ase.io.read(format="lammps-dump-text"):
   N atoms, positions within 1e-12 and the cell (W, H, 2 r_max).
4. xdmf of snapshot 2: every HDF DataItem of the XML names a dataset of the
   data file with the declared dimensions and number type, every HyperSlab
   selects inside it, topology and attribute sizes agree (points, cells);
   the contacts' nodes, fn and ft are the run file's rows of snapshot 2.
5. The static response's sidecar: the same XDMF checks; dsigma (Tensor6 order
   xx, xy, xz, yy, yz, zz) equals dstress exactly, in_C is the grains of
   /inclusion/i and j; the sidecar names the final file and no temporary is
   left; `static --force` replaces the pair, a second run without it is
   refused (exit 2) and leaves the pair as it was.
0. The run file's /parameters cpu names this machine's processor
   (/proc/cpuinfo's model name, then family, model and caches).
6. Bad calls exit 2 and write nothing: output = input, an existing output
   without --force (left unchanged), an unknown format, a missing input, a
   snapshot out of range, --frame with --strain. --help exits 0.
"""
import os
import shutil
import sys
import xml.etree.ElementTree as ET

import ase.io
import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from checklist import FAILS, check, run  # noqa: E402

N = 256
BASE = ["--set", "grains.n=%d" % N, "--set", "threads.adapt=0"]
RUN = BASE + ["--set", "biaxial.rate=1e-2", "--set", "biaxial.record_every=100",
              "--set", "biaxial.checkpoint_interval=0", "--set", "biaxial.snapshot_strain=5e-4",
              "--set", "biaxial.target_strain=2e-3"]
FRAME = 2
REL = 1e-12
ONE_THREAD = dict(os.environ, OMP_NUM_THREADS="1")
# XDMF number types and the HDF5 types they stand for.
TYPES = {("Float", "8"): np.float64, ("Int", "4"): np.int32, ("UChar", "1"): np.uint8}


def esh(*args):
    return run([ESHELBY] + list(args), env=ONE_THREAD)


def close(a, b):
    """max |a - b| <= REL max |b| (and the shapes agree)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    return a.shape == b.shape and np.abs(a - b).max() <= REL * max(np.abs(b).max(), 1e-300)


def snapshot(path, frame):
    """The run file's snapshot: dict of arrays by grain id."""
    with h5py.File(path, "r") as f:
        off = f["contacts/offset"][frame:frame + 2]
        return {"pos": f["particles/grains/position/value"][frame],
                "vel": f["particles/grains/velocity/value"][frame],
                "omega": f["grains/omega/value"][frame], "stress": f["grains/stress/value"][frame],
                "radius": f["grains/radius"][()], "walls": f["particles/grains/box/walls/value"][frame],
                "step": int(f["particles/grains/position/step"][frame]),
                "time": float(f["particles/grains/position/time"][frame]),
                "i": f["contacts/i"][off[0]:off[1]], "j": f["contacts/j"][off[0]:off[1]],
                "fn": f["contacts/fn"][off[0]:off[1]], "ft": f["contacts/ft"][off[0]:off[1]]}


def check_extxyz(path, s, frame, what):
    a = ase.io.read(path, format="extxyz")
    check(len(a) == N and set(a.get_chemical_symbols()) == {"H"}, "%s: %d grains, species H" % (what, len(a)))
    w, lz = s["walls"], 2 * s["radius"].max()
    check(np.array_equal(a.cell.array, np.diag([w[2] - w[0], w[3] - w[1], lz])) and not a.pbc.any(),
          "%s: cell diag(W, H, 2 r_max) = %s, pbc F F F" % (what, np.diag(a.cell.array).round(6).tolist()))
    check(close(a.info["Origin"], [w[0], w[1], -lz / 2]), "%s: Origin (left, bottom, -r_max)" % what)
    check(a.info["Step"] == s["step"] and close(a.info["Time"], s["time"]) and a.info["frame"] == frame,
          "%s: Step %d, Time %.6g, frame %d as in the file" % (what, a.info["Step"], a.info["Time"], frame))
    check("L0" in a.info.get("units", "") and "p0" in a.info["units"], "%s: units in the comment line" % what)
    v, om = a.arrays["velo"], a.arrays["omega"]
    check(close(a.positions[:, :2], s["pos"]) and not a.positions[:, 2].any(),
          "%s: positions within %g relative, z = 0" % (what, REL))
    check(close(a.arrays["radius"], s["radius"]), "%s: radii within %g" % (what, REL))
    check(close(v[:, :2], s["vel"]) and not v[:, 2].any(), "%s: velocities within %g, v_z = 0" % (what, REL))
    check(close(om[:, 2], s["omega"]) and not om[:, :2].any(),
          "%s: omega (0, 0, omega) within %g" % (what, REL))
    st = np.stack([a.arrays[k] for k in ("sxx", "syy", "sxy")], axis=1)
    check(close(st, s["stress"]), "%s: stresses sxx, syy, sxy within %g" % (what, REL))


def check_xdmf(xpath):
    """Check 4's structure on one XDMF file; returns its grids by name as
    (points, cells) and the list of problems found."""
    root = ET.parse(xpath).getroot()
    folder = os.path.dirname(xpath)
    bad, grids = [], {}

    def dataset(item):
        """The dataset an HDF DataItem names, after checking it; or None."""
        name, dset = item.text.strip().split(":")
        dims = tuple(int(d) for d in item.get("Dimensions").split())
        with h5py.File(os.path.join(folder, name), "r") as f:
            if dset not in f:
                bad.append("%s: no %s" % (name, dset))
                return None
            d = f[dset]
            if d.shape != dims or d.dtype != TYPES.get((item.get("NumberType"), item.get("Precision"))):
                bad.append("%s: %s %s %s, the XML says %s %s" % (name, dset, d.shape, d.dtype, dims,
                                                                 item.get("NumberType")))
            return d.shape

    def size(item):
        """Rows an Attribute's or Geometry's DataItem gives."""
        if item.get("ItemType") == "HyperSlab":
            sel, ref = item.findall("DataItem")
            shape = dataset(ref)
            v = [int(x) for x in sel.text.split()]
            k = len(v) // 3
            start, stride, count = v[:k], v[k:2 * k], v[2 * k:]
            if shape is None or any(a + (c - 1) * b >= m for a, b, c, m in zip(start, stride, count, shape)):
                bad.append("a HyperSlab beyond %s: %s" % (ref.text.strip(), sel.text))
            if [int(d) for d in item.get("Dimensions").split()] != [c for c in count if c != 1]:
                bad.append("a HyperSlab's Dimensions %s, its count %s" % (item.get("Dimensions"), count))
            return count[0]
        shape = dataset(item)
        return shape[0] if shape else -1

    for g in root.iter("Grid"):
        if g.get("GridType") != "Uniform":
            continue
        topo, geo = g.find("Topology"), g.find("Geometry")
        points = size(geo.find("DataItem"))
        cells = int(topo.get("NumberOfElements"))
        conn = topo.find("DataItem")
        if conn is not None:
            shape = dataset(conn)
            if shape != (cells, int(topo.get("NodesPerElement"))):
                bad.append("%s: connectivity %s for %d cells" % (g.get("Name"), shape, cells))
        elif cells != points:
            bad.append("%s: %d vertices, %d points" % (g.get("Name"), cells, points))
        for at in g.findall("Attribute"):
            want = points if at.get("Center") == "Node" else cells
            if size(at.find("DataItem")) != want:
                bad.append("%s: attribute %s is not of %d rows" % (g.get("Name"), at.get("Name"), want))
        grids[g.get("Name")] = (points, cells, sorted(a.get("Name") for a in g.findall("Attribute")))
    return grids, bad


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    p = lambda name: os.path.join(WORK, name)  # noqa: E731
    pk, rn = p("pk.h5"), p("run.h5")
    rc, out, _ = esh("prepare", "-q", "-o", pk, *BASE)
    check(rc == 0, "prepare N = %d: exit %d %s" % (N, rc, out.strip()[-200:]))
    rc, out, _ = esh("biaxial", "-q", "--from", pk, "-o", rn, *RUN)
    check(rc == 0, "biaxial to eps_yy = 2e-3: exit %d %s" % (rc, out.strip()[-200:]))
    if FAILS:
        return 1
    s = snapshot(rn, FRAME)
    model = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo")
                  if l.startswith("model name")), "unknown")
    with h5py.File(rn, "r") as f:
        cpu = f["parameters"].attrs.get("cpu", b"")
    cpu = cpu.decode() if isinstance(cpu, bytes) else str(cpu)
    check(cpu.startswith(model + " (family "), "the run file records its processor: %r" % cpu)

    # 1. extxyz.
    rc, out, _ = esh("export", "--format", "extxyz", pk, "-o", p("pk.xyz"))
    check(rc == 0, "export extxyz of the packing: exit %d %s" % (rc, out.strip()[-200:]))
    if rc == 0:
        check_extxyz(p("pk.xyz"), snapshot(pk, 0), 0, "packing")
    rc, out, _ = esh("export", "--format", "extxyz", rn, "--frame", str(FRAME), "-o", p("f.xyz"))
    check(rc == 0, "export extxyz --frame %d: exit %d %s" % (FRAME, rc, out.strip()[-200:]))
    if rc == 0:
        check_extxyz(p("f.xyz"), s, FRAME, "snapshot %d" % FRAME)

    # 2. --strain.
    with h5py.File(rn, "r") as f:
        steps, rows = f["particles/grains/position/step"][()], f["observables/step"][()]
        eps = f["observables/eps_yy/value"][()][np.searchsorted(rows, steps)]
    want = 0.6 * eps[1] + 0.4 * eps[2]
    rc, out, _ = esh("export", "--format", "extxyz", rn, "--strain", repr(want), "-o", p("e.xyz"))
    got = ase.io.read(p("e.xyz"), format="extxyz").info.get("frame") if rc == 0 else None
    check(got == int(np.argmin(np.abs(eps - want))), "--strain %.3g: snapshot %s, the nearest in eps_yy %s"
          % (want, got, eps.round(6).tolist()))

    # 3. lammps.
    rc, out, _ = esh("export", "--format", "lammps", rn, "--frame", str(FRAME), "-o", p("f.dump"))
    check(rc == 0, "export lammps: exit %d %s" % (rc, out.strip()[-200:]))
    if rc == 0:
        a = ase.io.read(p("f.dump"), format="lammps-dump-text")
        w = s["walls"]
        check(len(a) == N and close(a.positions[:, :2], s["pos"]) and not a.positions[:, 2].any(),
              "lammps dump: %d atoms, positions within %g (ASE orders them by id)" % (len(a), REL))
        check(close(a.cell.lengths(), [w[2] - w[0], w[3] - w[1], 2 * s["radius"].max()]),
              "lammps dump: box (W, H, 2 r_max)")

    # 4. xdmf: grains and the contact network.
    rc, out, _ = esh("export", "--format", "xdmf", rn, "--frame", str(FRAME), "-o", p("net.xdmf"))
    check(rc == 0 and os.path.exists(p("net.h5")), "export xdmf: exit %d, net.xdmf and net.h5 %s"
          % (rc, out.strip()[-200:]))
    if rc == 0:
        grids, bad = check_xdmf(p("net.xdmf"))
        check(not bad, "net.xdmf: every DataItem names a dataset of net.h5 with its dimensions and "
              "type, sizes agree: %s" % bad[:3])
        nc = len(s["fn"])
        check(grids.get("contacts", (0, 0, []))[:2] == (N, nc) and grids["contacts"][2] == ["fn", "ft"],
              "contacts grid: %d points, %d segments (the snapshot's contacts), cell attributes fn, ft: %s"
              % (N, nc, grids.get("contacts")))
        want = sorted(["radius", "vx", "vy", "omega", "sxx", "syy", "sxy"])
        check(grids.get("grains", (0, 0, []))[2] == want, "grains grid: radius, vx, vy, omega, sxx, syy, sxy")
        with h5py.File(p("net.h5"), "r") as f:
            nodes = f["contacts/nodes"][()]
            same = (np.array_equal(nodes, np.stack([s["i"], s["j"]], axis=1))
                    and np.array_equal(f["contacts/fn"][()], s["fn"])
                    and np.array_equal(f["contacts/ft"][()], s["ft"])
                    and np.array_equal(f["grains/position"][()], s["pos"]))
        check(same, "net.h5: nodes (i, j), fn, ft and positions are the run's snapshot %d exactly" % FRAME)

    # 5. The static response's sidecar.
    resp, side = p("st.h5"), p("st.xdmf")
    static = ["static", "-q", "--from", rn, "--frame", str(FRAME), "-o", resp,
              "--set", "static.unstable=remove"] + BASE
    rc, out, _ = esh(*static)
    check(rc == 0 and os.path.exists(side),
          "static response of snapshot %d: exit %d, sidecar %s" % (FRAME, rc, side))
    if rc == 0:
        grids, bad = check_xdmf(side)
        check(not bad, "st.xdmf: every DataItem names a dataset of st.h5 with its dimensions and type: %s"
              % bad[:3])
        names = grids.get("response", (0, 0, []))[2]
        check(set(["dsigma", "dsigma_xx", "dsigma_yy", "dsigma_xy", "radius", "C"]) <= set(names),
              "response grid attributes %s" % names)
        root = ET.parse(side).getroot()
        refs = {it.text.strip().split(":")[0] for it in root.iter("DataItem") if it.get("Format") == "HDF"}
        check(refs == {"st.h5"} and not [f for f in os.listdir(WORK) if f.endswith(".tmp")],
              "the sidecar names the final file (%s), no temporary left" % sorted(refs))
        with h5py.File(resp, "r") as f:
            d, t6 = f["response/dstress"][()], f["response/dstress_tensor6"][()]
            inc = np.zeros(N, np.uint8)
            inc[f["inclusion/i"][()]] = inc[f["inclusion/j"][()]] = 1
            in_c = f["response/in_C"][()]
        mapped = np.stack([d[:, 0], d[:, 2], 0 * d[:, 0], d[:, 1], 0 * d[:, 0], 0 * d[:, 0]], axis=1)
        check(np.array_equal(t6, mapped), "dstress_tensor6 = (xx, xy, 0, yy, 0, 0) of dstress exactly")
        check(np.array_equal(in_c, inc) and inc.sum() > 0,
              "in_C: the %d grains of the pairs of C" % inc.sum())
        before = open(side).read()
        rc, out, _ = esh(*static)
        check(rc == 2 and open(side).read() == before,
              "static again without --force: exit %d (2), the pair kept" % rc)
        os.utime(side, (0, 0))
        rc, out, _ = esh(*(static + ["--force"]))
        check(rc == 0 and os.stat(side).st_mtime > 0 and not check_xdmf(side)[1],
              "static --force: exit %d, the sidecar written anew with its file" % rc)

    # 6. Bad calls.
    before = sorted(os.listdir(WORK))
    xyz = open(p("f.xyz")).read() if os.path.exists(p("f.xyz")) else None
    bad_calls = [
        ("output = input", ["--format", "extxyz", rn, "-o", rn, "--force"], "is the input"),
        ("data file = input", ["--format", "xdmf", rn, "-o", p("run.xdmf"), "--force"], "is the input"),
        ("existing output", ["--format", "extxyz", rn, "-o", p("f.xyz")], "exists"),
        ("unknown format", ["--format", "pdb", rn, "-o", p("x.pdb")], "pdb"),
        ("missing input", ["--format", "extxyz", p("nope.h5"), "-o", p("x.xyz")], "nope.h5"),
        ("snapshot out of range", ["--format", "extxyz", pk, "--frame", "3", "-o", p("x.xyz")],
         "1 snapshots"),
        ("--frame and --strain",
         ["--format", "extxyz", rn, "--frame", "1", "--strain", "1e-3", "-o", p("x.xyz")], "exclude"),
    ]
    for what, args, says in bad_calls:
        rc, out, _ = esh("export", *args)
        check(rc == 2 and says in out, "%s: exit %d (2), says '%s': %s" % (what, rc, says, out.strip()[:120]))
    check(sorted(os.listdir(WORK)) == before and (xyz is None or open(p("f.xyz")).read() == xyz),
          "the bad calls wrote nothing and left the existing output as it was")
    rc, out, _ = esh("export", "--help")
    check(rc == 0 and "extxyz" in out, "export --help: exit %d (0)" % rc)

    print("test_export: %d failures" % len(FAILS))
    return 1 if FAILS else 0


if __name__ == "__main__":
    ESHELBY, WORK = sys.argv[1], sys.argv[2]
    sys.exit(main())
