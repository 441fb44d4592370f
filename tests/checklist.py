"""What the Python tests of eshelby run share: a list of named checks and a
command runner that keeps stdout and stderr together."""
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
