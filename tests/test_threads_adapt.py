#!/usr/bin/env python3
"""[threads] adapt: a biaxial run on two threads beside busy tasks that leave one
core free steps on one thread, says so, and writes the same bits as a run on one
thread from the start. (With adapt = 0 the same run takes some 30 times longer
on a two-core machine: PERFORMANCE.md.)

Usage: test_threads_adapt.py ESHELBY WORKDIR
"""
import os
import shutil
import subprocess
import sys

import h5py
import numpy as np

ESHELBY, WORK = sys.argv[1], sys.argv[2]
N = 256
RUN = ["--set", "grains.n=%d" % N, "--set", "biaxial.rate=1e-2", "--set", "biaxial.target_strain=0.01",
       "--set", "biaxial.record_every=100", "--set", "biaxial.snapshot_strain=2e-3"]


def run(args, threads):
    env = dict(os.environ, OMP_NUM_THREADS=str(threads))
    return subprocess.run([ESHELBY] + args, capture_output=True, text=True, env=env)


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    pk = os.path.join(WORK, "pk.h5")
    r = run(["prepare", "-q", "-o", pk, "--set", "grains.n=%d" % N], 1)
    if r.returncode != 0:
        print(r.stderr)
        return 1
    fails = []
    one = os.path.join(WORK, "one.h5")
    r = run(["biaxial", "-q", "--from", pk, "-o", one] + RUN, 1)
    if r.returncode != 0:
        fails.append("the one-thread run failed: " + r.stderr)
    # Busy tasks on all cores but one: two threads then find one core free.
    cores = len(os.sched_getaffinity(0))
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(cores - 1)]
    try:
        two = os.path.join(WORK, "two.h5")
        r = run(["biaxial", "-q", "--from", pk, "-o", two] + RUN, 2)
        print(r.stderr.strip())
        if r.returncode != 0:
            fails.append("the adapting run failed: " + r.stderr)
        if "stepping on 1 of 2 threads" not in r.stderr:
            fails.append("beside %d busy tasks on %d cores, no step down to one thread" % (cores - 1, cores))
    finally:
        for b in busy:
            b.kill()
            b.wait()
    for other in (two,):
        with h5py.File(one, "r") as a, h5py.File(other, "r") as b:
            for d in ("particles/grains/position/value", "particles/grains/velocity/value",
                      "observables/sigma_yy/value"):
                if not np.array_equal(a[d][:], b[d][:]):
                    fails.append("%s differs between one thread and %s" % (d, os.path.basename(other)))
    for f in fails:
        print("FAIL " + f)
    print("test_threads_adapt: %s" % ("%d check(s) failed" % len(fails) if fails else "all checks passed"))
    return 1 if fails else 0


if __name__ == "__main__":
    sys.exit(main())
