#!/usr/bin/python3
"""eshelby run: a whole study from one experiment file.

Started by `eshelby run [EXPERIMENT] [options]`, which passes its own path
(--eshelby) and the data folder (--data). EXPERIMENT is an INI file, or the
name of a shipped one in data/experiments/ (quick, the default, or paper).

Stages, each one command of eshelby or of this script:
  prepare                    the packing (friction off), shared by all frictions
  biaxial/mu<M>              the biaxial test at friction M
  states/mu<M>               the three states, found from the test's time series
                             (beginning: eps_yy = beginning_strain; maximum density:
                             the maximum of eps_v, positive in compaction; maximum
                             stress: where sigma_yy first comes within 1% of its
                             peak) and the series of strains for the band-angle curve
  inclusion/mu<M>/<label>    twin runs at one state or strain of the series
  analyze/mu<M>/<label>      band angles, harmonics, collapse (JSON)
  report                     every figure, report.html, report.md, summary.json

A stage is skipped when its stamp (OUT/.stamps/) says it finished with the same
command, the same configuration and the same inputs, and its outputs are the
files it wrote (sizes and SHA-256). Everything else runs again; an interrupted
biaxial test continues from its checkpoint. Stages that do not depend on each
other run side by side, splitting the cores between them (results do not depend
on the thread count).
"""
import argparse
import hashlib
import json
import os
import shlex
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))

# ---- the experiment file ----------------------------------------------------

# key: (type, default, low, high, text); low/high bound numbers, list items and ints.
EXPERIMENT_KEYS = {
    "name": (str, None, None, None, "the study's name (default: the file's name)"),
    "output": (str, None, None, None, "output folder (default: results/<name>)"),
    "frictions": ("floats", [0.2, 0.6, 2.0], 0.0, 100.0, "friction coefficients mu, one test each"),
    "beginning_strain": (float, 1e-5, 0.0, 0.5, "eps_yy of the first state"),
    "series": (int, 4, 0, 100, "strains between the beginning and the maximum stress, evenly "
               "spaced, for the band-angle curve (besides the three states)"),
    "late_rate_factor": (float, 100.0, 1.0, 1e9, "inclusion.rate_factor after the beginning "
                         "(the paper slows the loading by 100)"),
    "late_quiet_time": (bool, True, None, None, "after the beginning, pick the nearest snapshot "
                        "without a kinetic-energy peak"),
    "cores": (int, 0, 0, 4096, "cores to use; 0: all of this machine's"),
}


class ExperimentError(Exception):
    pass


def read_ini(path):
    """Sections of an INI file: {section: {key: (value, line)}}, with line numbers
    for error messages (inih's syntax: ; and # comments, key = value)."""
    sections, sec = {}, None
    with open(path) as f:
        for no, raw in enumerate(f, 1):
            line = raw.strip()
            if not line or line[0] in ";#":
                continue
            if line.startswith("["):
                if not line.endswith("]"):
                    raise ExperimentError("%s:%d: a section header ends with ]" % (path, no))
                sec = line[1:-1].strip()
                sections.setdefault(sec, {})
                continue
            if "=" not in line or sec is None:
                raise ExperimentError("%s:%d: expected 'key = value' inside a [section]" % (path, no))
            key, val = line.split("=", 1)
            for c in (" ;", " #"):
                if c in val:
                    val = val[:val.index(c)]
            sections[sec][key.strip()] = (val.strip(), no)
    return sections


def parse_value(kind, text):
    if kind is str:
        return text
    if kind is bool:
        t = text.lower()
        if t in ("1", "yes", "true", "on"):
            return True
        if t in ("0", "no", "false", "off"):
            return False
        raise ValueError("not a boolean (yes/no)")
    if kind == "floats":
        items = [float(v) for v in text.replace(",", " ").split()]
        if not items:
            raise ValueError("an empty list")
        return items
    return kind(text)


def load_experiment(path):
    """The [experiment] section, checked, with defaults filled in. Every problem
    is reported at once, with file:line and the valid range."""
    sections = read_ini(path)
    given = sections.get("experiment", {})
    exp, problems = {}, []
    for key, (val, no) in given.items():
        if key not in EXPERIMENT_KEYS:
            problems.append("%s:%d: unknown key in [experiment]: %s (keys: %s)"
                            % (path, no, key, ", ".join(EXPERIMENT_KEYS)))
            continue
        kind, _, lo, hi, _ = EXPERIMENT_KEYS[key]
        try:
            v = parse_value(kind, val)
        except ValueError as e:
            problems.append("%s:%d: [experiment] %s = %s: %s" % (path, no, key, val, e))
            continue
        for x in (v if isinstance(v, list) else [v]):
            if lo is not None and not isinstance(x, (str, bool)) and not (lo <= x <= hi) or \
                    key == "frictions" and x <= 0:
                problems.append("%s:%d: [experiment] %s = %s: out of range %s"
                                % (path, no, key, val, "(0, %g]" % hi if key == "frictions"
                                   else "[%g, %g]" % (lo, hi)))
                break
        exp[key] = v
    if problems:
        raise ExperimentError("\n".join(problems))
    for key, (kind, default, *_rest) in EXPERIMENT_KEYS.items():
        exp.setdefault(key, default)
    if len(set(exp["frictions"])) != len(exp["frictions"]):
        raise ExperimentError("%s: [experiment] frictions: each friction once" % path)
    if not exp["name"]:
        exp["name"] = os.path.splitext(os.path.basename(path))[0]
    if not exp["output"]:
        exp["output"] = os.path.join("results", exp["name"])
    return exp


def resolve_experiment(arg, data):
    if arg is None:
        arg = "quick"
    if os.path.exists(arg):
        return arg
    shipped = os.path.join(data, "experiments", arg + ".ini")
    if os.path.exists(shipped):
        return shipped
    names = sorted(f[:-4] for f in os.listdir(os.path.join(data, "experiments")) if f.endswith(".ini"))
    raise ExperimentError("%s: no such file, and not a shipped experiment (%s)" % (arg, ", ".join(names)))


# ---- stamps -------------------------------------------------------------------

class Hasher:
    """SHA-256 of files, remembered by (path, size, mtime) across runs."""

    def __init__(self, path):
        self.path = path
        try:
            with open(path) as f:
                self.known = json.load(f)
        except (OSError, ValueError):
            self.known = {}

    def __call__(self, path):
        st = os.stat(path)
        tag = "%s|%d|%d" % (os.path.abspath(path), st.st_size, st.st_mtime_ns)
        if tag not in self.known:
            h = hashlib.sha256()
            with open(path, "rb") as f:
                for block in iter(lambda: f.read(1 << 22), b""):
                    h.update(block)
            self.known[tag] = h.hexdigest()
        return self.known[tag]

    def save(self):
        tmp = self.path + ".tmp"
        with open(tmp, "w") as f:
            json.dump(self.known, f)
        os.replace(tmp, self.path)


def fmt_time(s):
    s = int(round(s))
    if s < 60:
        return "%d s" % s
    if s < 3600:
        return "%dm%02ds" % (s // 60, s % 60)
    return "%dh%02dm" % (s // 3600, s % 3600 // 60)


# ---- the study --------------------------------------------------------------

# The configuration sections each kind of stage reads: a change elsewhere
# leaves it done (analyze, states and report read only their input files).
PHYSICS = ("grains", "contact", "walls", "numerics")
CONFIG_USED = {"prepare": PHYSICS + ("prepare",), "biaxial": PHYSICS + ("biaxial",),
               "inclusion": PHYSICS + ("biaxial", "inclusion")}


def mu_tag(mu):
    return "mu%g" % mu


class Stage:
    def __init__(self, sid, deps, outputs, kind, cost=0.0):
        self.id, self.deps, self.outputs, self.kind = sid, deps, outputs, kind
        self.cost = cost  # estimated particle-steps (0: negligible)
        self.mu = self.label = None


class Study:
    def __init__(self, args):
        self.eshelby = args.eshelby
        self.exp_path = resolve_experiment(args.experiment, args.data)
        self.exp = load_experiment(self.exp_path)
        if args.output:
            self.exp["output"] = args.output
        self.out = self.exp["output"]
        self.cores = args.cores or self.exp["cores"] or os.cpu_count() or 1
        self.base_config = self.check_config()
        self.n = int(self.config_value("grains", "n"))
        self.labels = ["beginning", "max_density", "max_stress"] + \
            ["s%d" % (k + 1) for k in range(self.exp["series"])]
        self.stages = self.build()

    # the configuration: the experiment file minus [experiment], checked by eshelby
    def check_config(self):
        p = subprocess.run([self.eshelby, "config", "-c", self.exp_path],
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        if p.returncode:
            raise ExperimentError(p.stderr.rstrip())
        return p.stdout

    def config_value(self, section, key):
        sec = None
        for line in self.base_config.splitlines():
            line = line.strip()
            if line.startswith("["):
                sec = line[1:-1]
            elif sec == section and line.split("=")[0].strip() == key:
                return line.split("=", 1)[1].split(";")[0].strip()
        raise KeyError("%s.%s" % (section, key))

    def path(self, *parts):
        return os.path.join(self.out, *parts)

    def build(self):
        st = [Stage("prepare", [], [self.path("packing.h5")], "prepare")]
        for mu in self.exp["frictions"]:
            t = mu_tag(mu)
            b = Stage("biaxial/" + t, ["prepare"], [self.path(t, "biaxial.h5")], "biaxial")
            s = Stage("states/" + t, [b.id], [self.path(t, "states.json")], "states")
            st += [b, s]
            for lab in self.labels:
                i = Stage("inclusion/%s/%s" % (t, lab), [s.id], [self.path(t, "inc-%s.h5" % lab)],
                          "inclusion")
                a = Stage("analyze/%s/%s" % (t, lab), [i.id], [self.path(t, "inc-%s.json" % lab)],
                          "analyze")
                st += [i, a]
            for x in st:
                if x.mu is None and x.id != "prepare":
                    x.mu = mu
        for x in st:
            if x.kind in ("inclusion", "analyze"):
                x.label = x.id.rsplit("/", 1)[1]
        deps = [x.id for x in st if x.kind == "analyze"] + [x.id for x in st if x.kind == "states"]
        st.append(Stage("report", deps, [self.path("report.html"), self.path("report.md"),
                                        self.path("summary.json")], "report"))
        return {x.id: x for x in st}

    # the command of a stage, once its inputs exist
    def command(self, x, resume=False):
        e, cfg = self.eshelby, ["-c", self.path("config.ini")]
        if x.kind == "prepare":
            return [e, "prepare"] + cfg + ["-o", x.outputs[0], "--force"]
        if x.kind == "biaxial":
            mu = ["--set", "contact.mu=%g" % x.mu]
            if resume:
                return [e, "biaxial"] + cfg + mu + ["-o", x.outputs[0], "--resume"]
            return [e, "biaxial"] + cfg + mu + ["--from", self.path("packing.h5"),
                                               "-o", x.outputs[0], "--force"]
        if x.kind == "states":
            return [sys.executable, os.path.abspath(__file__), "--states",
                    self.path(mu_tag(x.mu), "biaxial.h5"), str(self.exp["beginning_strain"]),
                    str(self.exp["series"]), x.outputs[0]]
        if x.kind == "inclusion":
            with open(self.path(mu_tag(x.mu), "states.json")) as f:
                states = json.load(f)
            pick = states["picks"][x.label]
            cmd = [e, "inclusion"] + cfg + ["--set", "contact.mu=%g" % x.mu,
                                            "--from", self.path(mu_tag(x.mu), "biaxial.h5"),
                                            "--strain", repr(pick["strain"])]
            if x.label != "beginning":
                cmd += ["--set", "inclusion.rate_factor=%g" % self.exp["late_rate_factor"]]
                if self.exp["late_quiet_time"]:
                    cmd.append("--quiet-time")
            return cmd + ["-o", x.outputs[0], "--force", "-q"]
        if x.kind == "analyze":
            return [e, "analyze", self.path(mu_tag(x.mu), "inc-%s.h5" % x.label),
                    "-o", x.outputs[0], "--force", "--quiet"]
        if x.kind == "report":
            return [sys.executable, os.path.join(HERE, "report.py"), self.out]
        raise ValueError(x.kind)

    def inputs(self, x):
        files = []
        for d in x.deps:
            files += self.stages[d].outputs
        if x.kind == "inclusion":
            files = [self.path(mu_tag(x.mu), "biaxial.h5")] + files
        if x.kind == "report":
            files = [self.path("study.json")] + files + [
                y.outputs[0] for y in self.stages.values() if y.kind in ("biaxial", "inclusion")]
        return files

    def study_json(self):
        return json.dumps({"name": self.exp["name"], "n": self.n, "frictions": self.exp["frictions"],
                           "labels": self.labels, "beginning_strain": self.exp["beginning_strain"]},
                          indent=1) + "\n"

    def key(self, x, hasher):
        """What a stage's result depends on: its command (threads and --force
        aside), the configuration and the contents of its inputs."""
        cmd = self.command(x)
        cmd = [a for a in cmd if a not in ("--force", "-q", "--quiet")]
        cmd = [a.replace(self.out, "OUT", 1) if a.startswith(self.out) else a for a in cmd]
        cmd[0] = os.path.basename(cmd[0])
        if x.kind in ("states", "report"):
            cmd[1] = os.path.basename(cmd[1])
            cmd.append(hasher(cmd[1] if os.path.isabs(cmd[1]) else os.path.join(HERE, cmd[1])))
        ins = {os.path.relpath(p, self.out): hasher(p) for p in self.inputs(x)}
        cfg = self.config_sections(CONFIG_USED.get(x.kind, ()))
        h = hashlib.sha256(json.dumps([cmd, cfg, ins], sort_keys=True).encode())
        return h.hexdigest()

    def config_sections(self, names):
        """The lines of the effective configuration in these sections."""
        keep, sec = [], None
        for line in self.base_config.splitlines():
            if line.startswith("["):
                sec = line.strip()[1:-1]
            elif sec in names and line.strip():
                keep.append("%s.%s" % (sec, line.split(";")[0].strip()))
        return keep

    def stamp_path(self, x):
        return self.path(".stamps", x.id.replace("/", "_") + ".json")

    def valid(self, x, hasher):
        try:
            with open(self.stamp_path(x)) as f:
                stamp = json.load(f)
            if stamp["key"] != self.key(x, hasher):
                return False
            return all(stamp["outputs"].get(os.path.relpath(p, self.out)) == hasher(p)
                       for p in x.outputs)
        except (OSError, ValueError, KeyError):
            return False

    def write_stamp(self, x, hasher, seconds, threads):
        stamp = {"stage": x.id, "key": self.key(x, hasher), "seconds": seconds, "threads": threads,
                 "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
                 "outputs": {os.path.relpath(p, self.out): hasher(p) for p in x.outputs}}
        tmp = self.stamp_path(x) + ".tmp"
        with open(tmp, "w") as f:
            json.dump(stamp, f, indent=1)
        os.replace(tmp, self.stamp_path(x))

    # ---- cost estimates (particle-steps) ----
    def estimate(self, dt):
        n = self.n
        rate = float(self.config_value("biaxial", "rate"))
        target = float(self.config_value("biaxial", "target_strain"))
        hold = float(self.config_value("inclusion", "t_ramp")) + \
            float(self.config_value("inclusion", "t_hold"))
        # Preparation steps measured at N = 2048, 4096 and 65536 (PERFORMANCE.md):
        # about 1.6e5 (N / 2048)^0.39. The wall takes about a fifth of the
        # top wall's travel, so reaching eps_yy needs 1.2 eps_yy / rate of time.
        costs = {"prepare": 1.6e5 * (n / 2048) ** 0.39 * n,
                 "biaxial": 1.2 * target / rate / dt * n,
                 "inclusion": 2 * hold / dt * n}
        for x in self.stages.values():
            x.cost = costs.get(x.kind, 0.0)


# ---- running ------------------------------------------------------------------

def probe(study):
    """One thread's speed and the time step, from a short bench run."""
    n = min(study.n, 16384)
    p = subprocess.run([study.eshelby, "bench", "--n", str(n), "--steps", "300"],
                       stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
    if p.returncode:
        return None, None
    r = json.loads(p.stdout.strip().splitlines()[-1])
    # the time step scales as the smallest grain's radius, as 1/sqrt(N) at fixed L0
    c_dt = float(study.config_value("numerics", "c_dt"))
    dt = r["dt"] * (r["n"] / study.n) ** 0.5 * c_dt / 0.02
    return r["particle_steps_per_s"], dt


def plan_wall_time(study, todo, speed, cores):
    """Wall time of the to-do stages when run by the scheduler below, with
    speed particle-steps/s per thread and 90% efficiency per extra thread."""
    done, running, t, left = set(x.id for x in study.stages.values() if x.id not in todo), {}, 0.0, \
        [study.stages[s] for s in todo]
    while left or running:
        ready = sorted((x for x in left if all(d in done for d in x.deps)), key=lambda x: -x.cost)
        free = cores - sum(th for _, th in running.values())
        for i, x in enumerate(ready):
            if free <= 0:
                break
            th = 1 if not x.cost else max(1, free // (len(ready) - i))
            eff = th * (1 - 0.1 * (th - 1) / th)
            running[x.id] = (t + (x.cost / (speed * eff) if x.cost else 2.0), th)
            free -= th
            left.remove(x)
        if not running:
            break
        sid = min(running, key=lambda k: running[k][0])
        t = running.pop(sid)[0]
        done.add(sid)
    return t


def last_line(path):
    """The last progress line a stage wrote to its log."""
    try:
        with open(path, "rb") as f:
            f.seek(max(0, os.path.getsize(path) - 4096))
            lines = [l.strip() for l in f.read().decode(errors="replace").splitlines() if l.strip()]
        return lines[-1] if lines else "(no output yet)"
    except OSError:
        return "(no log)"


class Runner:
    def __init__(self, study, quiet, news_every=60.0):
        self.s, self.quiet, self.news_every = study, quiet, news_every
        os.makedirs(study.path(".stamps"), exist_ok=True)
        os.makedirs(study.path("logs"), exist_ok=True)
        self.hasher = Hasher(study.path(".stamps", "hashes.json"))
        self.procs = {}

    def say(self, msg):
        if not self.quiet:
            print("%s  %s" % (time.strftime("%H:%M:%S"), msg), flush=True)

    def setup(self):
        s = self.s
        for mu in s.exp["frictions"]:
            os.makedirs(s.path(mu_tag(mu)), exist_ok=True)
        cfg = s.path("config.ini")
        text = "; eshelby run: the configuration of every stage (from %s)\n%s" % (s.exp_path, s.base_config)
        for path, body in ((cfg, text), (s.path("study.json"), s.study_json())):
            if not os.path.exists(path) or open(path).read() != body:
                with open(path, "w") as f:
                    f.write(body)

    def run(self, only=None, estimate_only=False):
        s = self.s
        self.setup()
        wanted = set(only) if only else set(s.stages)
        for w in wanted:
            if w not in s.stages:
                raise ExperimentError("no stage %s (stages: eshelby run %s --list)" % (w, s.exp_path))
        # stages already done (checked in order, so a stale input redoes what follows)
        done, todo = set(), []
        for x in s.stages.values():
            if all(d in done for d in x.deps) and self.safe_valid(x):
                done.add(x.id)
            elif x.id in wanted:
                todo.append(x.id)
        if only:
            missing = [d for w in todo for d in s.stages[w].deps if d not in done and d not in wanted]
            if missing:
                raise ExperimentError("stage %s needs %s first" % (todo[0], ", ".join(sorted(set(missing)))))
        if not todo:
            self.say("%s: every stage is done (%d); the report is %s"
                     % (s.exp["name"], len(s.stages), s.path("report.html")))
            return 0
        speed, dt = probe(s)
        self.speed = speed
        if speed:
            s.estimate(dt)
            est = plan_wall_time(s, todo, speed, s.cores)
            self.say("%s: %d of %d stages to run on %d cores, N = %d; probe %.1f M particle-steps/s "
                     "on one thread, dt %.3g T0: estimated %s"
                     % (s.exp["name"], len(todo), len(s.stages), s.cores, s.n, speed * 1e-6, dt,
                        fmt_time(est)))
        else:
            est = None
            s.estimate(1.2e-5 * (4096.0 / s.n) ** 0.5)  # a guess, for the schedule only
            self.say("%s: %d of %d stages to run (the speed probe failed: no estimate)"
                     % (s.exp["name"], len(todo), len(s.stages)))
        if estimate_only:
            return 0
        return self.schedule(todo, done, est)

    def safe_valid(self, x):
        try:
            return self.s.valid(x, self.hasher)
        except (OSError, ValueError, KeyError):
            return False

    def schedule(self, todo, done, est):
        s, t0 = self.s, time.time()

        def on_term(signum, frame):
            raise KeyboardInterrupt  # a batch system's SIGTERM: stop as for Ctrl-C
        signal.signal(signal.SIGTERM, on_term)
        signal.signal(signal.SIGINT, on_term)  # even where the shell started us ignoring it
        left = [s.stages[i] for i in todo]
        failed, last_news = [], time.time()
        try:
            while left or self.procs:
                # the longest first: the biaxial tests are the critical path
                ready = sorted((x for x in left if all(d in done for d in x.deps)),
                               key=lambda x: -x.cost)
                free = s.cores - sum(p[2] for p in self.procs.values())
                for i, x in enumerate(ready):
                    if free <= 0:
                        break
                    th = 1 if not x.cost else max(1, free // (len(ready) - i))
                    self.launch(x, th)
                    free -= th
                    left.remove(x)
                if not self.procs:
                    break
                time.sleep(0.2)
                if time.time() - last_news >= self.news_every:
                    last_news = time.time()
                    for sid, (_, started, _, log) in self.procs.items():
                        self.say("  %-30s %s: %s" % (sid, fmt_time(time.time() - started),
                                                     last_line(log.name)))
                for sid in list(self.procs):
                    p, started, th, log = self.procs[sid]
                    if p.poll() is None:
                        continue
                    del self.procs[sid]
                    log.close()
                    x = s.stages[sid]
                    took = time.time() - started
                    if p.returncode == 0 and all(os.path.exists(o) for o in x.outputs):
                        s.write_stamp(x, self.hasher, took, th)
                        self.hasher.save()
                        done.add(sid)
                        el = time.time() - t0
                        eta = ""
                        if self.speed:
                            rest = [i for i in todo if i not in done]
                            eta = ", ETA %s" % fmt_time(plan_wall_time(s, rest, self.speed, s.cores))
                        self.say("done %-30s %8s on %d thread%s   [%d/%d, elapsed %s%s]"
                                 % (sid, fmt_time(took), th, "" if th == 1 else "s",
                                    len(done), len(s.stages), fmt_time(el), eta))
                    else:
                        failed.append(sid)
                        self.say("FAILED %s (exit status %d); its log: %s"
                                 % (sid, p.returncode, log.name))
                        tail = open(log.name).read().splitlines()[-8:]
                        for line in tail:
                            self.say("    " + line)
                        # what depends on it cannot run; the rest goes on
                        blocked = {sid}
                        for y in list(left):
                            if any(d in blocked for d in y.deps):
                                blocked.add(y.id)
                                left.remove(y)
        except KeyboardInterrupt:
            self.stop_all()
            self.say("interrupted: the running stages stopped (a biaxial test at its "
                     "checkpoint); rerun the same command to continue")
            return 130
        el = time.time() - t0
        if failed:
            self.say("%d stage%s failed: %s (%s)" % (len(failed), "" if len(failed) == 1 else "s",
                                                     ", ".join(failed), fmt_time(el)))
            return 1
        self.say("finished in %s%s; the report: %s"
                 % (fmt_time(el), " (estimated %s)" % fmt_time(est) if est else "",
                    s.path("report.html")))
        return 0

    def launch(self, x, th):
        s = self.s
        resume = x.kind == "biaxial" and self.resumable(x)
        cmd = s.command(x, resume)
        log = open(s.path("logs", x.id.replace("/", "_") + ".log"), "w")
        log.write("$ OMP_NUM_THREADS=%d %s\n" % (th, " ".join(shlex.quote(a) for a in cmd)))
        log.flush()
        env = dict(os.environ, OMP_NUM_THREADS=str(th))
        if x.kind == "biaxial":
            with open(s.stamp_path(x) + ".started", "w") as f:
                json.dump({"key": s.key(x, self.hasher)}, f)
        p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                             start_new_session=True)
        self.procs[x.id] = (p, time.time(), th, log)
        self.say("start %-29s on %d thread%s%s" % (x.id, th, "" if th == 1 else "s",
                                                  " (resumed from its checkpoint)" if resume else ""))

    def resumable(self, x):
        ckpt = os.path.splitext(x.outputs[0])[0] + ".ckpt"
        try:
            with open(self.s.stamp_path(x) + ".started") as f:
                started = json.load(f)
            return os.path.exists(ckpt) and os.path.exists(x.outputs[0]) and \
                started["key"] == self.s.key(x, self.hasher)
        except (OSError, ValueError, KeyError):
            return False

    def stop_all(self):
        for p, *_ in self.procs.values():
            try:
                os.killpg(p.pid, signal.SIGTERM)
            except OSError:
                pass
        for p, *_ in self.procs.values():
            p.wait()


# ---- states from a biaxial time series -------------------------------------

def find_states(run, beginning, series, out):
    """The three states and the series, as strains, from the time series; each
    also given as the snapshot the inclusion will start from (nearest in eps_yy)."""
    import h5py
    import numpy as np
    with h5py.File(run, "r") as f:
        obs = f["observables"]
        eyy = obs["eps_yy/value"][:]
        ev = obs["eps_v/value"][:]
        syy = obs["sigma_yy/value"][:]
        slide = obs["sliding_fraction/value"][:]
        z = obs["coordination/value"][:]
        steps = obs["eps_yy/step"][:]
        snap_steps = f["particles/grains/position/step"][:]
    # eps_v is positive in compaction (SPEC 5): the densest state is its maximum.
    # sigma_yy is smoothed over 11 rows; the state of maximum stress is the
    # first row within 1% of the smoothed peak, so that a plateau (small
    # friction) gives its start, not the largest of its fluctuations.
    w = min(11, len(syy))
    smooth = np.convolve(syy, np.ones(w) / w, mode="same")
    i_dense = int(np.argmax(ev))
    i_top = int(np.argmax(smooth))
    i_peak = int(np.argmax(smooth >= smooth[i_top] - 0.01 * abs(smooth[i_top])))
    if i_top >= 0.9 * (len(syy) - 1):
        print("%s: sigma_yy still rises near the end of the run (eps_yy %.4g): raise "
              "biaxial.target_strain to see its peak" % (run, eyy[-1]), file=sys.stderr)
    picks = {"beginning": beginning, "max_density": float(eyy[i_dense]),
             "max_stress": float(eyy[i_peak])}
    top = picks["max_stress"]
    for k in range(series):
        picks["s%d" % (k + 1)] = beginning + (top - beginning) * (k + 1) / (series + 1)
    snap_eps = np.interp(snap_steps, steps, eyy)
    res = {"run": os.path.basename(run), "peak_sigma_yy": float(smooth[i_top]),
           "eps_yy_at_peak": float(eyy[i_top]), "max_eps_v": float(ev[i_dense]),
           "eps_yy_at_max_eps_v": float(eyy[i_dense]), "final_eps_yy": float(eyy[-1]), "picks": {}}
    for lab, eps in picks.items():
        j = int(np.argmin(np.abs(snap_eps - eps)))
        row = int(np.argmin(np.abs(steps - snap_steps[j])))
        res["picks"][lab] = {"strain": float(eps), "nearest_snapshot": j,
                             "snapshot_eps_yy": float(snap_eps[j]),
                             "sliding_fraction": float(slide[row]), "coordination": float(z[row]),
                             "sigma_yy": float(syy[row]), "eps_v": float(ev[row])}
    tmp = out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(res, f, indent=1)
    os.replace(tmp, out)
    return 0


# ---- Slurm ----------------------------------------------------------------------

def write_slurm(study, folder, cpus):
    """A submit script: one job for the preparation, a job array for the
    biaxial tests (one task per friction, each also finding its states), one for
    the inclusions (one task per friction and state), one for the analyses and
    one for the report, chained with afterok dependencies."""
    os.makedirs(folder, exist_ok=True)
    st = study.stages.values()
    groups = [("prepare", ["prepare"]),
              ("biaxial", ["biaxial/%s,states/%s" % (mu_tag(m), mu_tag(m)) for m in study.exp["frictions"]]),
              ("inclusion", [x.id for x in st if x.kind == "inclusion"]),
              ("analyze", [x.id for x in st if x.kind == "analyze"]),
              ("report", ["report"])]
    exp = os.path.abspath(study.exp_path)
    out = os.path.abspath(study.out)
    lines = ["#!/bin/bash",
             "# The campaign %s as Slurm jobs: sh %s/submit.sh (sbatch options: SBATCH_* variables," % (
                 study.exp["name"], folder),
             "# or edit the #SBATCH lines of the job scripts). Written by eshelby run --slurm.",
             "set -euo pipefail", 'cd "$(dirname "$0")"', "dep="]
    for name, tasks in groups:
        threads = 1 if name in ("analyze", "report") else cpus
        script = os.path.join(folder, "%s.sbatch" % name)
        with open(script, "w") as f:
            f.write("#!/bin/bash\n#SBATCH --job-name=%s-%s\n#SBATCH --cpus-per-task=%d\n"
                    "#SBATCH --output=%s/logs/slurm-%s-%%A_%%a.log\n" % (
                        study.exp["name"], name, threads, out, name))
            if len(tasks) > 1:
                f.write("#SBATCH --array=0-%d\n" % (len(tasks) - 1))
            f.write("set -euo pipefail\ntasks=(%s)\n" % " ".join(tasks))
            f.write("export OMP_NUM_THREADS=${SLURM_CPUS_PER_TASK:-%d}\n" % threads)
            f.write("exec %s run %s --output %s --cores \"$OMP_NUM_THREADS\" --only "
                    "\"${tasks[${SLURM_ARRAY_TASK_ID:-0}]}\"\n" % (
                        shlex.quote(study.eshelby), shlex.quote(exp), shlex.quote(out)))
        lines.append('id=$(sbatch --parsable ${dep:+--dependency=afterok:$dep} %s.sbatch)' % name)
        lines.append('id=${id%%;*}; echo "%s: job $id"; dep=$id' % name)
    os.makedirs(os.path.join(out, "logs"), exist_ok=True)
    sub = os.path.join(folder, "submit.sh")
    with open(sub, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.chmod(sub, 0o755)
    return sub


# ---- command line ---------------------------------------------------------------

def keys_doc():
    """The [experiment] keys as a Markdown table (docs/CAMPAIGNS.md holds it)."""
    rows = ["| key | type | default | range | meaning |", "|---|---|---|---|---|"]
    names = {str: "text", bool: "yes/no", int: "integer", float: "real", "floats": "list of reals"}
    for key, (kind, default, lo, hi, text) in EXPERIMENT_KEYS.items():
        if isinstance(default, list):
            d = ", ".join("%g" % v for v in default)
        elif isinstance(default, bool):
            d = "yes" if default else "no"
        else:
            d = "" if default is None else "%g" % default
        r = "" if lo is None else ("(0, %g]" % hi if key == "frictions" else "[%g, %g]" % (lo, hi))
        rows.append("| %s | %s | %s | %s | %s |" % (key, names[kind], d, r, text))
    return "\n".join(rows) + "\n"


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if argv and argv[0] == "--states":
        return find_states(argv[1], float(argv[2]), int(argv[3]), argv[4])
    if argv and argv[0] == "--keys":
        sys.stdout.write(keys_doc())
        return 0
    ap = argparse.ArgumentParser(
        prog="eshelby run", description=__doc__.split("\n\n")[0],
        epilog="Shipped experiments: data/experiments/quick.ini (the default) and paper.ini; "
               "the keys of [experiment] are listed in docs/CAMPAIGNS.md.")
    ap.add_argument("experiment", nargs="?", metavar="EXPERIMENT",
                    help="an experiment file, or quick (default) or paper")
    ap.add_argument("--eshelby", required=True, help=argparse.SUPPRESS)
    ap.add_argument("--data", required=True, help=argparse.SUPPRESS)
    ap.add_argument("--output", metavar="DIR", help="output folder (default: [experiment] output)")
    ap.add_argument("--cores", type=int, default=0, metavar="K", help="cores to use (default: all)")
    ap.add_argument("--only", metavar="STAGE[,STAGE]", help="run these stages only (their inputs must exist)")
    ap.add_argument("--list", action="store_true", help="list the stages and whether each is done")
    ap.add_argument("--estimate", action="store_true", help="print the estimated time and stop")
    ap.add_argument("--slurm", metavar="DIR", help="write Slurm job scripts and submit.sh to DIR, and stop")
    ap.add_argument("--slurm-cpus", type=int, default=16, metavar="K",
                    help="cores per Slurm task for the simulations (default 16)")
    ap.add_argument("--news", type=float, default=60.0, metavar="S",
                    help="seconds between the progress lines of the running stages (default 60)")
    ap.add_argument("-q", "--quiet", action="store_true")
    a = ap.parse_args(argv)
    try:
        study = Study(a)
        if a.slurm:
            print(write_slurm(study, a.slurm, a.slurm_cpus))
            return 0
        r = Runner(study, a.quiet, max(1.0, a.news))
        if a.list:
            r.setup()
            done = set()
            for x in study.stages.values():
                ok = all(d in done for d in x.deps) and r.safe_valid(x)
                if ok:
                    done.add(x.id)
                print("%-32s %s" % (x.id, "done" if ok else "to run"))
            return 0
        return r.run(a.only.split(",") if a.only else None, a.estimate)
    except ExperimentError as e:
        print("eshelby run: %s" % e, file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
