"""The prepare and biaxial commands end to end (PHYSICS 3, 5), on N = 1024 grains.

Run by ctest as: test_biaxial.py ESHELBY_BINARY SOURCE_DIR. Each check states
its tolerance; a failed check is printed and the script exits 1 at the end.

  1. prepare: the wall stresses equal p0 within 1e-3, the kinetic energy per
     grain and the wall speeds are below the configured thresholds, the
     packing fraction lies in [0.80, 0.87].
  2. quasi-static: the Love stress of the prepared packing (sum of per-grain
     stress times grain area over the box area) equals the wall stresses
     within 2%, and so does the top-wall stress during loading (mean ratio
     over the snapshots).
  3. a fast biaxial run (mu 0.6, 1e-2 H0/T0, to eps_yy = 3%): compaction
     (eps_v > 0) then dilatancy (eps_v < -0.5% at the end), a peak of
     sigma_yy before 80% of the run at least 5% above the mean of its last
     fifth; the right wall holds sigma_xx = p0 within 2%, time-averaged.
  4. output layout (H5MD groups, provenance, units, contacts with ids i < j,
     XDMF sidecar) as read by h5py; figures drawn; scripts/macro.py gives
     the run's peak, state strains, sliding fraction and inertial number as
     computed here (to 1e-12) and draws its figures.
  5. output never changes the trajectory: snapshots and rows at every step,
     or every 200 steps, give the same state at the same steps, bit for bit.
  6. on N = 2048 grains, two of the step loop's grain chunks: a run killed by
     SIGKILL at a random point of its progress, and one stopped by SIGTERM,
     both started on 2 threads (each thread's grains stored apart): each was
     still running (status -9, or 143 after its checkpoint; fewer rows than
     the uninterrupted run), its file stays readable up to its last flush, and
     resumed on 1 thread it ends bitwise identical to the uninterrupted run on
     1 (every dataset). Uninterrupted on 2 threads it is the run on 1 too, and
     its last checkpoint is the same file, byte for byte (grains by id, not
     in the storage order of either). Again by SIGTERM with rolling friction
     (contact.mu_r = 0.2), whose run has contacts at the rolling limit
     (rolling_fraction above 1%) and rolling springs; without it, none.
  7. bad configurations: each class gets its message and status 2, and
     nothing is written or overwritten.
  8. the progress lines: the share done that each reports is the top wall's
     (the wall leads the packing's eps_yy), at least eps_yy over the target
     (100% at most), never falls by more than 0.2 percentage points from one
     line to the next, and the last line says 100.0%.
"""
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checklist import FAILS, check, eshelby, run  # noqa: E402

ESHELBY, SOURCE = sys.argv[1], sys.argv[2]
N = 1024
BASE = ["--set", "grains.n=%d" % N]
RATE = ["--set", "biaxial.rate=1e-2", "--set", "biaxial.record_every=100", "--set", "biaxial.snapshot_strain=1e-3"]
FAST = BASE + RATE
# Item 6's runs: two of the step loop's grain chunks (FORCES_GRAIN_CHUNK), so
# that a run on 2 threads stores each thread's share grouped by its edges
# (cells_group_shares) and its checkpoint holds that order, not one thread's.
N_RESUME = 2048


def datasets(path):
    out = {}
    with h5py.File(path, "r") as f:
        def visit(name, obj):
            if isinstance(obj, h5py.Dataset):
                out[name] = obj[()]
        f.visititems(visit)
    return out


def same_datasets(a, b, what):
    da, db = datasets(a), datasets(b)
    differ = [k for k in da if k not in db or not np.array_equal(da[k], db[k])]
    check(set(da) == set(db) and not differ,
          "%s: %d datasets, all equal bit for bit%s" % (what, len(da), (" (differ: %s)" % differ[:5]) if differ else ""))


def obs(f, name):
    return f["observables/%s/value" % name][:]


def test_prepare(d):
    pk = os.path.join(d, "pack.h5")
    t0 = time.time()
    rc, stdout, stderr, _ = eshelby(ESHELBY, ["prepare", "-q", "-o", pk] + BASE)
    check(rc == 0, "prepare exits 0 (%.1f s): %s" % (time.time() - t0, stderr.strip()[-300:]))
    print(stdout)
    with h5py.File(pk, "r") as f:
        sxx, syy = obs(f, "sigma_xx")[-1], obs(f, "sigma_yy")[-1]
        check(abs(sxx - 1) < 1e-3 and abs(syy - 1) < 1e-3, "prepared wall stresses %.5f %.5f = p0 within 1e-3" % (sxx, syy))
        ke, vr, vt = obs(f, "ke")[-1], obs(f, "v_right")[-1], obs(f, "v_top")[-1]
        check(ke < 1e-7 and abs(vr) < 1e-5 and abs(vt) < 1e-5,
              "prepared: ke %.2e < 1e-7 p0 <a>, wall speeds %.1e %.1e < 1e-5 L0/T0" % (ke, vr, vt))
        phi = obs(f, "phi")[-1]
        check(0.80 <= phi <= 0.87, "packing fraction %.4f in [0.80, 0.87]" % phi)
        r_ = f["grains/radius"][:]
        s = f["grains/stress/value"][-1]
        w = f["particles/grains/box/walls/value"][-1]
        love = (s * (np.pi * r_ ** 2)[:, None]).sum(0) / ((w[2] - w[0]) * (w[3] - w[1]))
        check(abs(love[0] / sxx - 1) < 0.02 and abs(love[1] / syy - 1) < 0.02,
              "Love stress (%.4f, %.4f) = wall stresses (%.4f, %.4f) within 2%%" % (love[0], love[1], sxx, syy))
    return pk


def test_biaxial(d, pk):
    out = os.path.join(d, "run.h5")
    t0 = time.time()
    rc, stdout, stderr, _ = eshelby(ESHELBY, ["biaxial", "-q", "--from", pk, "-o", out, "--set", "biaxial.target_strain=0.03"] + FAST)
    check(rc == 0, "biaxial exits 0 (%.1f s): %s" % (time.time() - t0, stderr.strip()[-300:]))
    with h5py.File(out, "r") as f:
        eyy, ev, syy, sxx = obs(f, "eps_yy"), obs(f, "eps_v"), obs(f, "sigma_yy"), obs(f, "sigma_xx")
        early = eyy < 0.005
        check(ev[early].max() > 0, "compaction: max eps_v %.2e > 0 before eps_yy = 0.5%%" % ev[early].max())
        check(ev[-1] < -0.005, "dilatancy: final eps_v %.2e < -0.5%%" % ev[-1])
        k = int(np.argmax(syy))
        tail = syy[eyy >= 0.8 * eyy[-1]].mean()
        check(eyy[k] < 0.8 * eyy[-1] and syy[k] > 1.05 * tail,
              "peak sigma_yy %.3f p0 at eps_yy %.4f, above 1.05 x the final mean %.3f" % (syy[k], eyy[k], tail))
        late = eyy > 0.1 * eyy[-1]
        check(abs(sxx[late].mean() - 1) < 0.02, "right wall: mean sigma_xx %.4f = p0 within 2%%" % sxx[late].mean())
        # Love stress against the top wall in the snapshots after the first.
        r_ = f["grains/radius"][:]
        st, walls = f["grains/stress/value"], f["particles/grains/box/walls/value"][:]
        fsteps, osteps = f["particles/grains/position/step"][:], f["observables/step"][:]
        ratios = []
        for fr in range(1, st.shape[0]):
            w = walls[fr]
            love_yy = (st[fr][:, 1] * np.pi * r_ ** 2).sum() / ((w[2] - w[0]) * (w[3] - w[1]))
            ratios.append(love_yy / syy[np.searchsorted(osteps, fsteps[fr])])
        check(abs(np.mean(ratios) - 1) < 0.02, "loading: Love sigma_yy / top-wall sigma_yy = %.4f (mean of %d snapshots), 1 within 2%%"
              % (np.mean(ratios), len(ratios)))
        # Layout.
        check(list(f["h5md"].attrs["version"]) == [1, 1], "h5md version [1, 1]")
        check(f["h5md/creator"].attrs["name"] in ("eshelby", b"eshelby"), "h5md creator eshelby")
        p = f["parameters"].attrs
        for key in ("config", "version", "git", "compiler", "flags", "threads", "seed", "command"):
            check(key in p, "provenance attribute %s" % key)
        cfg = p["config"] if isinstance(p["config"], str) else p["config"].decode()
        check("[contact]" in cfg and "target_strain = 0.03" in cfg, "the complete configuration is stored")
        check(f["particles/grains/position/value"].attrs["unit"] in ("L0", b"L0"), "units on datasets")
        nf = f["particles/grains/position/value"].shape[0]
        check(nf >= 30, "%d snapshots for 3%% strain at 1e-3" % nf)
        i, j = f["contacts/i"][:], f["contacts/j"][:]
        off = f["contacts/offset"][:]
        check(len(off) == nf + 1 and off[-1] == len(i) and (i < j).all(), "contacts: offsets per frame, ids i < j")
    root = ET.parse(out[:-3] + ".xdmf").getroot()
    check(len(root.findall(".//Grid[@GridType='Uniform']")) == nf, "XDMF sidecar lists every snapshot")
    prefix = os.path.join(d, "fig")
    rc, _, _ = run([sys.executable, os.path.join(SOURCE, "scripts", "plot_biaxial.py"), out, "-o", prefix])
    for s in ("-stress.png", "-volume.png"):
        ok = os.path.exists(prefix + s) and open(prefix + s, "rb").read(8) == b"\x89PNG\r\n\x1a\n"
        check(rc == 0 and ok, "figure %s drawn" % (prefix + s))
    # scripts/macro.py: the run's numbers as this test computes them.
    table, mprefix = os.path.join(d, "macro.json"), os.path.join(d, "macro")
    rc, mout, _ = run([sys.executable, os.path.join(SOURCE, "scripts", "macro.py"), out, "-o", table,
                       "--figure", mprefix])
    check(rc == 0 and os.path.exists(table), "macro.py exits 0: %s" % mout.strip()[-300:])
    if rc == 0:
        m = json.load(open(table))[0]
        smooth = np.convolve(syy, np.ones(11) / 11, mode="same")
        ipk = int(np.argmax(smooth >= smooth.max() - 0.01 * abs(smooth.max())))
        with h5py.File(out, "r") as f:
            slide, rmean = obs(f, "sliding_fraction"), f["grains/radius"][:].mean()
        check((m["n"], m["mu"], m["mu_r"], m["rate"]) == (N, 0.6, 0.0, 1e-2),
              "macro.py: N, mu, mu_r and rate from the stored configuration: %s"
              % [m["n"], m["mu"], m["mu_r"], m["rate"]])
        check(abs(m["peak_sigma_yy"] - smooth.max()) < 1e-12
              and abs(m["max_stress_percent"] - 100 * eyy[ipk]) < 1e-12
              and abs(m["max_density_percent"] - 100 * eyy[int(np.argmax(ev))]) < 1e-12,
              "macro.py: peak %.4f at %.4f%%, maximum density at %.4f%%, as computed here"
              % (m["peak_sigma_yy"], m["max_stress_percent"], m["max_density_percent"]))
        check(abs(m["max_sliding_before_peak"] - slide[:ipk + 1].max()) < 1e-15
              and abs(m["inertial_number"] - 1e-2 * 2 * rmean) < 1e-15,
              "macro.py: sliding fraction before the peak %.4f, I = %.3g"
              % (m["max_sliding_before_peak"], m["inertial_number"]))
        for s in ("-stress.png", "-volume.png", "-sliding.png", "-coordination.png"):
            check(open(mprefix + s, "rb").read(8) == b"\x89PNG\r\n\x1a\n", "macro.py figure %s" % s)


def test_output_invariance(d, pk):
    every = os.path.join(d, "every.h5")
    rare = os.path.join(d, "rare.h5")
    common = ["biaxial", "-q", "--from", pk] + BASE + ["--set", "biaxial.rate=1e-2"]
    rc1, _, _, _ = eshelby(ESHELBY, common + ["-o", every, "--set", "biaxial.record_every=1", "--set", "biaxial.snapshot_strain=0",
                       "--set", "biaxial.target_strain=2e-4"])
    rc2, _, _, _ = eshelby(ESHELBY, common + ["-o", rare, "--set", "biaxial.record_every=200", "--set", "biaxial.snapshot_strain=5e-5",
                       "--set", "biaxial.target_strain=1.5e-4"])
    check(rc1 == 0 and rc2 == 0, "runs with snapshots at every step and without")
    with h5py.File(every, "r") as a, h5py.File(rare, "r") as b:
        fa, fb = a["particles/grains/position/step"][:], b["particles/grains/position/step"][:]
        check(len(fa) > 100, "%d snapshots in the run with a snapshot at every step" % len(fa))
        common_steps = [s for s in fb if s in set(fa)]
        check(len(common_steps) == len(fb) and len(fb) >= 3, "every snapshot of the second run at a step of the first: %s" % common_steps)
        same = True
        for s in common_steps:
            ka, kb = int(np.where(fa == s)[0][0]), int(np.where(fb == s)[0][0])
            for ds in ("particles/grains/position/value", "particles/grains/velocity/value", "grains/omega/value",
                       "grains/stress/value"):
                same &= np.array_equal(a[ds][ka], b[ds][kb])
        check(same, "positions, velocities, spins and stresses equal bit for bit at steps %s" % common_steps)
        sa, sb = a["observables/step"][:], b["observables/step"][:]
        rows = np.searchsorted(sa, sb)
        for name in ("sigma_xx", "sigma_yy", "wall_right", "ke_trans", "contacts"):
            check(np.array_equal(a["observables/%s/value" % name][:][rows], b["observables/%s/value" % name][:]),
                  "observable %s equal at every common step" % name)


def progress_until(p, eps):
    """Reads the progress lines of a running biaxial command (on its stderr)
    until one reports eps_yy >= eps; True when one did, False when the
    command ended first."""
    for line in p.stderr:
        words = line.split()
        try:
            if float(words[words.index("eps_yy") + 1]) >= eps:
                return True
        except (ValueError, IndexError):
            continue
    return False


def prepare_resume(d):
    """The packing of item 6, N_RESUME grains."""
    pk = os.path.join(d, "pack-%d.h5" % N_RESUME)
    rc, stdout, stderr, _ = eshelby(ESHELBY, ["prepare", "-q", "-o", pk, "--set", "grains.n=%d" % N_RESUME])
    check(rc == 0, "prepare of %d grains exits 0: %s" % (N_RESUME, stderr.strip()[-300:]))
    return pk


def test_kill_resume(d, pk, extra=(), signals=(signal.SIGKILL, signal.SIGTERM), tag=""):
    """A run started on 2 threads, stopped at a random point between 15% and
    45% of its target strain (the progress lines, every 0.1 s, say where it is;
    the run lasts seconds and writes a checkpoint at every tenth of the target
    strain, its snapshots), then resumed
    on 1 thread, must end bitwise identical to the uninterrupted run on 1.
    threads.adapt = 0 keeps each run on the threads it was given, even beside
    busy tasks: the part run on 2 threads is kept short for that. extra: more
    options for every run (tag names its files)."""
    args = ["biaxial", "--from", pk, "--set", "biaxial.target_strain=0.01", "--set", "biaxial.checkpoint_interval=0",
            "--set", "output.progress_interval=0.1", "--set", "threads.adapt=0",
            "--set", "grains.n=%d" % N_RESUME] + RATE + list(extra)
    one, two = (dict(os.environ, OMP_NUM_THREADS=t) for t in ("1", "2"))
    target = [float(a.split("=")[1]) for a in args if a.startswith("biaxial.target_strain=")][-1]
    ref = os.path.join(d, "ref%s.h5" % tag)
    check(eshelby(ESHELBY, args + ["-q", "-o", ref], one)[0] == 0, "uninterrupted reference run%s, 1 thread" % tag)
    with h5py.File(ref, "r") as f:
        ref_rows = f["observables/step"].shape[0]
        rolling = obs(f, "rolling_fraction")
        theta = f["contacts/theta_r"][:]
    if extra:
        check(rolling.max() > 0.01 and np.abs(theta).max() > 0,
              "%s: contacts at the rolling limit (up to %.3f) and rolling springs (up to %.3g) in the run"
              % (tag, rolling.max(), np.abs(theta).max()))
    else:
        check(rolling.max() == 0 and not theta.any(), "without rolling friction: no rolling springs")
        both = os.path.join(d, "ref-2threads.h5")
        check(eshelby(ESHELBY, args + ["-q", "-o", both], two)[0] == 0, "the same run on 2 threads")
        same_datasets(ref, both, "uninterrupted on 2 threads against 1")
        with open(ref[:-3] + ".ckpt", "rb") as a, open(both[:-3] + ".ckpt", "rb") as b:
            check(a.read() == b.read(), "the last checkpoints of the runs on 1 and 2 threads are the same bytes")
    rng = random.Random(12345)
    for sig in signals:
        out = os.path.join(d, "killed%s-%d.h5" % (tag, sig))
        ckpt = out[:-3] + ".ckpt"
        at = rng.uniform(0.15, 0.45)
        p = subprocess.Popen([ESHELBY] + args + ["-o", out], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                             text=True, env=two)
        running = progress_until(p, at * target)
        had_ckpt = os.path.exists(ckpt)
        p.send_signal(sig)
        p.communicate()
        check(running and had_ckpt, "signal %d sent at %.0f%% of the target strain, while it ran, after a checkpoint" % (sig, 100 * at))
        want = -signal.SIGKILL if sig == signal.SIGKILL else 128 + signal.SIGTERM
        check(p.returncode == want, "signal %d: exit status %d == %d (SIGKILL: killed; SIGTERM: 143 after a checkpoint)"
              % (sig, p.returncode, want))
        # Killed, the file is read as SWMR up to its last flush; stopped, it was closed cleanly.
        with h5py.File(out, "r", swmr=sig == signal.SIGKILL) as f:
            rows, frames = f["observables/step"].shape[0], f["particles/grains/position/value"].shape[0]
            threads = int(f["parameters"].attrs["threads"])
        check(0 < rows < ref_rows and frames >= 1,
              "signal %d: output readable, %d rows (fewer than the reference's %d), %d snapshots"
              % (sig, rows, ref_rows, frames))
        check(threads == 2, "signal %d: the interrupted run was started on %d threads == 2" % (sig, threads))
        rc, stdout, stderr, _ = eshelby(ESHELBY, args + ["-q", "-o", out, "--resume"], one)
        check(rc == 0, "resume after signal %d exits 0: %s" % (sig, stderr.strip()[-300:]))
        same_datasets(ref, out, "signal %d, started on 2 threads and resumed on 1, against the uninterrupted run on 1" % sig)
        rc, stdout, stderr, _ = eshelby(ESHELBY, args + ["-q", "-o", out, "--resume"], one)
        check(rc == 0 and "already complete" in stdout, "resuming a finished run does nothing")


def test_rolling_resume(d, pk):
    """The rolling springs (contact.mu_r) go into the checkpoint: a run with
    them, stopped by SIGTERM and resumed, is the uninterrupted run bit for bit
    (to eps_yy = 0.4%, to keep it short)."""
    test_kill_resume(d, pk, ["--set", "contact.mu_r=0.2", "--set", "biaxial.target_strain=0.004"],
                     (signal.SIGTERM,), "-rolling")


def test_progress(d, pk):
    """Item 8 on a run's progress lines (every 0.1 s, not on a terminal)."""
    target = 0.01
    r = subprocess.run([ESHELBY, "biaxial", "--from", pk, "--set", "biaxial.target_strain=%g" % target,
                        "--set", "output.progress_interval=0.1", "-o", os.path.join(d, "progress.h5")] + FAST,
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines = [ln.split() for ln in r.stderr.splitlines() if "% eps_yy" in ln and " ETA " in ln]
    shares = [float(w[0].rstrip("%")) for w in lines]
    eps = [float(w[w.index("eps_yy") + 1]) for w in lines]
    check(r.returncode == 0 and len(lines) >= 5, "progress: run done with %d progress lines (5 or more)" % len(lines))
    if not lines:
        return
    lag = min(sh - min(100.0, 100.0 * e / target) for sh, e in zip(shares, eps))
    check(lag >= -0.1, "progress: every line's share done at least eps_yy over the target (smallest lead %.2f "
          "points, -0.1 allowed for the print's rounding)" % lag)
    drop = max([a - b for a, b in zip(shares, shares[1:])] + [0.0])
    check(drop <= 0.2, "progress: the share done never falls by more than 0.2 points (largest fall %.2f)" % drop)
    check(shares[-1] == 100.0, "progress: the last line says %.1f%% (100.0%%)" % shares[-1])


def test_bad_config(d, pk):
    ini = os.path.join(d, "bad.ini")
    with open(ini, "w") as f:
        f.write("[grains]\nn = 1024\nbogus = 1\n[contact]\nmu = abc\ne_n = 1.5\n[nosuch]\nx = 1\n")
    out = os.path.join(d, "never.h5")
    rc, stdout, stderr, _ = eshelby(ESHELBY, ["biaxial", "--from", pk, "-c", ini, "-o", out])
    check(rc == 2, "bad file: status %d == 2" % rc)
    for frag in ("bad.ini:3", "bogus", "bad.ini:5", "mu", "bad.ini:6", "e_n", "(0, 1]", "bad.ini:7", "nosuch"):
        check(frag in stderr, "bad file: message names %r" % frag)
    check(not os.path.exists(out), "bad file: nothing written")
    cases = [
        (["--set", "numerics.c_dt=0.5"], "c_dt"),
        (["--set", "contact.mu"], "--set"),
        (["--set", "biaxial.target_strain=-1"], "target_strain"),
        (["-c", os.path.join(d, "missing.ini")], "missing.ini"),
        (["--set", "grains.n=2048"], "grains.n"),
        (["--set", "contact.mu_r=2"], "contact.mu_r"),
        (["--bogus-option"], "bogus-option"),
    ]
    for extra, frag in cases:
        rc, stdout, stderr, _ = eshelby(ESHELBY, ["biaxial", "--from", pk, "-o", out] + BASE + extra)
        check(rc == 2 and frag in stderr and not os.path.exists(out),
              "%s: status %d == 2, message names %r, nothing written" % (" ".join(extra), rc, frag))
    rc, stdout, stderr, _ = eshelby(ESHELBY, ["biaxial", "-o", out, "--resume"] + BASE)
    check(rc == 2 and not os.path.exists(out), "--resume without a checkpoint: status 2")
    before = open(pk, "rb").read()
    rc, stdout, stderr, _ = eshelby(ESHELBY, ["prepare", "-o", pk] + BASE)
    check(rc == 2 and "--force" in stderr and open(pk, "rb").read() == before,
          "an existing output is not overwritten without --force")


def main():
    with tempfile.TemporaryDirectory() as d:
        t = time.time()
        pk = test_prepare(d)
        pk_resume = prepare_resume(d)
        for test in (test_biaxial, test_output_invariance, test_kill_resume, test_rolling_resume, test_progress,
                     test_bad_config):
            t1 = time.time()
            test(d, pk_resume if test in (test_kill_resume, test_rolling_resume) else pk)
            print("  (%s: %.1f s)" % (test.__name__, time.time() - t1))
        print("total %.1f s" % (time.time() - t))
    if FAILS:
        print("test_biaxial: %d check(s) failed" % len(FAILS))
        sys.exit(1)
    print("test_biaxial: all checks passed")


main()
