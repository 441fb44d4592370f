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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checklist import FAILS, check, eshelby, must, tail  # noqa: E402

ESHELBY, WORK = sys.argv[1], sys.argv[2]
N = 256
RUN = ["--set", "grains.n=%d" % N, "--set", "biaxial.rate=1e-2", "--set", "biaxial.target_strain=0.01",
       "--set", "biaxial.record_every=100", "--set", "biaxial.snapshot_strain=2e-3"]


def threads(k):
    return {"OMP_NUM_THREADS": str(k)}


def main():
    shutil.rmtree(WORK, ignore_errors=True)
    os.makedirs(WORK)
    pk = os.path.join(WORK, "pk.h5")
    must(ESHELBY, ["prepare", "-q", "-o", pk, "--set", "grains.n=%d" % N], threads(1))
    one = os.path.join(WORK, "one.h5")
    rc, _, err, _ = eshelby(ESHELBY, ["biaxial", "-q", "--from", pk, "-o", one] + RUN, threads(1))
    check(rc == 0, "the one-thread run: exit %d %s" % (rc, tail(err)))
    # Busy tasks on all cores but one: two threads then find one core free.
    cores = len(os.sched_getaffinity(0))
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(cores - 1)]
    try:
        two = os.path.join(WORK, "two.h5")
        rc, _, err, _ = eshelby(ESHELBY, ["biaxial", "-q", "--from", pk, "-o", two] + RUN, threads(2))
        print(err.strip())
        check(rc == 0, "the adapting run: exit %d %s" % (rc, tail(err)))
        check("stepping on 1 of 2 threads" in err,
              "beside %d busy tasks on %d cores, a step down to one thread" % (cores - 1, cores))
    finally:
        for b in busy:
            b.kill()
            b.wait()
    for other in (two,):
        with h5py.File(one, "r") as a, h5py.File(other, "r") as b:
            for d in ("particles/grains/position/value", "particles/grains/velocity/value",
                      "observables/sigma_yy/value"):
                check(np.array_equal(a[d][:], b[d][:]),
                      "%s equal between one thread and %s" % (d, os.path.basename(other)))
    print("test_threads_adapt: %s" % ("%d check(s) failed" % len(FAILS) if FAILS else "all checks passed"))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
