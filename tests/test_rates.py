#!/usr/bin/python3
"""scripts/rates.py on synthetic biaxial outputs whose answer is known.

  /usr/bin/python3 tests/test_rates.py WORKDIR

Runs of 64 grains at mu = 0.6: the slowest rate 1e-3 on seed 1 only, up to
eps_yy = 0.6%; 1e-2 and 1e-1 on seeds 1, 2 and 3, up to 1%. Each curve is
sigma_yy = 1 + A min(e / 0.004, 1) (a plateau from 0.4% on) and a parabola
eps_v peaking at e_v; a packing moves A by 0.1 (seed - 2) and e_v by 1e-4
(seed - 2); the rate 1e-2 adds 0.01 to A and 2e-5 to e_v (a tenth of the
noise), 1e-1 adds 0.5 to A (five times it).
1. The common range is the slowest run's, 0.6%.
2. The noise of the peak is the packings' deviation, 0.1 (pooled over 1e-2 and
   1e-1, 4 degrees of freedom), to 1e-9; that of the maximum-density strain
   0.01% to 1e-9.
3. 1e-2 against 1e-3 on seed 1: the peak 0.01 higher (1e-9), the maximum
   density 0.002% later (one row of 1e-5 away: within 0.0011%), all within
   2 x noise; 1e-1: the peak 0.5 higher, outside, with its sigma_yy curve.
   The sliding fraction moves by 0.01 and the coordination by 0.02 per seed
   (their curves' noise, to 1e-9); 1e-2 adds 0.001 to the sliding fraction
   (within), 1e-1 0.05 (outside), neither moves the coordination.
   The fastest rate within the noise is 1e-2; with --factor 6 it is 1e-1.
4. The maximum-stress strain and the peak are not compared where the slowest
   run still rises at the end of the common range (its plateau cut off at
   0.3%: only the maximum density and the curves are).
5. The Markdown table and the figure are written.
6. A file without a time series is refused with its name, not a traceback.
7. --noise: one packing of 256 grains at 1e-3 and 1e-2 (seed 1, as above),
   with the noise of the 64-grain runs at 1e-2 and 1e-1 instead: the peak's
   noise is theirs, 0.1 with 4 degrees of freedom (to 1e-9), the 256 group's
   differences are seed 1's, and the table names the noise's N. Runs of
   another friction only are refused, with the friction named.
8. --static on snapshots at eps_yy = 0.1, 0.3 and 0.5% (rows 100, 300 and
   500), through a stand-in for the eshelby binary that writes a known static
   response: band angle 45 + (seed - 2) degrees (+0.1 at 1e-2, +5 at 1e-1),
   b_4 -0.3 + 0.01 (seed - 2); seed 3 "does not factorise" at 0.5%. At 0.3%
   the noise is 1 degree and 0.01 (4 dof, to 1e-9), 1e-2 is within (+0.1),
   1e-1 outside (+5); at 0.5% the noise comes from seeds 1 and 2 alone
   (0.7071 degrees); at 0.8%, no snapshot within 5%, nothing is compared. The
   stand-in gets the run's stored configuration, the rule and the snapshot's
   index, and a second call makes nothing anew. Strains out of range are
   refused.
9. --mechanical on the same snapshots, whose contacts are a ring
   through grains 0..59, a quarter of its contacts sliding, and rattlers: grain
   60 with one contact, 61 with two of 1e-6 times the median force (sliding),
   62 touching only 63, and 63 touching 62 and the ring, so that removing 62
   leaves it one. Without the rattlers the coordination is 2 (to 1e-12) and
   the sliding fraction 0.25 at 0.1 and 0.3%; at 0.2%, no snapshot within 5%,
   there is no value (named on stderr); a run without contacts in its
   snapshots is refused by name.
"""
import json
import os
import re
import subprocess
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checklist import FAILS, check, given  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
RATES = os.path.join(HERE, "..", "scripts", "rates.py")


def write_run(path, rate, seed, upto, extra_a, extra_ev, extra_s=0.0, plateau=0.004, n=64, mu=0.6):
    e = np.arange(0.0, upto + 1e-12, 1e-5)
    a = 1.0 + 0.1 * (seed - 2) + extra_a
    ev_peak = 0.001 + 1e-4 * (seed - 2) + extra_ev
    with h5py.File(path, "w") as f:
        f.create_group("parameters").attrs["config"] = (
            "[grains]\nn = %d\nseed = %d\n[contact]\nmu = %r\n[biaxial]\nrate = %r\n"
            % (n, seed, mu, rate))
        f["grains/radius"] = np.full(n, 0.01)
        obs = {"eps_yy": e, "sigma_yy": 1.0 + a * np.minimum(e / plateau, 1.0),
               "eps_v": 4e-4 - 4e-4 * ((e - ev_peak) / 0.001) ** 2,
               "sliding_fraction": 0.1 * np.minimum(e / plateau, 1.0) + 0.01 * (seed - 2) + extra_s,
               "coordination": 3.5 - 50 * e + 0.02 * (seed - 2)}
        for k, v in obs.items():
            f["observables/%s/value" % k] = v


# The stand-in binary of point 8: "static" writes its known response (as JSON,
# under the .h5 name), "analyze" copies it to the summary; each call logged.
FAKE = """#!%(python)s
import configparser, json, sys
a = sys.argv[1:]
with open(%(calls)r, "a") as f:
    f.write(" ".join(a) + "\\n")
if a[0] == "static":
    cp = configparser.ConfigParser()
    cp.read(a[a.index("-c") + 1])
    seed, rate = int(cp["grains"]["seed"]), float(cp["biaxial"]["rate"])
    eps = (0.001, 0.003, 0.005)[int(a[a.index("--frame") + 1])]
    if seed == 3 and eps == 0.005:
        sys.exit("eshelby static: K is not positive definite")
    angle = 45.0 + (seed - 2) + {1e-3: 0.0, 1e-2: 0.1, 1e-1: 5.0}[rate]
    with open(a[a.index("-o") + 1], "w") as f:
        json.dump({"band_angle_mean_deg": angle, "b4": -0.3 + 0.01 * (seed - 2), "eps_yy": eps}, f)
elif a[0] == "analyze":
    with open(a[1]) as f, open(a[a.index("-o") + 1], "w") as g:
        g.write(f.read())
"""


def add_snapshots(path):
    """Snapshots at eps_yy = 0.1, 0.3 and 0.5% (rows 100, 300 and 500) with the
    contacts of point 9."""
    ring = [(k, (k + 1) % 60, 1.0, 0.6 if k % 4 == 0 else 0.1) for k in range(60)]
    rattlers = [(0, 60, 1.0, 0.0), (1, 61, 1e-6, 0.6e-6), (2, 61, 1e-6, 0.6e-6), (62, 63, 1.0, 0.0),
                (5, 63, 1.0, 0.0)]
    c = ring + rattlers
    with h5py.File(path, "a") as f:
        rows = f["observables/eps_yy/value"].shape[0]
        f["observables/eps_yy/step"] = 10 * np.arange(rows)
        f["particles/grains/position/step"] = np.array([1000, 3000, 5000])
        f["contacts/offset"] = len(c) * np.arange(4)
        for k, name in enumerate(("i", "j", "fn", "ft")):
            f["contacts/" + name] = np.array([x[k] for x in c] * 3)


def rates(files, *extra):
    p = subprocess.run([sys.executable, RATES] + files + list(extra), stdout=subprocess.PIPE,
                       stderr=subprocess.STDOUT, text=True)
    return p.returncode, p.stdout


def main():
    paths = given(sys.argv, __doc__, 1, "test_rates.work")
    if not paths:
        return 2
    work, = paths
    shift = {1e-3: (0.0, 0.0, 0.0), 1e-2: (0.01, 2e-5, 0.001), 1e-1: (0.5, 0.0, 0.05)}
    files = []
    for rate, seeds, upto in ((1e-3, [1], 0.006), (1e-2, [1, 2, 3], 0.01), (1e-1, [1, 2, 3], 0.01)):
        for s in seeds:
            p = os.path.join(work, "r%g-s%d.h5" % (rate, s))
            write_run(p, rate, s, upto, *shift[rate])
            files.append(p)
    out = os.path.join(work, "rates.json")
    md = os.path.join(work, "rates.md")
    rc, text = rates(files, "-o", out, "--md", md, "--figure", os.path.join(work, "fig"))
    check(rc == 0 and os.path.exists(out), "rates.py exits 0: %s" % text[-300:])
    if rc:
        return 1
    g = json.load(open(out))[0]
    check(abs(g["common_eps_yy_percent"] - 0.6) < 1e-9, "common range %.4f%%" % g["common_eps_yy_percent"])
    check(abs(g["noise"]["peak_sigma_yy"] - 0.1) < 1e-9 and g["noise_dof"] == 4 and
          abs(g["noise"]["max_density_percent"] - 0.01) < 1e-9,
          "noise: peak %.6g (%d dof), maximum density %.6g%%"
          % (g["noise"]["peak_sigma_yy"], g["noise_dof"], g["noise"]["max_density_percent"]))
    r2, r1 = g["rows"]
    check(abs(r2["differences"]["peak_sigma_yy"] - 0.01) < 1e-9 and
          abs(r2["differences"]["max_density_percent"] - 0.002) < 0.0011 and r2["all_within"],
          "1e-2: peak %+.4g, maximum density %+.4g%%, all within"
          % (r2["differences"]["peak_sigma_yy"], r2["differences"]["max_density_percent"]))
    check(abs(r1["differences"]["peak_sigma_yy"] - 0.5) < 1e-9 and not r1["within"]["peak_sigma_yy"]
          and not r1["within"]["curve_sigma_yy"] and not r1["all_within"],
          "1e-1: peak %+.4g, outside with its curve" % r1["differences"]["peak_sigma_yy"])
    check(abs(g["noise"]["curve_sliding_fraction"] - 0.01) < 1e-9 and
          abs(g["noise"]["curve_coordination"] - 0.02) < 1e-9 and
          abs(r2["differences"]["curve_sliding_fraction"] - 0.001) < 1e-9 and
          r2["within"]["curve_sliding_fraction"] and
          abs(r1["differences"]["curve_sliding_fraction"] - 0.05) < 1e-9 and
          not r1["within"]["curve_sliding_fraction"] and r1["within"]["curve_coordination"],
          "sliding and coordination curves: noise %.4g and %.4g; 1e-2's sliding %+.4g within, "
          "1e-1's %+.4g outside" % (g["noise"]["curve_sliding_fraction"], g["noise"]["curve_coordination"],
                                    r2["differences"]["curve_sliding_fraction"],
                                    r1["differences"]["curve_sliding_fraction"]))
    check(g["fastest_within_noise"] == 1e-2, "fastest within the noise: %g" % g["fastest_within_noise"])
    rc, _ = rates(files, "-o", out, "--factor", "6")
    check(rc == 0 and json.load(open(out))[0]["fastest_within_noise"] == 1e-1,
          "--factor 6: the fastest is 1e-1")
    # 4. a slowest run still rising: only the maximum density and the curves
    cut = os.path.join(work, "cut")
    os.makedirs(cut)
    files2 = []
    for p in files:
        q = os.path.join(cut, os.path.basename(p))
        m = re.fullmatch(r"r(.+)-s(\d+)\.h5", os.path.basename(p))
        rate, s = float(m.group(1)), int(m.group(2))
        write_run(q, rate, s, 0.003 if rate == 1e-3 else 0.01, *shift[rate], plateau=0.004)
        files2.append(q)
    rc, _ = rates(files2, "-o", out)
    g = json.load(open(out))[0] if rc == 0 else {}
    check(rc == 0 and g["slowest_rising"] and g["compared"] == ["max_density_percent"] and
          set(g["rows"][0]["differences"]) == {"max_density_percent", "curve_sigma_yy", "curve_eps_v",
                                               "curve_sliding_fraction", "curve_coordination"},
          "slowest run rising: compared %s" % g.get("compared"))
    check(os.path.exists(md) and "fastest within 2 x noise: **0.01**" in open(md).read() and
          open(os.path.join(work, "fig-N64-mu0.6.png"), "rb").read(8) == b"\x89PNG\r\n\x1a\n",
          "the Markdown table and the figure are written")
    # 6. a file that is no biaxial output: its name and what it lacks, no traceback
    bare = os.path.join(work, "bare.h5")
    with h5py.File(bare, "w") as f:
        f["grains/radius"] = np.full(4, 0.01)
    rc, text = rates([bare, files[0]])
    check(rc != 0 and "bare.h5: no observables/eps_yy" in text and "Traceback" not in text,
          "a file without a time series is refused by name: %s" % text.strip()[-120:])
    # 7. --noise: a size run on one packing, the noise from the 64-grain packings
    big = os.path.join(work, "big")
    os.makedirs(big)
    one = []
    for rate in (1e-3, 1e-2):
        q = os.path.join(big, "n256-r%g-s1.h5" % rate)
        write_run(q, rate, 1, 0.006 if rate == 1e-3 else 0.01, *shift[rate], n=256)
        one.append(q)
    noise = [p for p in files if not os.path.basename(p).startswith("r0.001-")]
    rc, text = rates(one, "-o", out, "--md", md, "--noise", *noise)
    g = json.load(open(out))[0] if rc == 0 else {}
    check(rc == 0 and g["n"] == 256 and abs(g["noise"]["peak_sigma_yy"] - 0.1) < 1e-9 and
          g["noise_dof"] == 4 and len(g["noise_from"]) == 6 and
          abs(g["rows"][0]["differences"]["peak_sigma_yy"] - 0.01) < 1e-9 and
          "noise (sd, 4 dof, N = 64)" in open(md).read(),
          "--noise: N %s, peak noise %s (%s dof) from %s runs: %s"
          % (g.get("n"), g.get("noise", {}).get("peak_sigma_yy"), g.get("noise_dof"),
             len(g.get("noise_from") or []), text.strip()[-200:]))
    other = os.path.join(big, "mu2.h5")
    write_run(other, 1e-2, 1, 0.01, 0.0, 0.0, mu=2.0)
    rc, text = rates(one, "--noise", other, one[1])
    check(rc != 0 and "mu 0.6" in text and "Traceback" not in text,
          "--noise without two runs of the group's friction is refused: %s" % text.strip()[-160:])
    # 8. --static through a stand-in binary
    for p in files:
        add_snapshots(p)
    fake = os.path.join(work, "fake-eshelby")
    calls = os.path.join(work, "fake-calls.txt")
    with open(fake, "w") as f:
        f.write(FAKE % {"python": sys.executable, "calls": calls})
    os.chmod(fake, 0o755)
    sdir = os.path.join(work, "static")
    st = ["--static", fake, "--at", "0.3,0.5,0.8", "--static-dir", sdir, "-o", out]
    rc, text = rates(files, *st)
    g = json.load(open(out))[0] if rc == 0 else {"noise": {}, "rows": [{}, {}]}
    nz, (r2, r1) = g["noise"], g["rows"]
    d2, d1 = r2.get("differences", {}), r1.get("differences", {})
    check(rc == 0 and abs(nz.get("static_angle_at_0.3", 0) - 1.0) < 1e-9 and
          abs(nz.get("static_b4_at_0.3", 0) - 0.01) < 1e-9 and
          abs(d2.get("static_angle_at_0.3", 0) - 0.1) < 1e-9 and r2["within"]["static_angle_at_0.3"] and
          abs(d1.get("static_angle_at_0.3", 0) - 5.0) < 1e-9 and not r1["within"]["static_angle_at_0.3"],
          "--static at 0.3%%: noise %s deg, %s; 1e-2 %+.4g within, 1e-1 %+.4g outside: %s"
          % (nz.get("static_angle_at_0.3"), nz.get("static_b4_at_0.3"), d2.get("static_angle_at_0.3", 0),
             d1.get("static_angle_at_0.3", 0), text.strip()[-200:]))
    check(rc == 0 and abs(nz.get("static_angle_at_0.5", 0) - 0.5 ** 0.5) < 1e-9 and
          "static_angle_at_0.8" not in d2 and "static_angle_at_0.8" not in d1,
          "--static: at 0.5%% (seed 3 unsolved) the noise %s; at 0.8%% nothing compared (%s)"
          % (nz.get("static_angle_at_0.5"), sorted(k for k in d2 if k.startswith("static"))))
    made = open(calls).read().split("\n") if os.path.exists(calls) else []
    statics = [c for c in made if c.startswith("static ")]
    check(len(statics) == 2 * len(files) and
          all("static.sliding=stuck" in c and " -c " in c and " --frame " in c for c in statics),
          "--static: %d static calls for %d runs at the 2 snapshots, each with the run's configuration, the "
          "rule and the snapshot" % (len(statics), len(files)))
    rc, _ = rates(files, *st)
    check(rc == 0 and len(open(calls).read().split("\n")) == len(made), "--static: a second call makes nothing anew")
    rc, text = rates(files, "--static", fake, "--at", "0,0.3")
    check(rc != 0 and "above 0 and below 100" in text and "Traceback" not in text,
          "--at out of range refused: %s" % text.strip()[-100:])
    # 9. --mechanical: the load-bearing network at the snapshots
    rc, text = rates(files, "--mechanical", "--at", "0.1,0.2,0.3", "-o", out)
    g = json.load(open(out))[0] if rc == 0 else {"runs": []}
    vals = [(r.get("mech_z_at_0.1"), r.get("mech_sliding_at_0.1"), r.get("mech_z_at_0.3"),
             r.get("mech_sliding_at_0.3"), r.get("mech_z_at_0.2")) for r in g["runs"]]
    check(rc == 0 and len(vals) == len(files) and
          all(abs(z1 - 2.0) < 1e-12 and abs(s1 - 0.25) < 1e-12 and abs(z3 - 2.0) < 1e-12 and
              abs(s3 - 0.25) < 1e-12 and z2 is None for z1, s1, z3, s3, z2 in vals) and
          "no snapshot within 5% of eps_yy = 0.2%" in text,
          "--mechanical: z and sliding without rattlers %s" % (vals[:1],))
    rc, text = rates(one, "--mechanical")
    check(rc != 0 and "no contacts in its snapshots" in text and "Traceback" not in text,
          "--mechanical without contacts refused by name: %s" % text.strip()[-120:])
    print("test_rates: %d failures" % len(FAILS))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
