#!/usr/bin/python3
"""Which loading rate is as good as the slowest? Biaxial runs at several rates, compared.

  /usr/bin/python3 scripts/rates.py RUN.h5 [RUN2.h5 ...] [-o RATES.json] [--md RATES.md]
                                    [--figure PREFIX] [--factor F] [--noise RUN.h5 ...]
                                    [--at P1,P2,...] [--mechanical]
                                    [--static ESHELBY [--static-rule stuck|free]
                                     [--static-dir DIR]]

The runs (outputs of `eshelby biaxial`) are grouped by N and friction mu (and
mu_r) as their stored configurations say; within a group, by loading rate
(biaxial.rate, H0/T0) and packing seed (grains.seed). Each run's numbers are
read over the strain range that every run of its group reached, so that runs
stopped at different strains compare alike:
  the strain of maximum density (the maximum of eps_v), the peak of sigma_yy
  smoothed over 11 rows and the strain where it first comes within 1% of it
  (maximum stress), the largest sliding fraction up to that strain and the
  coordination there, as `eshelby run` and scripts/macro.py define them;
  the curves sigma_yy / p0, eps_v, the sliding fraction and the coordination
  against eps_yy.
The noise of a number is its standard deviation from packing to packing: the
pooled sample deviation over the seeds run at one rate, every rate with two
seeds or more pooled. With --noise (after the runs), it is instead that of
the runs given there with the group's mu and mu_r (packings of any N at any
rates, pooled by rate as above, read over the same range): for a size where
one packing is all that was run at each rate. The noise of a curve is the
same deviation at each strain, root-mean-squared over the strains. A faster
rate is compared with the slowest on the same packings (the seeds run at
both): it is within the noise when the mean difference of every number is at most F (default 2) times its
noise, and the root-mean-square difference of each curve at most F times the
curve's noise. A number whose slowest run's sigma_yy still rises in the last
tenth of the common range (its peak a lower bound) is not compared. The
fastest rate of a group is the fastest one that, with every rate between it and
the slowest, is within the noise. The rows of the runs need the same strain
spacing (biaxial.record_every proportional to 1 / rate) for the smoothing to
mean the same at every rate.

--at P1,P2,... names strains of the runs' snapshots (percent of eps_yy;
default 0.1,0.2,0.3,0.4,0.5) where --mechanical and --static add numbers. A
snapshot more than 5% of the strain away from it gives no value, and a
number is compared over the seeds that have it at both rates.

--mechanical adds, at each of those snapshots, the coordination and the
sliding fraction of the load-bearing network: rattlers removed, that is the
grains with fewer than two contacts whose normal force exceeds 1e-4 of the
median, found again until none is left (a grain held by gravity alone weighs
some 1e-5 of the median force), and only the contacts between the grains
left counted. The time series' coordination counts every contact.

--static ESHELBY adds the inclusion's static response to the numbers: at each
snapshot of --at of each run, `ESHELBY static` with the run's own stored
configuration and static.sliding = --static-rule (default stuck: the free
rule's stiffness matrix loses its positive definiteness once many contacts
slide), then `ESHELBY analyze`; its mean band angle and b_4 are compared like
the other numbers. A snapshot whose stiffness matrix does not factorise gives
no value. The summaries are kept in --static-dir (default rates-static/),
named by the run's file, and made once.

--figure PREFIX draws PREFIX-N<N>-mu<mu>.png per group: sigma_yy and eps_v of
the compared packings at every rate, and the other packings in grey.
"""
import argparse
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from eshelby_files import ini_values, open_h5, stored_config  # noqa: E402
from macro import config_value as value, write_tables  # noqa: E402

NUMBERS = ("max_density_percent", "max_stress_percent", "peak_sigma_yy",
           "max_sliding_before_peak", "coordination_at_peak")
CURVES = ("sigma_yy", "eps_v", "sliding_fraction", "coordination")
SERIES = ("eps_yy", "eps_v", "sigma_yy", "sliding_fraction", "coordination")
SMOOTH = 11


def load(path):
    """A run's configuration and time series."""
    with open_h5(path) as f:
        missing = [k for k in SERIES if "observables/%s/value" % k not in f]
        if missing:
            raise SystemExit("rates.py: %s: no observables/%s: not an output of eshelby biaxial"
                             % (path, missing[0]))
        series = {k: np.asarray(f["observables/%s/value" % k][()], dtype=float) for k in SERIES}
        n = int(f["grains/radius"].shape[0])
        mean_d = 2.0 * float(np.mean(f["grains/radius"][()]))
        config = stored_config(f)
        if config is None:
            raise SystemExit("rates.py: %s: no stored configuration (/parameters config): not an "
                             "output of eshelby biaxial" % path)
        values = ini_values(config, path)
    return {"file": path, "config": config, "n": n, "mu": value(values, "contact", "mu", float("nan")),
            "mu_r": value(values, "contact", "mu_r", 0.0),
            "rate": value(values, "biaxial", "rate", float("nan")),
            "seed": int(value(values, "grains", "seed", 1)),
            "inertial_number": value(values, "biaxial", "rate", float("nan")) * mean_d,
            "series": series}


RATTLER_FORCE = 1e-4


def snapshot_near(f, path, percent):
    """The index of the open run's snapshot nearest eps_yy = percent %, or None
    (said on stderr) when it is more than 5% of that strain away."""
    eps = percent / 100.0
    steps = f["particles/grains/position/step"][()]
    e = np.interp(steps, f["observables/eps_yy/step"][()], f["observables/eps_yy/value"][()])
    k = int(np.argmin(np.abs(e - eps)))
    if abs(e[k] - eps) <= 0.05 * eps:
        return k
    print("rates.py: %s: no snapshot within 5%% of eps_yy = %g%% (the nearest at %.4g%%)"
          % (path, percent, 100.0 * e[k]), file=sys.stderr)
    return None


def load_bearing(n, i, j, fn):
    """The mask of the contacts between grains that are no rattlers (see the
    module's docstring)."""
    strong = fn > RATTLER_FORCE * np.median(fn) if len(fn) else np.zeros(0, bool)
    keep = np.ones(n, bool)
    while True:
        e = strong & keep[i] & keep[j]
        drop = keep & (np.bincount(np.concatenate([i[e], j[e]]), minlength=n) < 2)
        if not drop.any():
            return e, keep
        keep &= ~drop


def mechanical_numbers(path, mu, percents):
    """The load-bearing network's coordination and sliding fraction at the
    snapshots of percents (None where there is none)."""
    out = {}
    with open_h5(path) as f:
        if "contacts/offset" not in f:
            raise SystemExit("rates.py: %s: no contacts in its snapshots: --mechanical needs them" % path)
        n = int(f["grains/radius"].shape[0])
        off = f["contacts/offset"][()]
        for pc in percents:
            k = snapshot_near(f, path, pc)
            out[mech_key("z", pc)] = out[mech_key("sliding", pc)] = None
            if k is None:
                continue
            a, b = int(off[k]), int(off[k + 1])
            i, j = f["contacts/i"][a:b].astype(np.int64), f["contacts/j"][a:b].astype(np.int64)
            fn, ft = f["contacts/fn"][a:b], f["contacts/ft"][a:b]
            on = fn > 0
            i, j, fn, ft = i[on], j[on], fn[on], ft[on]
            e, keep = load_bearing(n, i, j, fn)
            if not e.any():
                continue
            out[mech_key("z", pc)] = 2.0 * float(e.sum()) / float(keep.sum())
            out[mech_key("sliding", pc)] = float(np.mean(np.abs(ft[e]) >= mu * fn[e] * (1.0 - 1e-9)))
    return out


def mech_key(kind, percent):
    return "mech_%s_at_%g" % (kind, percent)


def static_key(kind, percent):
    return "static_%s_at_%g" % (kind, percent)


def static_numbers(run, config, eshelby, percents, rule, cache):
    """The mean band angle and b_4 of the static response at each strain of
    percents in the run's snapshots (None where there is none): see the
    module's docstring."""
    os.makedirs(cache, exist_ok=True)
    stem = os.path.join(cache, os.path.splitext(os.path.basename(run))[0])
    ini = stem + ".ini"
    with open(ini, "w") as f:
        f.write(config)
    with open_h5(run) as f:
        frames = {pc: snapshot_near(f, run, pc) for pc in percents}
    out = {}
    for pc in percents:
        out[static_key("angle", pc)] = out[static_key("b4", pc)] = None
        if frames[pc] is None:
            continue
        base = "%s-e%g-%s" % (stem, pc, rule)
        if not os.path.exists(base + ".json"):
            made = subprocess.run([eshelby, "static", "-c", ini, "--set", "static.sliding=" + rule,
                                   "--from", run, "--frame", str(frames[pc]), "-o", base + ".h5", "--force",
                                   "-q"], capture_output=True, text=True)
            if made.returncode == 1:  # a numerical failure: nothing written
                print("rates.py: %s at %g%%: %s" % (run, pc, made.stderr.strip()), file=sys.stderr)
                with open(base + ".json", "w") as f:
                    json.dump({"solved": False, "why": made.stderr.strip()}, f)
            elif made.returncode:
                raise SystemExit("rates.py: %s static --from %s failed: %s" % (eshelby, run, made.stderr.strip()))
            else:
                subprocess.run([eshelby, "analyze", base + ".h5", "-o", base + ".json", "--force", "--quiet"],
                               check=True)
                os.remove(base + ".h5")
        with open(base + ".json") as f:
            j = json.load(f)
        if j.get("solved", True):
            out[static_key("angle", pc)] = float(j["band_angle_mean_deg"])
            out[static_key("b4", pc)] = float(j["b4"])
    return out


def numbers(series, upto):
    """The run's numbers over eps_yy <= upto."""
    keep = series["eps_yy"] <= upto
    s = {k: v[keep] for k, v in series.items()}
    w = min(SMOOTH, len(s["eps_yy"]))
    smooth = np.convolve(s["sigma_yy"], np.ones(w) / w, mode="same")
    peak = float(smooth.max())
    i_ms = int(np.argmax(smooth >= peak - 0.01 * abs(peak)))
    return {"max_density_percent": 100.0 * float(s["eps_yy"][int(np.argmax(s["eps_v"]))]),
            "max_stress_percent": 100.0 * float(s["eps_yy"][i_ms]),
            "peak_sigma_yy": peak,
            "max_sliding_before_peak": float(s["sliding_fraction"][:i_ms + 1].max()),
            "coordination_at_peak": float(s["coordination"][i_ms]),
            "rising": bool(int(np.argmax(smooth)) >= 0.9 * (len(smooth) - 1))}


def on_grid(series, key, grid):
    return np.interp(grid, series["eps_yy"], series[key])


def pooled_sd(groups):
    """The pooled sample deviation of lists of values (each list one rate;
    None values left out)."""
    groups = [[v for v in g if v is not None] for g in groups]
    ss = sum(float(((np.asarray(g) - np.mean(g)) ** 2).sum()) for g in groups if len(g) > 1)
    dof = sum(len(g) - 1 for g in groups if len(g) > 1)
    return (ss / dof) ** 0.5 if dof else float("nan"), dof


def by_rate(runs):
    """The runs in lists of one rate each, slowest first."""
    return [[r for r in runs if r["rate"] == q] for q in sorted({r["rate"] for r in runs})]


def noise_of(runs, grid, keys):
    """The pooled packing-to-packing deviations of the numbers (keys) and
    curves of runs already read over grid (grouped by rate), and the degrees
    of freedom of the first number's."""
    per_rate = by_rate(runs)
    noise, dof = {}, None
    for k in keys:
        noise[k], d = pooled_sd([[r[k] for r in g] for g in per_rate])
        dof = d if dof is None else dof
    for k in CURVES:
        per_strain = [pooled_sd([[r["curves"][k][i] for r in g] for g in per_rate])[0]
                      for i in range(len(grid))]
        noise["curve_" + k] = float(np.sqrt(np.nanmean(np.square(per_strain))))
    return noise, dof


def noise_pairs(runs):
    """The degrees of freedom the runs give the noise: seeds beyond the first, per rate."""
    return sum(len(g) - 1 for g in by_rate(runs))


def compare(runs, factor, noise_runs=None, extra=()):
    """The comparison of one group (same N, mu, mu_r): see the module's
    docstring. noise_runs: the runs whose deviation is the noise (--noise),
    or None for the group's own; extra: the keys of numbers the runs already
    carry (--mechanical's and --static's)."""
    upto = min(float(r["series"]["eps_yy"][-1]) for r in runs + (noise_runs or []))
    grid = np.linspace(0.0, upto, 401)
    for r in runs + (noise_runs or []):
        r.update(numbers(r["series"], upto))
        r["curves"] = {k: on_grid(r["series"], k, grid) for k in CURVES}
    rates = sorted({r["rate"] for r in runs})
    by = {(r["rate"], r["seed"]): r for r in runs}
    seeds = {q: sorted(s for (rr, s) in by if rr == q) for q in rates}
    noise, dof = noise_of(noise_runs or runs, grid, NUMBERS + tuple(extra))
    slow = rates[0]
    rising = any(by[slow, s]["rising"] for s in seeds[slow])
    compared = [k for k in NUMBERS if not (rising and k != "max_density_percent")] + list(extra)
    rows, fastest, ok_so_far = [], slow, True
    for q in rates[1:]:
        pair = [s for s in seeds[q] if s in seeds[slow]]
        if not pair:
            continue
        row = {"rate": q, "seeds": pair, "differences": {}, "within": {}}
        for k in compared:
            have = [s for s in pair if by[q, s][k] is not None and by[slow, s][k] is not None]
            if not have or not np.isfinite(noise[k]):
                continue
            d = float(np.mean([by[q, s][k] - by[slow, s][k] for s in have]))
            row["differences"][k] = d
            row["within"][k] = bool(abs(d) <= factor * noise[k])
        for k in CURVES:
            d = float(np.sqrt(np.mean([np.mean((by[q, s]["curves"][k] - by[slow, s]["curves"][k]) ** 2)
                                       for s in pair])))
            row["differences"]["curve_" + k] = d
            row["within"]["curve_" + k] = bool(d <= factor * noise["curve_" + k])
        row["all_within"] = all(row["within"].values())
        ok_so_far = ok_so_far and row["all_within"]
        if ok_so_far:
            fastest = q
        rows.append(row)
    r0 = runs[0]
    return {"n": r0["n"], "mu": r0["mu"], "mu_r": r0["mu_r"], "common_eps_yy_percent": 100.0 * upto,
            "slowest_rate": slow, "slowest_rising": rising, "compared": compared,
            "noise": noise, "noise_dof": dof, "factor": factor, "rows": rows,
            "noise_from": None if noise_runs is None else
            [{k: r[k] for k in ("file", "n", "rate", "seed")} for r in noise_runs],
            "fastest_within_noise": fastest,
            "inertial_number": {repr(q): by[q, seeds[q][0]]["inertial_number"] for q in rates},
            "runs": [{k: r[k] for k in ("file", "rate", "seed", "rising") + NUMBERS + tuple(extra)}
                     for r in runs]}


def markdown(results):
    names = {"max_density_percent": "max density [%]", "max_stress_percent": "max stress [%]",
             "peak_sigma_yy": "peak sigma_yy/p0", "max_sliding_before_peak": "sliding",
             "coordination_at_peak": "z at peak", "curve_sigma_yy": "sigma_yy curve",
             "curve_eps_v": "eps_v curve", "curve_sliding_fraction": "sliding curve",
             "curve_coordination": "z curve"}
    for k in [k for g in results for k in g["noise"] if k.startswith("static_")]:
        kind, pc = k[len("static_"):].split("_at_")
        names.setdefault(k, "static %s at %s%%" % ("angle [deg]" if kind == "angle" else "b4", pc))
    for k in [k for g in results for k in g["noise"] if k.startswith("mech_")]:
        kind, pc = k[len("mech_"):].split("_at_")
        names.setdefault(k, "%s without rattlers at %s%%" % ("z" if kind == "z" else "sliding", pc))
    cols = list(names)
    out = ["| N | mu | rate [H0/T0] | I | seeds | " + " | ".join(names[k] for k in cols) + " | within |",
           "|---|---|---|---|---|" + "---|" * len(cols) + "---|"]
    for g in results:
        src = "" if not g.get("noise_from") else \
            ", N = %s" % "/".join(sorted({"%d" % r["n"] for r in g["noise_from"]}))
        out.append("| %d | %g | noise (sd, %d dof%s) | | | " % (g["n"], g["mu"], g["noise_dof"], src) +
                   " | ".join("%.3g" % g["noise"][k] if np.isfinite(g["noise"].get(k, np.nan)) else "n/a"
                              for k in cols) + " | |")
        for row in g["rows"]:
            cells = []
            for k in cols:
                if k in row["differences"]:
                    cells.append("%+.3g%s" % (row["differences"][k], "" if row["within"][k] else " (!)"))
                else:
                    cells.append("n/a")
            out.append("| %d | %g | %g vs %g | %.1e | %s | %s | %s |"
                       % (g["n"], g["mu"], row["rate"], g["slowest_rate"],
                          g["inertial_number"][repr(row["rate"])],
                          ",".join(map(str, row["seeds"])), " | ".join(cells),
                          "yes" if row["all_within"] else "no"))
        out.append("| %d | %g | fastest within %g x noise: **%g** | | | %s |"
                   % (g["n"], g["mu"], g["factor"], g["fastest_within_noise"],
                      " | ".join("" for _ in cols + ["within"])))
    return out


def figure(group, runs, prefix):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from plot_biaxial import CURVES as AXES
    slow = group["slowest_rate"]
    pair = {s for row in group["rows"] for s in row["seeds"]} | \
        {r["seed"] for r in runs if r["rate"] == slow}
    fig, axes = plt.subplots(2, 2, figsize=(10, 7.5))
    axes = axes.ravel()
    rates = sorted({r["rate"] for r in runs})
    for ax, key in zip(axes, CURVES):
        scale, label = AXES[key]
        for r in runs:
            if r["seed"] not in pair:
                s = r["series"]
                ax.plot(100 * s["eps_yy"], scale * s[key], color="0.75", lw=0.6)
        for k, q in enumerate(rates):
            for r in runs:
                if r["rate"] == q and r["seed"] in pair:
                    s = r["series"]
                    ax.plot(100 * s["eps_yy"], scale * s[key], color="C%d" % k, lw=1,
                            label="%g H0/T0, seed %d" % (q, r["seed"]))
        ax.set_xlabel(r"$\varepsilon_{yy}$ [%]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("N = %d, mu = %g: rates against %g H0/T0 (grey: the other packings)"
                 % (group["n"], group["mu"], slow), fontsize=9)
    fig.tight_layout()
    path = "%s-N%d-mu%g.png" % (prefix, group["n"], group["mu"])
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", metavar="RUN.h5")
    ap.add_argument("-o", "--out", metavar="RATES.json")
    ap.add_argument("--md", metavar="RATES.md")
    ap.add_argument("--figure", metavar="PREFIX")
    ap.add_argument("--factor", type=float, default=2.0, metavar="F",
                    help="a difference within F times the noise is within the noise (default 2)")
    ap.add_argument("--noise", nargs="+", metavar="RUN.h5",
                    help="runs whose packing-to-packing deviation is the noise, for every group "
                         "of their mu and mu_r (instead of the group's own seeds)")
    ap.add_argument("--at", default="0.1,0.2,0.3,0.4,0.5", metavar="P1,P2,...",
                    help="the snapshots' strains of --mechanical and --static, percent of eps_yy "
                         "(default 0.1,...,0.5)")
    ap.add_argument("--mechanical", action="store_true",
                    help="compare the coordination and sliding fraction without rattlers at --at")
    ap.add_argument("--static", metavar="ESHELBY", help="compare the static response at --at too, "
                                                         "made by this binary")
    ap.add_argument("--static-rule", choices=("stuck", "free"), default="stuck",
                    help="static.sliding of the static responses (default stuck)")
    ap.add_argument("--static-dir", default="rates-static", metavar="DIR",
                    help="where the static responses' summaries are kept (default rates-static)")
    a = ap.parse_args(argv)
    runs = [load(p) for p in a.files]
    noise_runs = [load(p) for p in a.noise] if a.noise else None
    extra = ()
    if a.static or a.mechanical:
        try:
            percents = [float(x) for x in a.at.split(",")]
        except ValueError:
            ap.error("--at: %r is not a list of numbers" % a.at)
        if not percents or any(not 0.0 < x < 100.0 for x in percents):
            ap.error("--at: each strain in percent, above 0 and below 100 (got %s)" % a.at)
    if a.mechanical:
        extra += tuple(mech_key(kind, pc) for pc in percents for kind in ("z", "sliding"))
        for r in runs + (noise_runs or []):
            r.update(mechanical_numbers(r["file"], r["mu"], percents))
    if a.static:
        extra += tuple(static_key(kind, pc) for pc in percents for kind in ("angle", "b4"))
        for r in runs + (noise_runs or []):
            r.update(static_numbers(r["file"], r["config"], a.static, percents, a.static_rule, a.static_dir))
    groups = {}
    for r in runs:
        groups.setdefault((r["n"], r["mu"], r["mu_r"]), []).append(r)
    results = []
    for key in sorted(groups):
        g = groups[key]
        if len({r["rate"] for r in g}) < 2:
            print("rates.py: N %d mu %g: one rate only, nothing to compare" % key[:2], file=sys.stderr)
            continue
        ng = None
        if noise_runs is not None:
            ng = [r for r in noise_runs if (r["mu"], r["mu_r"]) == key[1:]]
            if noise_pairs(ng) < 1:
                raise SystemExit("rates.py: --noise: no two runs at one rate with mu %g, mu_r %g, "
                                 "the friction of N %d's runs" % (key[1], key[2], key[0]))
        res = compare(g, a.factor, ng, extra)
        results.append(res)
        if a.figure:
            print("figure: %s" % figure(res, g, a.figure))
    write_tables(markdown(results), a.md, a.out, results)
    return 0


if __name__ == "__main__":
    sys.exit(main())
