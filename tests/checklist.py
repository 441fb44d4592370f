"""What the Python tests share: a list of named checks, command runners (one
that keeps stdout and stderr together, one that keeps them apart), short
forms of messages, and the small packing and biaxial run that the end-to-end
tests of one command start from."""
import os
import subprocess
import time

FAILS = []


def check(ok, what):
    """Prints one check's outcome; a failed one is remembered in FAILS."""
    print("%s  %s" % ("ok  " if ok else "FAIL", what), flush=True)
    if not ok:
        FAILS.append(what)


def run(cmd, **kw):
    """(exit status, stdout and stderr as one text, seconds)."""
    t = time.time()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, **kw)
    return p.returncode, p.stdout, time.time() - t


def eshelby(esh, args, env=None):
    """(exit status, stdout, stderr, seconds) of `eshelby ARGS`; env: variables
    set on top of this process's environment."""
    t = time.time()
    p = subprocess.run([esh] + args, capture_output=True, text=True,
                       env=dict(os.environ, **env) if env else None)
    return p.returncode, p.stdout, p.stderr, time.time() - t


def tail(s):
    """The end of a message, on one line."""
    return s.strip().replace("\n", " | ")[-300:]


def text(v):
    """An HDF5 text attribute as str (h5py gives bytes or str)."""
    return v.decode() if isinstance(v, bytes) else str(v)


def packing_and_run(esh, work, base, biaxial, what, env=None):
    """WORK/pack.h5 (`eshelby prepare` with the options base) and WORK/run.h5
    (`eshelby biaxial` from it with the options biaxial), each checked; the
    run's path, or None (after saying so) when it could not be made."""
    pack, run_h5 = os.path.join(work, "pack.h5"), os.path.join(work, "run.h5")
    rc, _, err, dt = eshelby(esh, ["prepare", "-q", "-o", pack] + base, env)
    check(rc == 0, "prepare (%s): exit %d (%.1f s) %s" % (" ".join(base), rc, dt, tail(err)))
    rc, _, err, dt = eshelby(esh, ["biaxial", "-q", "--from", pack, "-o", run_h5] + biaxial, env)
    check(rc == 0, "biaxial (%s): exit %d (%.1f s) %s" % (what, rc, dt, tail(err)))
    if rc:
        print("no biaxial run, nothing more to test")
        return None
    return run_h5
