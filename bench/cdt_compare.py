#!/usr/bin/python3
"""Compares the runs of bench/cdt_study.sh: each c_dt against the smallest.

  /usr/bin/python3 bench/cdt_compare.py DIR C1 C2 ... [-o OUT.json] [--figure OUT.png]

For each c_dt: the RMS difference of sigma_yy(eps_yy) from the smallest c_dt's
over 0.02% < eps_yy < 0.99% and over eps_yy < 0.2% (before the first
rearrangements), in p0; the peak stress; eps_v at the
maximum density and at the end; the beginning inclusion's mean band angle and
b4; the biaxial run's wall time. The difference between the two smallest c_dt
is the floor set by the chaos of the packing: a c_dt whose differences stay at
that floor changes nothing measurable.
"""
import argparse
import json
import os

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def read(d):
    with h5py.File(os.path.join(d, "biaxial.h5"), "r") as f:
        o = f["observables"]
        e, s, v = (np.asarray(o[k]["value"][()]) for k in ("eps_yy", "sigma_yy", "eps_v"))
    with open(os.path.join(d, "inc.json")) as f:
        inc = json.load(f)
    with open(os.path.join(d, "time.json")) as f:
        t = json.load(f)
    return e, s, v, inc, t["biaxial_seconds"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("dir")
    ap.add_argument("cdt", nargs="+", type=float)
    ap.add_argument("-o", "--out")
    ap.add_argument("--figure")
    a = ap.parse_args()
    cs = sorted(a.cdt)
    runs = {c: read(os.path.join(a.dir, "c%g" % c)) for c in cs}
    grid = np.linspace(2e-4, 0.0099, 500)
    ref = runs[cs[0]]
    sref = np.interp(grid, ref[0], ref[1])
    vref = np.interp(grid, ref[0], ref[2])
    rows = []
    for c in cs:
        e, s, v, inc, secs = runs[c]
        si, vi = np.interp(grid, e, s), np.interp(grid, e, v)
        w = min(11, len(s))
        smooth = np.convolve(s, np.ones(w) / w, mode="same")
        early = grid < 0.002  # before the first rearrangements: differences are the time step's
        rows.append({"c_dt": c, "rms_dsigma_yy": float(np.sqrt(np.mean((si - sref) ** 2))),
                     "rms_dsigma_yy_early": float(np.sqrt(np.mean((si - sref)[early] ** 2))),
                     "max_dsigma_yy": float(np.max(np.abs(si - sref))),
                     "rms_deps_v": float(np.sqrt(np.mean((vi - vref) ** 2))),
                     "peak_sigma_yy": float(smooth.max()), "max_eps_v": float(v.max()),
                     "final_eps_v": float(np.interp(0.0099, e, v)),
                     "band_angle_mean_deg": inc["band_angle_mean_deg"],
                     "band_angle_sem_deg": inc["band_angle_sem_deg"], "b4": inc["b4"],
                     "biaxial_seconds": secs})
    print("| c_dt | RMS dsigma_yy [p0], eps_yy < 0.2% | RMS dsigma_yy [p0] | max dsigma_yy | RMS deps_v | peak sigma_yy | max eps_v | "
          "final eps_v | band angle [deg] | b4 | biaxial wall [s] |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print("| %g | %.5f | %.4f | %.4f | %.2e | %.4f | %.3e | %.3e | %.1f +- %.1f | %.3f | %.1f |" % (
            r["c_dt"], r["rms_dsigma_yy_early"], r["rms_dsigma_yy"], r["max_dsigma_yy"], r["rms_deps_v"], r["peak_sigma_yy"],
            r["max_eps_v"], r["final_eps_v"], r["band_angle_mean_deg"], r["band_angle_sem_deg"],
            r["b4"], r["biaxial_seconds"]))
    if a.out:
        with open(a.out, "w") as f:
            json.dump({"reference_c_dt": cs[0], "runs": rows}, f, indent=1)
    if a.figure:
        fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
        cm = plt.get_cmap("viridis")
        for k, c in enumerate(cs):
            e, s, v, _, _ = runs[c]
            col = cm(k / max(1, len(cs) - 1))
            ax1.plot(100 * e, s, color=col, lw=1, label="c_dt = %g" % c)
            ax2.plot(100 * grid, np.interp(grid, e, s) - sref, color=col, lw=1)
        ax1.set_ylabel(r"$\sigma_{yy}/p_0$")
        ax1.legend(fontsize=8)
        ax1.grid(True, alpha=0.3)
        ax2.set_ylabel(r"$\sigma_{yy} - \sigma_{yy}$(c_dt = %g)" % cs[0])
        ax2.set_xlabel(r"$\varepsilon_{yy}$ [%]")
        ax2.grid(True, alpha=0.3)
        fig.suptitle("time-step factor: the same packing, mu 0.6, 2e-3 H0/T0")
        fig.tight_layout()
        fig.savefig(a.figure, dpi=120)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
