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
import re
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
import h5py  # noqa: E402
import numpy as np  # noqa: E402


def open_h5(path):
    """The file for reading; a file whose writer was killed still carries the
    SWMR writer's mark, which only a SWMR reader accepts."""
    try:
        return h5py.File(path, "r")
    except OSError:
        return h5py.File(path, "r", swmr=True)


def text(value):
    return value.decode("utf-8", "replace") if isinstance(value, bytes) else str(value)


def friction(config):
    """mu from the [contact] section of the INI text, or None."""
    section = None
    for line in config.splitlines():
        line = re.split(r"[;#]", line, maxsplit=1)[0].strip()
        m = re.match(r"^\[(.+)\]$", line)
        if m:
            section = m.group(1).strip()
            continue
        m = re.match(r"^mu\s*=\s*(\S+)$", line)
        if m and section == "contact":
            return m.group(1)
    return None


def read_run(path):
    """(eps_yy, eps_v, sigma_yy, mu or None) of one output file."""
    with open_h5(path) as f:
        obs = f.get("observables")
        missing = [k for k in ("eps_yy", "eps_v", "sigma_yy") if obs is None or k not in obs]
        if missing:
            raise SystemExit("%s: no observable %s" % (path, ", ".join(missing)))
        data = [np.asarray(obs[k]["value"][()], dtype=float) for k in ("eps_yy", "eps_v", "sigma_yy")]
        mu = None
        if "parameters" in f and "config" in f["parameters"].attrs:
            mu = friction(text(f["parameters"].attrs["config"]))
    return data[0], data[1], data[2], mu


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
        eps_yy, eps_v, sigma_yy, mu = read_run(path)
        if args.label:
            label = args.label[k]
        elif mu is not None:
            label = r"$\mu = %g$" % float(mu)
        else:
            label = os.path.splitext(os.path.basename(path))[0]
        runs.append((label, eps_yy, eps_v, sigma_yy))

    written = []
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for label, eps_yy, _, sigma_yy in runs:
        ax.plot(100.0 * eps_yy, sigma_yy, label=label)
    ax.set_xlabel(r"$\varepsilon_{yy}$ [%] (compression > 0)")
    ax.set_ylabel(r"$\sigma_{yy} / p_0$")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    written.append(prefix + "-stress.png")
    fig.savefig(written[-1], dpi=150)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for label, eps_yy, eps_v, _ in runs:
        ax.plot(100.0 * eps_yy, 100.0 * eps_v, label=label)
    ax.axhline(0.0, color="0.5", lw=0.8)
    ax.set_xlabel(r"$\varepsilon_{yy}$ [%] (compression > 0)")
    ax.set_ylabel(r"$\varepsilon_v = \varepsilon_{xx} + \varepsilon_{yy}$ [%] (compaction > 0)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    written.append(prefix + "-volume.png")
    fig.savefig(written[-1], dpi=150)
    plt.close(fig)
    for p in written:
        print(p)
    return 0


if __name__ == "__main__":
    sys.exit(main())
