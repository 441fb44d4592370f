#!/usr/bin/python3
"""The macroscopic numbers of biaxial runs, beside the paper's.

  /usr/bin/python3 scripts/macro.py RUN.h5 [RUN2.h5 ...] [-o TABLE.json] [--md TABLE.md]
                                    [--figure PREFIX] [--label L ...]

For each output of `eshelby biaxial` (h5out.h) it reads the configuration the
run stored and its time series, and gives:
  N, mu, mu_r, the loading rate (biaxial.rate, H0/T0) and its inertial number
  I = rate d sqrt(rho0 / p0), d the mean grain diameter; the packing fraction
  at the start of loading, walls.stiffness and contact.gravity;
  the state of maximum density (the maximum of eps_v, compaction positive) and
  of maximum stress (the first row where sigma_yy, smoothed over 11 rows, is
  within 1% of its peak): both as `eshelby run` finds them (campaign.py's
  find_states), as eps_yy in percent;
  the peak of the smoothed sigma_yy / p0;
  the largest fraction of sliding contacts (|F_t| at mu F_n) and of rolling
  ones (the rolling torque at mu_r r_eff F_n), before the maximum stress and
  over the whole run, and the coordination at the maximum stress.
The paper's values (N = 65536, 2e-5 H0/T0, its text and Fig. 6) are printed
beside each friction it studied. --figure PREFIX draws PREFIX-stress.png,
PREFIX-volume.png (sigma_yy and eps_v against eps_yy, as Figs. 2 and 3),
PREFIX-sliding.png and PREFIX-coordination.png (the sliding fraction and the
coordination), with the paper's two state strains of each friction marked
(dashed: maximum density, dotted: maximum stress) in the run's colour. A run
whose sigma_yy still rises near its end is flagged: its peak is a lower bound.
"""
import argparse
import json
import os
import sys
import tempfile

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from eshelby_files import IniError, ini_values, open_h5, stored_config  # noqa: E402

# The paper's macroscopic numbers per friction: eps_yy [%] of the maximum
# density and of the maximum stress, the peak sigma_yy / p0 (a bound: "above"),
# and the largest sliding fraction ("below" or "up to").
PAPER = {
    2.0: {"max_density": 0.505, "max_stress": 0.900, "peak": "> 10", "sliding": "< 0.025"},
    0.6: {"max_density": 0.239, "max_stress": 0.405, "peak": None, "sliding": "up to 0.15"},
    0.2: {"max_density": 0.142, "max_stress": 0.404, "peak": None, "sliding": "up to 0.35"},
}


def config_value(values, section, key, default):
    """A number of the stored configuration, or the default."""
    try:
        return float(values.get(section, {}).get(key, default))
    except (TypeError, ValueError):
        return default


def states(path):
    """find_states' summary of the run (campaign.py), as a dict."""
    from campaign import find_states
    with tempfile.TemporaryDirectory() as d:
        out = os.path.join(d, "states.json")
        find_states(path, 1e-5, 0, out)
        with open(out) as f:
            return json.load(f)


def measure(path):
    """The macroscopic numbers of one biaxial output (the module's docstring)."""
    with open_h5(path) as f:
        obs = f["observables"]
        series = {k: np.asarray(obs[k]["value"][()], dtype=float)
                  for k in ("eps_yy", "eps_v", "sigma_yy", "sliding_fraction", "coordination")
                  if k in obs}
        series["rolling_fraction"] = (np.asarray(obs["rolling_fraction/value"][()], dtype=float)
                                      if "rolling_fraction" in obs
                                      else np.zeros_like(series["eps_yy"]))
        radius = np.asarray(f["grains/radius"][()], dtype=float)
        walls = np.asarray(f["particles/grains/box/walls/value"][0], dtype=float)
        config = stored_config(f)
    try:
        values = ini_values(config or "", path)
    except IniError as e:
        raise SystemExit("%s: its stored configuration: %s" % (path, e))
    rate = config_value(values, "biaxial", "rate", float("nan"))
    st = states(path)
    eyy = series["eps_yy"]
    i_peak = int(np.argmin(np.abs(eyy - st["picks"]["max_stress"]["strain"])))
    before = slice(0, i_peak + 1)
    w = min(11, len(eyy))
    smooth = np.convolve(series["sigma_yy"], np.ones(w) / w, mode="same")
    rising = int(np.argmax(smooth)) >= 0.9 * (len(eyy) - 1)
    return {
        "file": path,
        "n": int(len(radius)),
        "mu": config_value(values, "contact", "mu", float("nan")),
        "mu_r": config_value(values, "contact", "mu_r", 0.0),
        "rate": rate,
        "inertial_number": rate * 2.0 * float(radius.mean()),
        "phi0": float(np.pi * (radius ** 2).sum() / ((walls[2] - walls[0]) * (walls[3] - walls[1]))),
        "walls_stiffness": config_value(values, "walls", "stiffness", 1.0),
        "gravity": config_value(values, "contact", "gravity", 1e-3),
        "max_density_percent": 100.0 * st["eps_yy_at_max_eps_v"],
        "max_stress_percent": 100.0 * st["picks"]["max_stress"]["strain"],
        "peak_sigma_yy": st["peak_sigma_yy"],
        "peak_is_lower_bound": bool(rising),
        "max_eps_v_percent": 100.0 * st["max_eps_v"],
        "max_sliding_before_peak": float(series["sliding_fraction"][before].max()),
        "max_sliding": float(series["sliding_fraction"].max()),
        "max_rolling_before_peak": float(series["rolling_fraction"][before].max()),
        "coordination_at_peak": float(series["coordination"][i_peak]),
        "final_eps_yy_percent": 100.0 * float(eyy[-1]),
        "series": series,
    }


def paper_of(mu):
    """The paper's numbers for this friction, or None."""
    for m, p in PAPER.items():
        if abs(m - mu) < 1e-9:
            return p
    return None


def markdown(rows):
    """The table, paper beside ours, as Markdown lines."""
    out = ["| mu | mu_r | N | rate [H0/T0] | I | phi0 | walls | g | max density [%] | "
           "max stress [%] | peak sigma_yy/p0 | max sliding (before peak / all) | max rolling | "
           "z at peak |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        peak = "%.2f%s" % (r["peak_sigma_yy"], " (still rising)" if r["peak_is_lower_bound"] else "")
        out.append("| %g | %g | %d | %.0e | %.1e | %.3f | %g | %g | %.3f | %.3f | %s | %.3f / %.3f | "
                   "%.3f | %.2f |"
                   % (r["mu"], r["mu_r"], r["n"], r["rate"], r["inertial_number"], r["phi0"],
                      r["walls_stiffness"], r["gravity"],
                      r["max_density_percent"], r["max_stress_percent"], peak,
                      r["max_sliding_before_peak"], r["max_sliding"], r["max_rolling_before_peak"],
                      r["coordination_at_peak"]))
    for mu in sorted({r["mu"] for r in rows}):
        p = paper_of(mu)
        if p:
            out.append("| %g (paper) | 0 | 65536 | 2e-05 | | | | | %.3f | %.3f | %s | %s | | |"
                       % (mu, p["max_density"], p["max_stress"], p["peak"] or "", p["sliding"]))
    return out


def figure(rows, labels, prefix):
    """PREFIX-stress.png, -volume.png, -sliding.png and -coordination.png with
    the paper's state strains."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from plot_biaxial import draw_curves
    colours = ["C%d" % (k % 10) for k in range(len(rows))]
    written = []
    for key, name in (("sigma_yy", "stress"), ("eps_v", "volume"), ("sliding_fraction", "sliding"),
                      ("coordination", "coordination")):
        fig, ax = plt.subplots(figsize=(6.4, 4.4))
        draw_curves(ax, [(lab, r["series"]) for lab, r in zip(labels, rows)], key, colours)
        for r, c in zip(rows, colours):
            p = paper_of(r["mu"])
            if p:
                ax.axvline(p["max_density"], color=c, ls="--", lw=0.8)
                ax.axvline(p["max_stress"], color=c, ls=":", lw=0.8)
        ax.legend(fontsize=7)
        ax.set_title("paper's states: -- maximum density, : maximum stress", fontsize=8)
        path = "%s-%s.png" % (prefix, name)
        fig.tight_layout()
        fig.savefig(path, dpi=120)
        plt.close(fig)
        written.append(path)
    return written


def write_tables(lines, md, out, data):
    """The Markdown lines printed and, where named, written to md; data as JSON to out."""
    print("\n".join(lines))
    if md:
        with open(md, "w") as f:
            f.write("\n".join(lines) + "\n")
    if out:
        with open(out, "w") as f:
            json.dump(data, f, indent=1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("files", nargs="+", metavar="RUN.h5")
    ap.add_argument("-o", "--out", metavar="TABLE.json", help="the numbers as JSON")
    ap.add_argument("--md", metavar="TABLE.md", help="the table as Markdown")
    ap.add_argument("--figure", metavar="PREFIX",
                    help="draw PREFIX-stress.png, -volume.png, -sliding.png and -coordination.png")
    ap.add_argument("--label", nargs="+", action="extend", default=[], metavar="L",
                    help="legend label of each file (default: N, mu, mu_r and rate)")
    args = ap.parse_args(argv)
    if args.label and len(args.label) != len(args.files):
        ap.error("%d labels for %d files" % (len(args.label), len(args.files)))
    rows = [measure(p) for p in args.files]
    labels = args.label or ["N %d mu %g mu_r %g rate %.0e" % (r["n"], r["mu"], r["mu_r"], r["rate"])
                            for r in rows]
    write_tables(markdown(rows), args.md, args.out,
                 [{k: v for k, v in r.items() if k != "series"} for r in rows])
    if args.figure:
        for p in figure(rows, labels, args.figure):
            print("figure: %s" % p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
