#!/usr/bin/python3
"""eshelby run, end to end: the quick experiment from nothing to its report.

  /usr/bin/python3 tests/test_campaign.py ESHELBY [WORKDIR] [--reuse]

1. `eshelby run quick` (4096 grains, frictions 0.2, 0.6 and 2), stopped by
   SIGTERM 20 s into its biaxial tests, exits 130 with their checkpoints; the
   same command again keeps the packing, resumes those tests and writes the
   report, with all seven figures embedded in report.html and linked from
   report.md. (A resumed run is bitwise the uninterrupted one: test_biaxial.)
2. Its numbers: at the beginning, each friction's b4 is negative, its mean band
   angle within 45 +- 20 degrees, and the three frictions' average within
   45 +- 12. At 4096 grains one packing's angles at the beginning scatter by
   about 7 degrees from seed to seed, about a mean of 51 (five seeds measured:
   53.5, 43.1, 46.8, 51.0 and 62.2; the paper's size gives 43.6), so these bounds
   are about 1.5 standard deviations beyond that; a rotated or mirrored
   response (0, 22.5 or 90 degrees) fails them. The peak
   stress grows with friction; the states are ordered beginning < maximum
   density < maximum stress in eps_yy; the report's tables hold the values of
   summary.json.
3. A rerun skips every stage and finishes in seconds.
4. A changed output is caught: an analysis summary edited by hand is redone,
   and so is the report after it, and nothing else.
5. A changed configuration redoes what depends on it: another
   late_rate_factor leaves prepare and biaxial done and the late inclusions
   to run.
6. Slurm: the submit script, run against a stand-in sbatch that executes each
   job (each array task in turn) and honours afterok, redoes the removed
   analyses and the report through `eshelby run --only`.
7. A bad experiment file is refused with file:line and exit status 2, before
   anything is written.
"""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from checklist import FAILS, check, run  # noqa: E402


FAKE_SBATCH = r"""#!/bin/bash
# A stand-in for sbatch: runs the job now (each array task in turn), refuses a
# dependency on a job that failed or does not exist, prints the job id.
set -u
state=%(state)s
dep= parsable=0 script=
for a in "$@"; do
  case "$a" in
    --parsable) parsable=1 ;;
    --dependency=afterok:*) dep=${a#--dependency=afterok:} ;;
    -*) ;;
    *) script=$a ;;
  esac
done
id=$(( $(ls "$state" | wc -l) + 100 ))
echo "$dep $script" >> "$state.calls"
if [ -n "$dep" ] && [ "$(cat "$state/$dep" 2>/dev/null)" != ok ]; then
  echo failed > "$state/$id"; echo "$id"; exit 0
fi
range=$(sed -n 's/^#SBATCH --array=\(.*\)/\1/p' "$script")
lo=${range%%-*} hi=${range##*-}
[ -z "$range" ] && lo=0 hi=0
result=ok
for ((k = lo; k <= hi; k++)); do
  SLURM_ARRAY_TASK_ID=$k SLURM_CPUS_PER_TASK=1 bash "$script" >> "$state.log" 2>&1 || result=failed
done
echo $result > "$state/$id"
echo "$id"
"""


def main():
    args = [a for a in sys.argv[1:] if a != "--reuse"]
    reuse = "--reuse" in sys.argv
    if not args:
        print(__doc__, file=sys.stderr)
        return 2
    esh = os.path.abspath(args[0])
    work = os.path.abspath(args[1] if len(args) > 1 else "test_campaign.work")
    out = os.path.join(work, "quick")
    if not reuse and os.path.exists(work):
        shutil.rmtree(work)
    os.makedirs(work, exist_ok=True)
    t0 = time.time()

    # 1. the whole study, stopped by SIGTERM during the biaxial tests and rerun
    first = os.path.join(work, "first.log")
    with open(first, "w") as f:
        p = subprocess.Popen([esh, "run", "quick", "--output", out], stdout=f, stderr=subprocess.STDOUT)
    stop_at = None
    while p.poll() is None:
        time.sleep(0.5)
        if stop_at is None and "start biaxial/" in open(first).read():
            stop_at = time.time() + 20
        if stop_at and time.time() > stop_at:
            p.send_signal(signal.SIGTERM)
            break
    rc = p.wait()
    log = open(first).read()
    print(log)
    ckpts = [m for m in ("mu0.2", "mu0.6", "mu2") if os.path.exists(os.path.join(out, m, "biaxial.ckpt"))]
    check(rc == 130 and "interrupted" in log and len(ckpts) >= 2,
          "SIGTERM 20 s into the biaxial tests: exit %d, checkpoints of %s" % (rc, ckpts))
    check(re.search(r"estimated \d", log) is not None, "an estimated time is printed before the run")
    rc, log, took = run([esh, "run", "quick", "--output", out])
    print(log)
    check(rc == 0, "the rerun finishes the study (%.0f s)" % took)
    check(log.count("(resumed from its checkpoint)") == len(ckpts) and "start prepare" not in log,
          "the rerun keeps the packing and resumes the %d biaxial tests" % len(ckpts))
    with open(os.path.join(out, "summary.json")) as f:
        summ = json.load(f)
    html = open(os.path.join(out, "report.html")).read()
    md = open(os.path.join(out, "report.md")).read()
    figs = summ["figures"]
    check(len(figs) == 7 and all(os.path.getsize(os.path.join(out, p)) > 10000 for p in figs),
          "seven figures, each a PNG over 10 kB: %s" % ", ".join(os.path.basename(p) for p in figs))
    check(html.count("data:image/png;base64,") == 7, "report.html embeds the seven figures")
    check(all("](%s)" % p in md for p in figs), "report.md links every figure")

    # 2. the numbers
    fr = {x["mu"]: x for x in summ["frictions"]}
    check(sorted(fr) == [0.2, 0.6, 2.0], "three frictions: %s" % sorted(fr))
    for mu, x in sorted(fr.items()):
        st = {s["state"]: s for s in x["states"]}
        b = st["beginning"]
        check(b["b4"] < 0, "mu %g, beginning: b4 = %.3f < 0" % (mu, b["b4"]))
        check(abs(b["band_angle_mean_deg"] - 45) <= 20,
              "mu %g, beginning: mean band angle %.1f +- %.1f within 45 +- 20 deg"
              % (mu, b["band_angle_mean_deg"], b["band_angle_sem_deg"]))
        e = [st[k]["eps_yy"] for k in ("beginning", "max_density", "max_stress")]
        check(e[0] < e[1] < e[2], "mu %g: eps_yy of the states %s increase" % (mu, ["%.2e" % v for v in e]))
        check("%.3f" % x["peak_sigma_yy"] in md and "%.3f" % x["peak_sigma_yy"] in html,
              "mu %g: the peak stress %.3f p0 is in both reports" % (mu, x["peak_sigma_yy"]))
        check(("%.1f" % b["band_angle_mean_deg"]) in md, "mu %g: the beginning's mean angle is in report.md" % mu)
    start = [{s["state"]: s for s in fr[m]["states"]}["beginning"]["band_angle_mean_deg"]
             for m in (0.2, 0.6, 2.0)]
    check(abs(np.mean(start) - 45) <= 12, "beginning: the three frictions' mean band angle %.1f "
          "within 45 +- 12 deg" % np.mean(start))
    peaks = [fr[m]["peak_sigma_yy"] for m in (0.2, 0.6, 2.0)]
    check(peaks[0] < peaks[1] < peaks[2], "peak stress grows with friction: %s p0"
          % ", ".join("%.3f" % p for p in peaks))

    # 3. a rerun does nothing
    rc, log, took = run([esh, "run", "quick", "--output", out])
    check(rc == 0 and "every stage is done" in log and took < 30,
          "a rerun skips every stage (%.1f s): %s" % (took, log.strip().splitlines()[-1]))

    # 4. a damaged output is redone, with what follows it
    js = os.path.join(out, "mu0.6", "inc-max_stress.json")
    with open(js, "a") as f:
        f.write(" ")
    rc, log, took = run([esh, "run", "quick", "--output", out])
    started = sorted(re.findall(r"start (\S+)", log))
    check(rc == 0 and started == ["analyze/mu0.6/max_stress", "report"],
          "an edited summary redoes its analysis and the report only: %s" % started)

    # 5. a changed configuration
    exp = os.path.join(work, "quick-slower.ini")
    quick = open(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "data",
                              "experiments", "quick.ini")).read()
    with open(exp, "w") as f:
        f.write(quick.replace("late_rate_factor = 100", "late_rate_factor = 50"))
    rc, log, took = run([esh, "run", exp, "--output", out, "--list"])
    todo = sorted(l.split()[0] for l in log.splitlines() if l.endswith("to run"))
    late = [l for l in todo if l.startswith("inclusion/") and not l.endswith("/beginning")]
    check(rc == 0 and "prepare" not in todo and
          not any(t.startswith("biaxial/") for t in todo) and len(late) == 3 * 4 and
          not any(t.endswith("/beginning") for t in todo),
          "late_rate_factor 50: prepare, biaxial and the beginning stay done; %d stages to run, "
          "%d of them late inclusions" % (len(todo), len(late)))

    # 6. Slurm, with a stand-in sbatch
    for mu in ("mu0.2", "mu2"):
        os.remove(os.path.join(out, mu, "inc-s1.json"))
    os.remove(os.path.join(out, "report.html"))
    slurm = os.path.join(work, "slurm")
    rc, log, _ = run([esh, "run", "quick", "--output", out, "--slurm", slurm])
    check(rc == 0 and os.path.exists(os.path.join(slurm, "submit.sh")), "--slurm writes submit.sh")
    fake = os.path.join(work, "bin")
    os.makedirs(fake, exist_ok=True)
    state = os.path.join(work, "sbatch-state")
    shutil.rmtree(state, ignore_errors=True)
    os.makedirs(state)
    with open(os.path.join(fake, "sbatch"), "w") as f:
        f.write(FAKE_SBATCH % {"state": state})
    os.chmod(os.path.join(fake, "sbatch"), 0o755)
    env = dict(os.environ, PATH=fake + os.pathsep + os.environ["PATH"])
    rc, log, took = run(["bash", os.path.join(slurm, "submit.sh")], env=env)
    calls = open(state + ".calls").read().split("\n")
    results = [open(os.path.join(state, j)).read().strip() for j in sorted(os.listdir(state))]
    check(rc == 0 and len(results) == 5 and all(r == "ok" for r in results),
          "five Slurm jobs (prepare, biaxial, inclusion, analyze, report), all ok: %s" % results)
    check(all(c.split()[0].isdigit() for c in calls[1:5]), "each job after the first depends on the one before")
    check(os.path.exists(os.path.join(out, "report.html")) and
          all(os.path.exists(os.path.join(out, mu, "inc-s1.json")) for mu in ("mu0.2", "mu2")),
          "the Slurm chain redid the removed analyses and the report (%.0f s)" % took)
    rc, log, took = run([esh, "run", "quick", "--output", out])
    check("every stage is done" in log, "after the Slurm chain every stage is done")

    # 7. a bad experiment file
    bad = os.path.join(work, "bad.ini")
    with open(bad, "w") as f:
        f.write("[experiment]\nfrictions = 0.2, -1\nseries = many\n[grains]\nn = 1\n")
    rc, log, _ = run([esh, "run", bad, "--output", os.path.join(work, "bad")])
    check(rc == 2 and "bad.ini:2:" in log and "bad.ini:3:" in log and
          not os.path.exists(os.path.join(work, "bad")),
          "a bad [experiment] is refused with file:line, exit 2, nothing written")
    with open(bad, "w") as f:
        f.write("[experiment]\nseries = 1\n[grains]\nn = 1\n")
    rc, log, _ = run([esh, "run", bad, "--output", os.path.join(work, "bad")])
    check(rc == 2 and "bad.ini:4:" in log and not os.path.exists(os.path.join(work, "bad")),
          "a bad [grains] key is refused by eshelby's own check, with file:line")

    print("test_campaign: %d failures, %.0f s" % (len(FAILS), time.time() - t0))
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
