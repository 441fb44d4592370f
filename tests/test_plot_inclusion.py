#!/usr/bin/python3
"""End-to-end test of `eshelby analyze`, `eshelby theory` and
scripts/plot_inclusion.py (Debian's /usr/bin/python3: h5py, numpy, matplotlib).

  test_plot_inclusion.py TEST_ANALYZE ESHELBY SOURCE_DIR

(1) test_analyze DIR writes the synthetic responses (g = -cos 4theta exactly,
    and with noise N(0, 1) per grain);
(2) `eshelby analyze` on them: status 0; the JSON parses and has every field
    with its shape; on the exact file band angles 45 (1e-3), b4 = -1 (1e-3);
    the collapse profiles equal bin means computed here with numpy from the
    file (1e-12), and the band fit's coefficients equal a numpy least-squares
    fit on the bin-averaged basis (1e-9) for the noisy file; the classes
    beyond 0.35 L0 have a null spread; status 2 for an existing summary
    without --force, a missing file, a bad option;
(3) `eshelby theory --table`: 361 rows equal to f(theta) (1e-12);
(4) every subcommand of plot_inclusion.py writes a valid PNG and prints its
    path; --help works.
"""
import json
import os
import sys
import tempfile

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from checklist import FAILS, check, expect  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


def check_png(path):
    ok = check(os.path.isfile(path), "%s written" % path)
    if ok:
        with open(path, "rb") as f:
            head = f.read(8)
        check(head == PNG and os.path.getsize(path) > 5000, "%s is a valid PNG" % path)


def png_width(path):
    """The width in pixels from the PNG header (the IHDR chunk)."""
    with open(path, "rb") as f:
        head = f.read(24)
    return int.from_bytes(head[16:20], "big")


def shape(v):
    return [len(v)] + shape(v[0]) if isinstance(v, list) and v else ([0] if isinstance(v, list) else [])


def check_fields(s, path):
    want = {
        "band_angles_deg": [4], "band_maxima_deg": [4], "band_angle_mean_deg": [],
        "band_angle_sem_deg": [], "harmonics": [8], "b4": [], "b4_over_D": [], "n_C": [], "R": [],
        "alpha": [], "D": [2, 2], "sigma_star": [2, 2], "M": [2, 2], "eps_yy": [], "mu": [],
        "phi": [], "n": [], "n_grains_fit": [], "D_dev": [], "fit_ok": [], "fit_model": [],
        "options": [], "eshelby_version": [], "git": [], "input": [], "centre": [2],
    }
    for k, shp in want.items():
        if check(k in s, "%s: field %s" % (path, k)) and shp:
            check(shape(s[k]) == shp, "%s: %s has shape %s == %s" % (path, k, shape(s[k]), shp))
    fo = s.get("fourier", {})
    check(set(fo) >= {"a0", "a", "b"} and len(fo["a"]) == 8 and len(fo["b"]) == 8,
          "%s: fourier holds a0, a[8], b[8]" % path)
    c = s.get("collapse", {})
    for k, shp in {"class_edges": [9], "bin_centres_deg": [36], "profiles": [8, 36],
                   "counts": [8, 36], "b4_per_class": [8], "spread_per_class": [8]}.items():
        if check(k in c, "%s: collapse.%s" % (path, k)):
            check(shape(c[k]) == shp, "%s: collapse.%s has shape %s" % (path, k, shape(c[k])))
    check("spread_max" in c, "%s: collapse.spread_max" % path)
    fp = s.get("fit_profile", {})
    check(all(len(fp.get(k, [])) == 72 for k in ("bin_centres_deg", "values", "counts")),
          "%s: fit_profile holds 72 bins" % path)


def numpy_analysis(path, s):
    """Bin means of g per class, and the band fit on the bin-averaged basis."""
    with h5py.File(path, "r") as f:
        g = f["response"]
        x, y, ds, inside = g["x"][()], g["y"][()], g["dstress"][()], g["inside"][()].astype(bool)
        R, alpha, p0 = (float(g.attrs[k]) for k in ("R", "alpha", "p0"))
    r = np.hypot(x, y)
    th = np.degrees(np.arctan2(y, x)) % 360.0
    gv = (ds[:, 1] - ds[:, 0]) * r * r / (R * R * alpha * p0)
    keep = ~inside
    # collapse profiles
    edges = np.array(s["collapse"]["class_edges"])
    prof = np.full((8, 36), np.nan)
    for k in range(8):
        m = keep & (r >= edges[k]) & (r < edges[k + 1])
        b = np.minimum((th[m] / 10.0).astype(int), 35)
        for j in range(36):
            if np.any(b == j):
                prof[k, j] = gv[m][b == j].mean()
    got = np.array([[np.nan if v is None else v for v in row] for row in s["collapse"]["profiles"]])
    check(np.allclose(prof, got, rtol=1e-12, atol=1e-12, equal_nan=True),
          "%s: collapse profiles equal numpy's bin means (largest difference %g)"
          % (path, np.nanmax(np.abs(prof - got))))
    # band fit
    m = keep & (r > 0.1) & (r < 0.3)
    t = np.radians(th[m])
    basis = np.column_stack([np.ones_like(t)] + [f(k * t) for k in range(1, 9) for f in (np.sin, np.cos)])
    b = np.minimum((th[m] / 5.0).astype(int), 71)
    rows, vals = [], []
    for j in range(72):
        if np.any(b == j):
            rows.append(basis[b == j].mean(axis=0))
            vals.append(gv[m][b == j].mean())
    coef = np.linalg.lstsq(np.array(rows), np.array(vals), rcond=None)[0]
    fo = s["fourier"]
    mine = np.array([fo["a0"]] + [v for k in range(8) for v in (fo["a"][k], fo["b"][k])])
    check(np.allclose(coef, mine, rtol=0, atol=1e-9),
          "%s: band fit equals numpy's (largest difference %g)" % (path, np.max(np.abs(coef - mine))))
    check(s["n_grains_fit"] == int(m.sum()), "%s: n_grains_fit %d == numpy's %d"
          % (path, s["n_grains_fit"], int(m.sum())))


def main():
    if len(sys.argv) != 4:
        print(__doc__)
        return 2
    test_analyze, eshelby, src = sys.argv[1:]
    plot = [sys.executable, os.path.join(src, "scripts", "plot_inclusion.py")]
    with tempfile.TemporaryDirectory(prefix="eshelby-analyze-") as d:
        expect([test_analyze, d])
        exact, noisy = os.path.join(d, "synthetic_response.h5"), os.path.join(d, "synthetic_noisy.h5")
        sums = {}
        for name, h5 in (("exact", exact), ("noisy", noisy)):
            out = os.path.join(d, name + ".json")
            printed = expect([eshelby, "analyze", h5, "-o", out])
            check("band angles" in printed, "analyze printed its summary")
            try:
                with open(out) as f:
                    sums[name] = json.load(f)
            except (OSError, ValueError) as e:
                check(False, "%s: %s" % (out, e))
                return 1
            check_fields(sums[name], out)
            numpy_analysis(h5, sums[name])
            expect([eshelby, "analyze", h5, "-o", out], 2)  # exists, no --force
            expect([eshelby, "analyze", h5, "-o", out, "--force", "--quiet"])
        s = sums["exact"]
        check(all(abs(a - 45.0) < 1e-3 for a in s["band_angles_deg"]), "exact: band angles %s"
              % s["band_angles_deg"])
        check(abs(s["b4"] + 1.0) < 1e-3, "exact: b4 %g" % s["b4"])
        check(s["collapse"]["spread_per_class"][6] is None and s["collapse"]["spread_per_class"][0]
              is not None, "spread null beyond 0.35 L0 only: %s"
              % s["collapse"]["spread_per_class"])
        n = sums["noisy"]
        check(abs(n["band_angle_mean_deg"] - 45.0) < 2.0, "noisy: mean angle %g" % n["band_angle_mean_deg"])
        expect([eshelby, "analyze", os.path.join(d, "missing.h5")], 2)
        expect([eshelby, "analyze", exact, "--rmin"], 2)
        expect([eshelby, "analyze", "--help"])

        # theory
        table = os.path.join(d, "f.csv")
        printed = expect([eshelby, "theory", "--exx", "0.3", "--eyy", "-0.7", "--table", table])
        check("42.13" in printed, "theory: theta_E 42.13 printed")
        data = np.loadtxt(table, delimiter=",", skiprows=1)
        t = np.radians(data[:, 0])
        f = -(0.3 - 0.7) * np.cos(2 * t) - (0.3 + 0.7) * np.cos(4 * t)
        check(data.shape == (361, 2) and np.allclose(data[:, 1], f, atol=1e-12, rtol=0),
              "theory table equals f(theta)")
        printed = expect([eshelby, "theory", "--lambda", "1", "--mu", "1", "--eps", "0.2", "--dn", "0.3",
                          "--phi", "0.84"])
        check("b4 -0.47619" in printed, "theory: b4 = -2 beta dn / phi = -0.47619 printed")
        expect([eshelby, "theory", "--exx", "0.3"], 2)

        # plots
        expect(plot + ["--help"])
        jobs = [
            (["map", exact, "-o", os.path.join(d, "map.png")], "map.png"),
            (["map", noisy, "--cmap", "diverging", "-o", os.path.join(d, "map_div.png")], "map_div.png"),
            (["collapse", os.path.join(d, "noisy.json")], "noisy-collapse.png"),
            (["harmonics", os.path.join(d, "noisy.json"), os.path.join(d, "exact.json"), "--label",
              "noisy", "exact"], "noisy-harmonics.png"),
            (["harmonics", os.path.join(d, "noisy.json"), "--signed", "-o",
              os.path.join(d, "signed.png")], "signed.png"),
            (["theory", "-o", os.path.join(d, "theory.png")], "theory.png"),
            (["theory", "--exx", "0.5", "--eyy", "-0.5", "-o", os.path.join(d, "theory1.png")],
             "theory1.png"),
        ]
        for args, name in jobs:
            printed = expect(plot + args)
            path = os.path.join(d, name)
            check(path in printed.split(), "%s: path %s printed" % (args[0], path))
            check_png(path)
        expect(plot + ["collapse", os.path.join(d, "missing.json")], 1)
        # two responses side by side on one scale: twice the width of one panel
        expect(plot + ["map", exact, noisy, "--label", "static", "twins", "-o", os.path.join(d, "pair.png")])
        check_png(os.path.join(d, "pair.png"))
        widths = [png_width(os.path.join(d, n)) for n in ("map.png", "pair.png")]
        check(1.8 * widths[0] <= widths[1] <= 2.2 * widths[0],
              "map of two responses: width %d, one response %d" % (widths[1], widths[0]))
        expect(plot + ["map", exact, noisy, "--label", "static"], 1)
    if FAILS:
        print("test_plot_inclusion: %d check(s) failed" % len(FAILS))
        return 1
    print("test_plot_inclusion: all checks passed")
    return 0


if __name__ == "__main__":
    sys.exit(main())
