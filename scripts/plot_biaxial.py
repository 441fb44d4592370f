#!/usr/bin/python3
"""Plots biaxial runs like the paper's Figs. 2 and 3.

  /usr/bin/python3 scripts/plot_biaxial.py RUN.h5 [RUN2.h5 ...] [-o OUT_PREFIX] [--label L ...]

writes
  OUT_PREFIX-stress.png  sigma_yy / p0 against eps_yy (Fig. 2)
  OUT_PREFIX-volume.png  eps_v = eps_xx + eps_yy against eps_yy (Fig. 3)
from the observables sigma_yy, eps_yy and eps_v of each output file (h5out.h).
Strains are compression positive, so eps_v > 0 is compaction and dilatancy
takes it negative, as in the paper. Strains are plotted in percent. Each run
is labelled by --label, else by the friction coefficient mu of its
/parameters config text ([contact] mu = ...), else by its file name. Default
OUT_PREFIX: the first file's path without .h5. Needs h5py and matplotlib
(Debian's /usr/bin/python3 has them).
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from eshelby_files import IniError, ini_values, open_h5, stored_config  # noqa: E402

SERIES = ("eps_yy", "eps_v", "sigma_yy")
# the quantities against eps_yy: (factor, y label); strains in percent
CURVES = {"sigma_yy": (1.0, r"$\sigma_{yy} / p_0$"),
          "eps_v": (100.0, r"$\varepsilon_v = \varepsilon_{xx} + \varepsilon_{yy}$ [%] (compaction > 0)"),
          "sliding_fraction": (100.0, "sliding contacts [% of the contacts]"),
          "coordination": (1.0, "coordination z (every contact)")}


def friction(config):
    """mu from the [contact] section of the INI text, or None."""
    try:
        return ini_values(config).get("contact", {}).get("mu")
    except IniError:
        return None


def read_run(path):
    """({eps_yy, eps_v, sigma_yy} as arrays, mu or None) of one output file."""
    with open_h5(path) as f:
        obs = f.get("observables")
        missing = [k for k in SERIES if obs is None or k not in obs]
        if missing:
            raise SystemExit("%s: no observable %s" % (path, ", ".join(missing)))
        series = {k: np.asarray(obs[k]["value"][()], dtype=float) for k in SERIES}
        config = stored_config(f)
    return series, friction(config) if config is not None else None


def draw_curves(ax, runs, key, colours=None):
    """key (one of CURVES) against eps_yy for each run of runs, [(label,
    series)], in the colours given (else matplotlib's), with the axes'
    labels and grid. Returns the factor the values were drawn with (100 for
    eps_v: percent)."""
    scale, ylabel = CURVES[key]
    for k, (label, s) in enumerate(runs):
        ax.plot(100.0 * s["eps_yy"], scale * s[key], label=label,
                **({"color": colours[k]} if colours else {}))
    if key == "eps_v":
        ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel(r"$\varepsilon_{yy}$ [%] (compression > 0)")
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    return scale


def main(argv=None):
    ap = argparse.ArgumentParser(
        description="Stress-strain (Fig. 2) and volumetric-strain (Fig. 3) curves of biaxial runs.")
    ap.add_argument("files", nargs="+", metavar="RUN.h5", help="output files of biaxial runs")
    ap.add_argument("-o", "--out", metavar="OUT_PREFIX",
                    help="write OUT_PREFIX-stress.png and OUT_PREFIX-volume.png "
                         "(default: the first file without .h5)")
    ap.add_argument("--label", nargs="+", action="extend", default=[], metavar="L",
                    help="legend label of each file, in order (default: mu from the file)")
    args = ap.parse_args(argv)
    if args.label and len(args.label) != len(args.files):
        ap.error("%d labels for %d files" % (len(args.label), len(args.files)))
    prefix = args.out
    if prefix is None:
        first = args.files[0]
        prefix = first[:-3] if first.endswith(".h5") else first

    runs = []
    for k, path in enumerate(args.files):
        series, mu = read_run(path)
        if args.label:
            label = args.label[k]
        elif mu is not None:
            label = r"$\mu = %g$" % float(mu)
        else:
            label = os.path.splitext(os.path.basename(path))[0]
        runs.append((label, series))

    written = []
    for key, name in (("sigma_yy", "-stress.png"), ("eps_v", "-volume.png")):
        fig, ax = plt.subplots(figsize=(6, 4.5))
        draw_curves(ax, runs, key)
        ax.legend()
        fig.tight_layout()
        written.append(prefix + name)
        fig.savefig(written[-1], dpi=150)
        plt.close(fig)
    for p in written:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
