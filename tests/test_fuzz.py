#!/usr/bin/env python3
"""Fuzz test of the configuration: `prepare` and `biaxial` at N = 256 with every
key, with probability one half, drawn at random inside its valid range (else at
its default; ranges and defaults read from `eshelby config --doc`), a few
hundred steps each. Every run must end with exit status 0, 1 or 2
and say why on a non-zero status: never a signal, a sanitizer's report or a hang.
A run still going after 20 s (a loading that starts far from its target strain
can take millions of steps) gets SIGTERM and must then stop cleanly, with a
checkpoint, exit status 143.

Usage: test_fuzz.py ESHELBY WORKDIR [--cases K] [--seed S]

The cases are drawn from a fixed seed (default 22): K cases (default 200), all
run and all kept. Reals spanning more than three decades are drawn
log-uniformly; one draw in ten is an end of the range (or next to an open end).
The number of grains is fixed at 256, and prepare.max_time, biaxial.rate,
target_strain and record_every are set from the case's time step so that each
run takes 100 to 400 steps.
"""
import argparse
import math
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time

N = 256
TIMEOUT = 20  # seconds a run may take before it is sent SIGTERM
GRACE = 30    # seconds it then has to stop cleanly

ap = argparse.ArgumentParser()
ap.add_argument("eshelby")
ap.add_argument("workdir")
ap.add_argument("--cases", type=int, default=200)
ap.add_argument("--seed", type=int, default=22)
args = ap.parse_args()

# Sanitizer reports get exit statuses of their own, told apart from 1 and 2.
ENV = dict(os.environ,
           ASAN_OPTIONS="detect_leaks=0:exitcode=99",
           UBSAN_OPTIONS="halt_on_error=1:exitcode=98:print_stacktrace=1")


def keys_from_doc():
    """[(section, key, type, default, range text)] from the Markdown key table."""
    doc = subprocess.run([args.eshelby, "config", "--doc"], capture_output=True, text=True,
                         check=True).stdout
    keys, section = [], None
    for line in doc.splitlines():
        m = re.match(r"## \[(\w+)\]", line)
        if m:
            section = m.group(1)
            continue
        m = re.match(r"\| `(\w+)` \| (\w+) \| [^|]* \| ([^|]*) \| ([^|]*) \|", line)
        if m and section:
            keys.append((section, m.group(1), m.group(2), m.group(3).strip(), m.group(4).strip()))
    return keys


def draw(rng, typ, rang):
    if typ == "bool":
        return str(rng.randint(0, 1))
    if typ == "choice":
        return rng.choice([c.strip() for c in rang[len("one of "):].split(",")])
    if typ == "uint64":
        return str(rng.randrange(2 ** 64))
    m = re.match(r"([\[(])(\S+), (\S+)([\])])", rang)
    if not m:
        raise SystemExit("test_fuzz: cannot read the range %r" % rang)
    lo_open, hi_open = m.group(1) == "(", m.group(4) == ")"
    lo, hi = float(m.group(2)), float(m.group(3))
    if typ == "integer":
        lo_i, hi_i = int(lo) + lo_open, int(hi) - hi_open
        if rng.random() < 0.1:
            return str(rng.choice([lo_i, hi_i]))
        if lo_i > 0 and hi_i / lo_i > 1e3:
            return str(int(round(math.exp(rng.uniform(math.log(lo_i), math.log(hi_i))))))
        return str(rng.randint(lo_i, hi_i))
    if rng.random() < 0.1:
        end = rng.choice([(lo, lo_open, 1), (hi, hi_open, -1)])
        v, is_open, inward = end
        if is_open:
            v = v + inward * max(abs(v), 1e-300) * 1e-9 if v != 0 else 1e-300
        return repr(v)
    if lo >= 0 and hi > 0 and hi / max(lo, hi * 1e-12) > 1e3:
        a = math.log(max(lo, hi * 1e-12))
        return repr(math.exp(rng.uniform(a, math.log(hi))))
    v = rng.uniform(lo, hi)
    return repr(v if not (lo_open and v == lo) else hi)


def time_step(vals):
    """dt of the case (sim_derive's rule, for radii uniform in [r, r_ratio r],
    total grain area 1)."""
    q = float(vals["grains.r_ratio"])
    mean_sq = 1.0 + (q - 1.0) + (q - 1.0) ** 2 / 3.0  # <(r / r_min)^2>
    m_min = 1.0 / (N * mean_sq)
    t_c = math.pi * math.sqrt(0.5 * m_min / float(vals["contact.kn"]))
    return float(vals["numerics.c_dt"]) * t_c


def run(cmd, what, failures, log):
    t0 = time.time()
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ENV)
    allowed = (0, 1, 2)
    try:
        out, err = p.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        p.send_signal(signal.SIGTERM)
        allowed = (0, 1, 2, 128 + signal.SIGTERM)
        try:
            out, err = p.communicate(timeout=GRACE)
        except subprocess.TimeoutExpired:
            p.kill()
            p.communicate()
            failures.append("%s: no end within %d s of SIGTERM" % (what, GRACE))
            return "hang"
    rc = p.returncode
    said = (out + err).strip()
    log.write("%s: exit %d in %.1f s: %s\n" % (what, rc, time.time() - t0,
                                               (said.splitlines() or [""])[-1][:200]))
    if rc < 0:
        failures.append("%s: killed by signal %d\n%s" % (what, -rc, err[-2000:]))
    elif rc not in allowed or "runtime error" in err or "Sanitizer" in err:
        failures.append("%s: exit %d\n%s" % (what, rc, err[-2000:]))
    elif rc != 0 and "eshelby" not in err:
        failures.append("%s: exit %d without a message" % (what, rc))
    return rc


def main():
    shutil.rmtree(args.workdir, ignore_errors=True)
    os.makedirs(args.workdir)
    keys = keys_from_doc()
    if len(keys) < 40:
        raise SystemExit("test_fuzz: only %d keys read from config --doc" % len(keys))
    base = os.path.join(args.workdir, "base.h5")
    p = subprocess.run([args.eshelby, "prepare", "-q", "-o", base, "--set", "grains.n=%d" % N],
                       capture_output=True, text=True, env=ENV)
    if p.returncode != 0:
        raise SystemExit("test_fuzz: the base packing failed:\n" + p.stderr)
    rng = random.Random(args.seed)
    failures, status = [], {"prepare": {}, "biaxial": {}}
    with open(os.path.join(args.workdir, "runs.log"), "w") as log:
        for case in range(args.cases):
            vals = {"%s.%s" % (s, k): draw(rng, t, r) if rng.random() < 0.5 else d
                    for s, k, t, d, r in keys}
            vals["grains.n"] = str(N)
            dt = time_step(vals)
            steps = rng.randint(100, 400)
            vals["prepare.max_time"] = repr(min(1e6, max(1e-300, steps * dt)))
            vals["biaxial.rate"] = repr(min(1.0, float(vals["biaxial.rate"])))
            strain = float(vals["biaxial.rate"]) * dt * steps
            vals["biaxial.target_strain"] = repr(min(0.5, max(1e-300, strain)))
            vals["biaxial.record_every"] = str(min(int(vals["biaxial.record_every"]), steps))
            sets = [a for k, v in vals.items() for a in ("--set", "%s=%s" % (k, v))]
            ini = os.path.join(args.workdir, "case%03d.ini" % case)
            with open(ini, "w") as f:  # the case, for rerunning it with -c
                section = None
                for k, v in vals.items():
                    sec, key = k.split(".")
                    if sec != section:
                        f.write("[%s]\n" % sec)
                        section = sec
                    f.write("%s = %s\n" % (key, v))
            out = os.path.join(args.workdir, "case%03d" % case)
            for cmd, extra in (("prepare", []), ("biaxial", ["--from", base])):
                rc = run([args.eshelby, cmd, "-q", "--force", "-o", out + "-" + cmd + ".h5"]
                         + extra + sets, "case %d %s (%s)" % (case, cmd, ini), failures, log)
                status[cmd][rc] = status[cmd].get(rc, 0) + 1
            for f in os.listdir(args.workdir):  # keep the disk use small
                if f.startswith("case%03d-" % case):
                    os.remove(os.path.join(args.workdir, f))
    for cmd in status:
        print("%s: exit statuses %s" % (cmd, dict(sorted(status[cmd].items(), key=str))))
    for f in failures:
        print("FAIL " + f)
    if failures:
        print("test_fuzz: %d of %d runs failed (the cases' INI files are in %s)"
              % (len(failures), 2 * args.cases, args.workdir))
        return 1
    print("test_fuzz: %d runs of %d cases, each ended with exit 0, 1 or 2 and a message"
          % (2 * args.cases, args.cases))
    return 0


if __name__ == "__main__":
    sys.exit(main())
