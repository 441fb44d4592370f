#!/usr/bin/python3
"""eshelby inclusion end to end (PHYSICS 6, 7), on one small biaxial run of N = 512 grains.

  /usr/bin/python3 tests/test_inclusion_fast.py ESHELBY WORKDIR

WORKDIR is emptied first. One packing and one fast biaxial run (three
snapshots up to eps_yy = 1e-4) are made; the twins run from snapshot 1 with a
short ramp and hold (0.05 + 0.05 T0, some ten sound crossings of the box) and C
restricted to the force-bearing grains (the C of `eshelby static`). Every
check states its tolerance; a failed one is printed and the script exits 1 at
the end. Every command runs on one thread: at this size a second one gains
nothing.

alpha* = 1e-6: at 1e-2 (the default) and even 1e-4 the perturbation opens
contacts or starts slides in this packing, and the response is 20 to 80% from
odd in sigma*; at 1e-6 it is linear, and what is left is rounding that the
dynamics amplify, some 4e-9 p0 whatever alpha* (so 4e-4 of the response here).

1. The response file: exit 0; /response id, x, y, radius, inside (N), position
   (N, 2), stress0, stress1, dstress (N, 3); id a permutation of 0..N-1;
   dstress = stress1 - stress0 exactly; /inclusion i, j (|C|), xo, n, force
   (|C|, 2), |C| = n_C > 0; each xo on the circle (|xo - centre| = R) with n
   its outward normal, within 1e-12 L0; sum F* (x) n / (pi R) = sigma*
   (alpha* p0 diag(1, -1)) within 1e-12 of |sigma*|; dstress finite, and the
   grains inside V change by at least 3 times as much as those outside, on
   average (the inclusion's uniform stress against the far field's 1/r^2).
   `eshelby analyze` reads it: exit 0, a finite b4.
2. Odd in sigma*: the response to -alpha* (twin 0 reused, --unperturbed),
   |d(+) + d(-)| <= 2e-3 |d(+) - d(-)| (L2 over all grains).
3. alpha* = 0 (twin 0 reused): dstress zero, bit for bit: the perturbed twin
   without forces repeats the unperturbed one, run by another process.
4. `eshelby static` of the same snapshot and settings: exit 0, method
   "static"; it and the twins solve the same linear problem, once statically
   and once by relaxing, so their dstress agree per grain: correlation >= 0.98
   and |twins - static| <= 0.15 |static| (L2). Measured: 0.999 and 0.04 at
   this snapshot, 0.02 to 0.13 over the first five of a longer run. (The band
   angle is not compared: at this size the band fit's ring, 0.1 < r < 0.3 L0,
   reaches the walls of a box 1.1 L0 wide.)
5. A bad call: -o in a missing folder, exit 2, the folder named on stderr,
   nothing created, within 10 s although inclusion.t_hold = 1000 T0 would make
   the twins run for many minutes: the check comes before them.
6. `eshelby analyze --odd` on the responses of 1 and 2: exit 0; the pair and
   its alpha* in the summary; linear at this alpha*, so the odd part's b_k are
   those of the response alone within 2e-3 and the even part's within 2e-3
   of them (L2); the pair in the other order gives the same odd b_k and the
   even ones negated (the even part is per the first file's alpha*), bit for
   bit; the pair pooled with itself in the other order: two realisations,
   their even b_2 +-b_2 of the pair alone, the odd b_k one pair's and the even
   ones cancelled, within 1e-9 (relative); a pair with the alpha* = 0 file of
   3, or three files, is exit 2 with the reason and no summary.
"""
import json
import math
import os
import sys
import time

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from checklist import FAILS, check, eshelby, given, packing_and_run, tail, text  # noqa: E402

N = 512
BASE = ["--set", "grains.n=%d" % N]
BIAXIAL = BASE + ["--set", "biaxial.rate=2e-3", "--set", "biaxial.target_strain=1e-4",
                  "--set", "biaxial.snapshot_strain=5e-5", "--set", "biaxial.record_every=100"]
FRAME = 1
ALPHA = 1e-6
INC = BASE + ["--frame", str(FRAME), "--set", "inclusion.t_ramp=0.05", "--set", "inclusion.t_hold=0.05",
              "--set", "inclusion.force_bearing=1"]
ONE_THREAD = {"OMP_NUM_THREADS": "1"}


def run(esh, args):
    """(exit status, stdout, stderr, seconds) of `eshelby ARGS` on one thread."""
    return eshelby(esh, args, ONE_THREAD)


def alpha(a):
    return ["--set", "inclusion.alpha=%r" % a]


def dstress(path):
    with h5py.File(path, "r") as f:
        return f["response/dstress"][()]


def check_layout(f):
    """Check 1 on an open response file; returns dstress."""
    r, inc = f["response"], f["inclusion"]
    shapes = {"id": (N,), "x": (N,), "y": (N,), "radius": (N,), "inside": (N,), "position": (N, 2),
              "stress0": (N, 3), "stress1": (N, 3), "dstress": (N, 3)}
    got = {k: r[k].shape if k in r else None for k in shapes}
    check(got == shapes, "/response datasets and shapes %s" % got)
    a = r.attrs
    check(text(a["method"]) == "dynamic" and int(a["frame"]) == FRAME and a["alpha"] == ALPHA,
          "/response method %r, frame %d, alpha %g" % (text(a["method"]), a["frame"], a["alpha"]))
    check(np.array_equal(np.sort(r["id"][()]), np.arange(N)), "/response/id a permutation of 0..%d" % (N - 1))
    d = r["dstress"][()]
    check(np.array_equal(d, r["stress1"][()] - r["stress0"][()]), "dstress = stress1 - stress0 exactly")
    nc = int(a["n_C"])
    shapes = {"i": (nc,), "j": (nc,), "xo": (nc, 2), "n": (nc, 2), "force": (nc, 2)}
    got = {k: inc[k].shape if k in inc else None for k in shapes}
    check(nc > 0 and got == shapes, "/inclusion datasets and shapes %s, |C| = n_C = %d" % (got, nc))
    R, centre, sigma = a["R"], a["centre"], a["sigma_star"]
    xo, n, force = inc["xo"][()], inc["n"][()], inc["force"][()]
    off = max(np.abs(np.hypot(*(xo - centre).T) - R).max(), np.abs((xo - centre) / R - n).max())
    check(off <= 1e-12, "xo on the circle, n its outward normal: off by %.1e <= 1e-12" % off)
    want = ALPHA * np.diag([1.0, -1.0])
    check(np.abs(sigma - want).max() == 0, "sigma_star %s = alpha* p0 diag(1, -1)" % sigma.tolist())
    traction = np.einsum("ki,kj->ij", force, n) / (math.pi * R)
    err = np.abs(traction - want).max() / ALPHA
    check(err <= 1e-12, "sum F* (x) n / (pi R) = sigma* within %.1e <= 1e-12 (relative)" % err)
    ins = r["inside"][()].astype(bool)
    mag = np.linalg.norm(d, axis=1)
    check(np.isfinite(d).all(), "dstress finite")
    check(ins.any() and mag[ins].mean() >= 3 * mag[~ins].mean() > 0,
          "mean |dstress| inside V %.3g >= 3 x outside %.3g p0 (%d grains inside)"
          % (mag[ins].mean() if ins.any() else 0, mag[~ins].mean(), ins.sum()))
    return d


def odd_parts(esh, w, plus, minus, zero):
    """Check 6: `eshelby analyze --odd` on the pair (plus, minus) and on it reversed."""
    def fit(name):
        with open(w(name)) as f:
            j = json.load(f)
        return j, np.array(j["fourier"]["b"]), np.array(j["odd"]["even"]["fourier"]["b"])
    rc, out, err, _ = run(esh, ["analyze", "--odd", plus, minus, "-o", w("odd.json")])
    check(rc == 0 and "odd part of 1 pair" in out, "analyze --odd PLUS MINUS: exit %d, the odd part "
          "named %s" % (rc, tail(err)))
    rc2, _, err2, _ = run(esh, ["analyze", "--odd", minus, plus, "-o", w("odd-rev.json"), "-q"])
    check(rc2 == 0, "analyze --odd MINUS PLUS: exit %d %s" % (rc2, tail(err2)))
    if rc or rc2:
        return
    j, b, be = fit("odd.json")
    with open(w("plus.json")) as f:
        b_plus = np.array(json.load(f)["fourier"]["b"])
    pair = j["odd"]["pairs"]
    check(len(pair) == 1 and pair[0]["alpha"] == [ALPHA, -ALPHA],
          "the summary's pair: %s" % [(p["response"], p["reversed"], p["alpha"]) for p in pair])
    dev = np.linalg.norm(b - b_plus) / np.linalg.norm(b_plus)
    check(dev <= 2e-3, "linear at alpha* %g: the odd part's b_k are the response's within %.2e "
          "<= 2e-3 (L2)" % (ALPHA, dev))
    even = np.linalg.norm(be) / np.linalg.norm(b)
    check(even <= 2e-3, "the even part's b_k are %.2e <= 2e-3 of the odd part's" % even)
    _, b_r, be_r = fit("odd-rev.json")
    check(np.array_equal(b_r, b) and np.array_equal(be_r, -be),
          "the pair in the other order: the same odd b_k, the even b_k negated, exactly")
    rc, _, err, _ = run(esh, ["analyze", "--odd", plus, minus, minus, plus, "-o", w("odd2.json"), "-q",
                              "--bootstrap", "0"])
    check(rc == 0, "analyze --odd, the pair pooled with itself reversed: exit %d %s" % (rc, tail(err)))
    if rc == 0:
        j2, b2, be2 = fit("odd2.json")
        e2 = [p["even_b2"] for p in j2["odd"]["pairs"]]
        check(len(e2) == 2 and len(j2.get("realisations", [])) == 2 and e2[0] == -e2[1] == be[1],
              "two pairs, two realisations, their even b_2 %s = (b_2, -b_2) of the pair alone" % e2)
        off = np.linalg.norm(b2 - b) / np.linalg.norm(b)
        left = np.linalg.norm(be2) / np.linalg.norm(be)
        check(off <= 1e-9 and left <= 1e-9, "pooled: the odd b_k those of one pair within %.1e <= 1e-9, "
              "the even parts cancel to %.1e <= 1e-9 of one" % (off, left))
    rc, _, err, _ = run(esh, ["analyze", "--odd", plus, zero, "-o", w("bad.json")])
    check(rc == 2 and "opposite signs" in err and not os.path.exists(w("bad.json")),
          "analyze --odd with an alpha* = 0 file: exit %d == 2, said why, nothing written %s" % (rc, tail(err)))
    rc, _, err, _ = run(esh, ["analyze", "--odd", plus, minus, zero, "-o", w("bad.json")])
    check(rc == 2 and "takes pairs" in err and not os.path.exists(w("bad.json")),
          "analyze --odd with three files: exit %d == 2, said why %s" % (rc, tail(err)))


def main():
    paths = given(sys.argv, __doc__, 2)
    if not paths:
        return 2
    esh, work = paths
    w = lambda name: os.path.join(work, name)  # noqa: E731
    t_all = time.time()

    if not packing_and_run(esh, work, BASE, BIAXIAL, "to eps_yy = 1e-4", ONE_THREAD):
        return 1
    inc = ["inclusion", "-q", "--from", w("run.h5")] + INC

    # 1. the response file
    plus = w("plus.h5")
    rc, _, err, dt = run(esh, inc + alpha(ALPHA) + ["-o", plus])
    check(rc == 0 and os.path.exists(plus), "inclusion, alpha* %g: exit %d (%.1f s) %s" % (ALPHA, rc, dt, tail(err)))
    if rc:
        return 1
    with h5py.File(plus, "r") as f:
        dp = check_layout(f)
    rc, _, err, _ = run(esh, ["analyze", plus, "-o", w("plus.json")])
    b4 = json.load(open(w("plus.json"))).get("b4") if rc == 0 else None
    check(rc == 0 and isinstance(b4, (int, float)) and math.isfinite(b4),
          "analyze reads the response: exit %d, b4 = %s %s" % (rc, b4, tail(err)))

    # 2. odd in sigma*
    minus = w("minus.h5")
    rc, _, err, dt = run(esh, inc + alpha(-ALPHA) + ["--unperturbed", plus, "-o", minus])
    check(rc == 0, "inclusion, alpha* %g, twin 0 reused: exit %d (%.1f s) %s" % (-ALPHA, rc, dt, tail(err)))
    if rc == 0:
        dm = dstress(minus)
        odd = np.linalg.norm(dp + dm) / np.linalg.norm(dp - dm)
        check(odd <= 2e-3, "|d(+) + d(-)| = %.2e |d(+) - d(-)| <= 2e-3" % odd)

    # 3. alpha* = 0
    zero = w("zero.h5")
    rc, _, err, _ = run(esh, inc + alpha(0.0) + ["--unperturbed", plus, "-o", zero])
    check(rc == 0 and not np.any(dstress(zero)),
          "alpha* 0, twin 0 reused: exit %d, dstress all zeros exactly %s" % (rc, tail(err)))

    # 6. the odd and even parts (after 3: its alpha* = 0 file is a pair it refuses)
    if os.path.exists(minus):
        odd_parts(esh, w, plus, minus, zero)

    # 4. the static response
    static = w("static.h5")
    rc, _, err, dt = run(esh, ["static", "-q", "--from", w("run.h5")] + INC + alpha(ALPHA) + ["-o", static])
    check(rc == 0, "static of snapshot %d: exit %d (%.1f s) %s" % (FRAME, rc, dt, tail(err)))
    if rc == 0:
        with h5py.File(static, "r") as f:
            ds, method = f["response/dstress"][()], text(f["response"].attrs["method"])
        check(method == "static" and ds.shape == (N, 3), "static: method %r, dstress %s" % (method, ds.shape))
        corr = np.corrcoef(dp.ravel(), ds.ravel())[0, 1]
        rel = np.linalg.norm(dp - ds) / np.linalg.norm(ds)
        check(corr >= 0.98 and rel <= 0.15,
              "twins against static, per grain: correlation %.4f >= 0.98, |twins - static| = %.3f |static| <= 0.15"
              % (corr, rel))

    # 5. a bad call
    nodir = w(os.path.join("no_such_dir", "r.h5"))
    rc, _, err, dt = run(esh, inc + alpha(ALPHA) + ["--set", "inclusion.t_hold=1000", "-o", nodir])
    check(rc == 2 and "no_such_dir" in err and not os.path.exists(os.path.dirname(nodir)) and dt < 10,
          "-o in a missing folder, t_hold 1000 T0: exit %d == 2 in %.1f s < 10 s, the folder named, "
          "nothing created: %s" % (rc, dt, tail(err)))

    print("total %.1f s" % (time.time() - t_all))
    print("test_inclusion_fast: %d failures" % len(FAILS))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
