#!/usr/bin/python3
"""Figures of an inclusion's response, like the paper's Figs. 5 to 9.

  /usr/bin/python3 scripts/plot_inclusion.py map RESPONSE.h5 [RESPONSE2.h5 ...] [-o OUT.png]
                                             [--label L ...] [--cmap grey|diverging] [--limit P0]
                                             [--mean [--cell L0]] [--odd]
  /usr/bin/python3 scripts/plot_inclusion.py collapse SUMMARY.json [-o OUT.png]
  /usr/bin/python3 scripts/plot_inclusion.py harmonics SUMMARY.json [SUMMARY2.json ...]
                                             [-o OUT.png] [--label L ...] [--signed]
                                             [--interval 68|95]
  /usr/bin/python3 scripts/plot_inclusion.py theory [--exx E ...] [--eyy E ...] [-o OUT.png]

map        every grain as a disk of its true radius about the inclusion centre,
           shaded by dsigma_yy - dsigma_xx (p0, compression positive; Fig. 6):
           greyscale by default, dark = increase, white = decrease, symmetric
           limits at the 98th percentile of |value| outside V; --cmap diverging
           uses RdBu_r with a colour bar. Grains inside V are pale red, the
           circle of radius R a thin red line. Several responses (a static
           response beside its twins) are drawn side by side on one scale:
           --limit, or the largest of their own limits. Default OUT:
           RESPONSE-map.png (the first response). --mean: the responses are
           realisations (other seeds or centres) and one map is drawn, their
           ensemble mean: each file's dsigma_yy - dsigma_xx [p0] binned on
           square cells of --cell L0 (default 4 mean grain radii of the first
           file) about its own inclusion centre (the grains outside V, the
           mean of a cell's grains), then per cell the mean over the files
           with grains there; blank cells: inside V or no grain. --odd: the
           responses are pairs, each a response to sigma* and its reverse at
           -sigma* (`eshelby analyze --odd`), and each pair is drawn as its
           odd part (R(sigma*) - R(-sigma*)) / 2.
collapse   f(theta) per radial class from the summary of `eshelby analyze`
           (Fig. 7), with the fitted 8-harmonic series as a thick line. For a
           summary of several pooled responses (its `ensemble`), each class is
           the mean over the files of their bin means, shaded +-1 standard
           error, and the line the pooled fit. Default OUT:
           SUMMARY-collapse.png.
harmonics  c_k = sqrt(a_k^2 + b_k^2), k = 1..8, of one or more summaries side by
           side (Fig. 9); --signed draws a_k and b_k instead, and with
           --interval the error bars of pooled summaries: their bootstrap 68%
           or 95% intervals of a_k and b_k (the bootstrap has none of c_k).
           Default OUT: SUMMARY-harmonics.png (the first summary).
theory     polar plot of f(theta) = -(exx + eyy) cos 2theta - (exx - eyy) cos 4theta
           (Fig. 5): |f| as radius, positive part solid red, negative part
           dashed blue; one panel per (exx, eyy) pair, default the paper's
           (0.3, -0.7) and (0.7, -0.3). Default OUT: eshelby-theory.png.
Every PNG is written at 150 dpi; the paths written are printed. Needs h5py,
numpy and matplotlib (Debian's /usr/bin/python3 has them).
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display needed
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.collections import PatchCollection  # noqa: E402
from matplotlib.colors import Normalize  # noqa: E402
from matplotlib.patches import Circle  # noqa: E402
import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from eshelby_files import read_odd_part, read_response  # noqa: E402

DPI = 150
KMAX = 8
MAX_CELLS = 2000  # cells a side of an ensemble-mean map at most


def stem(path, ext):
    return path[: -len(ext)] if path.endswith(ext) else path


def fmt(v, spec="%g"):
    return "?" if v is None or (isinstance(v, float) and not np.isfinite(v)) else spec % v


def load_summary(path):
    """A summary of `eshelby analyze`: the JSON file at path, or path itself
    when it is already the loaded dict."""
    if isinstance(path, dict):
        return path
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError) as e:
        raise SystemExit("%s: %s" % (path, e))


def default_out(summary, suffix):
    """SUMMARY-suffix.png beside a summary file; a loaded summary needs -o."""
    if isinstance(summary, dict):
        raise SystemExit("a loaded summary has no file name: give the output's path")
    return stem(summary, ".json") + suffix


def ensemble_of(s):
    """The `ensemble` block of a summary of two or more pooled responses
    (src/analyze_json.c), or None for a single response."""
    e = s.get("ensemble") if isinstance(s, dict) else None
    return e if e and (e.get("realisations") or 0) >= 2 else None


def bootstrap_ends(ci, level):
    """(lo, hi) of a bootstrap interval {lo68, hi68, lo95, hi95, sd} at level 68 or 95."""
    if level not in (68, 95):
        raise SystemExit("bootstrap intervals are 68 or 95 (%%), not %s" % level)
    lo, hi = ci.get("lo%d" % level), ci.get("hi%d" % level)
    return (np.nan if lo is None else lo), (np.nan if hi is None else hi)


def draw_intervals(ax, x, lo, hi, color, **style):
    """Error bars from lo to hi at x: a bootstrap interval is no symmetric
    error about the value it belongs to, and need not even hold it, so its
    bars are drawn on their own (their segments end at lo and hi). Returns
    the container, or None when no interval is finite."""
    x, lo, hi = (np.asarray(v, dtype=float) for v in (x, lo, hi))
    keep = np.isfinite(lo) & np.isfinite(hi)
    if not keep.any():
        return None
    style = dict(dict(capsize=3), **style)
    return ax.errorbar(x[keep], 0.5 * (lo[keep] + hi[keep]), yerr=0.5 * (hi[keep] - lo[keep]),
                       fmt="none", ecolor=color, **style)


def series(theta_deg, a0, a, b):
    t = np.radians(theta_deg)
    f = np.full_like(t, a0, dtype=float)
    for k in range(1, len(a) + 1):
        f += a[k - 1] * np.sin(k * t) + b[k - 1] * np.cos(k * t)
    return f


def nan_list(v):
    return np.array([np.nan if x is None else x for x in v], dtype=float)


def theory_f(theta_deg, exx, eyy):
    t = np.radians(theta_deg)
    return -(exx + eyy) * np.cos(2 * t) - (exx - eyy) * np.cos(4 * t)


def draw_limit(d):
    """The default colour limit of a map: the 98th percentile of
    |dsigma_yy - dsigma_xx| outside V (1 when that is not positive)."""
    value = d["dstress"][:, 1] - d["dstress"][:, 0]
    outside = value[~d["inside"].astype(bool)]
    lim = float(np.percentile(np.abs(outside), 98)) if outside.size else 1.0
    return lim if lim > 0 else 1.0


def draw_map(ax, d, at, diverging=False, limit=None):
    """Every grain of a response as a disk shaded by dsigma_yy - dsigma_xx on ax;
    returns the collection (for a colour bar) and the symmetric limit (given,
    or the 98th percentile of |value| outside V)."""
    value = d["dstress"][:, 1] - d["dstress"][:, 0]
    inside = d["inside"].astype(bool)
    outside = value[~inside]
    lim = limit if limit else draw_limit(d)
    cmap = plt.get_cmap("RdBu_r" if diverging else "Greys")
    norm = Normalize(vmin=-lim, vmax=lim)
    circles = [Circle((x, y), r) for x, y, r in zip(d["x"][~inside], d["y"][~inside], d["radius"][~inside])]
    pc = PatchCollection(circles, cmap=cmap, norm=norm, linewidths=0)
    pc.set_array(outside)
    ax.add_collection(pc)
    if inside.any():
        ins = [Circle((x, y), r) for x, y, r in zip(d["x"][inside], d["y"][inside], d["radius"][inside])]
        ax.add_collection(PatchCollection(ins, facecolor="#f4b0b0", linewidths=0))
    if at["R"]:
        ax.add_patch(Circle((0.0, 0.0), at["R"], fill=False, edgecolor="red", linewidth=0.8))
    pad = float(d["radius"].max()) if d["radius"].size else 0.0
    ax.set_xlim(float(d["x"].min()) - pad, float(d["x"].max()) + pad)
    ax.set_ylim(float(d["y"].min()) - pad, float(d["y"].max()) + pad)
    ax.set_aspect("equal")
    return pc, lim


def map_title(at, label):
    eps = at["eps_yy"]
    head = (label + ":  ") if label else ""
    return (head + r"$\mu_m$ = %s,  $\varepsilon_{yy}$ = %s%%,  $\alpha^*$ = %s"
            % (fmt(at["mu"]), fmt(None if eps is None else 100 * eps, "%.3g"), fmt(at["alpha"])))


def first_file(responses):
    """The first response's file (of a pair: its response to sigma*)."""
    return responses[0][0] if isinstance(responses[0], tuple) else responses[0]


def odd_title(responses):
    return "odd part of " if isinstance(responses[0], tuple) else ""


def plot_map(responses, out=None, labels=(), diverging=False, limit=None):
    """One panel per response (or pair, read_panels), all on one colour scale:
    limit, or the largest of the panels' own 98th-percentile limits."""
    if labels and len(labels) != len(responses):
        raise SystemExit("map: %d labels for %d responses" % (len(labels), len(responses)))
    panels = read_panels(responses)
    lim = limit
    if not lim and len(panels) > 1:
        lim = max(draw_limit(d) for d, _ in panels)
    n = len(panels)
    fig, axes = plt.subplots(1, n, figsize=(8 * n, 7.2 if diverging else 8), squeeze=False)
    for i, ((d, at), ax) in enumerate(zip(panels, axes[0])):
        pc, lim_used = draw_map(ax, d, at, diverging, lim)
        ax.set_xlabel(r"$x - x_c$ [$L_0$]" + ("" if diverging else
                      "\ndark: increase, white: decrease (limits $\\pm$%.3g $p_0$)" % lim_used))
        ax.set_ylabel(r"$y - y_c$ [$L_0$]")
        label = labels[i] if labels else None
        ax.set_title(odd_title(responses) + r"$\Delta\sigma_{yy} - \Delta\sigma_{xx}$:  " +
                     map_title(at, label) if n == 1 else map_title(at, label))
    return [save_map(fig, pc, list(axes[0]), diverging,
                     out or stem(first_file(responses), ".h5") + "-map.png")]


def save_map(fig, mesh, axes, diverging, out):
    """A map figure finished and written to out: with a colour bar for mesh
    beside axes when diverging, else laid out tight. Returns out."""
    if diverging:
        cb = fig.colorbar(mesh, ax=axes, shrink=0.85)
        cb.set_label(r"$\Delta\sigma_{yy} - \Delta\sigma_{xx}$ [$p_0$]")
    else:
        fig.tight_layout()
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    return out


def read_panels(responses):
    """read_response of every file, or read_odd_part of every pair (path,
    reversed path), with dstress checked to be [N, 3]."""
    panels = []
    for path in responses:
        pair = isinstance(path, tuple)
        d, at = read_odd_part(*path) if pair else read_response(path)
        ds = d["dstress"]
        if ds.ndim != 2 or ds.shape[1] != 3:
            raise SystemExit("%s: /response/dstress should be [N, 3]" % (path[0] if pair else path))
        panels.append((d, at))
    return panels


def grid_edges(panels, cell=None):
    """The square cells of an ensemble-mean map, the same for every file:
    edges [L0] symmetric about the inclusion centre, a cell centred on it, of
    side cell (default 4 mean grain radii of the first file), far enough to
    hold every grain of every file."""
    if cell is None:
        cell = 4.0 * float(np.mean(panels[0][0]["radius"]))
    if not cell > 0:
        raise SystemExit("map --cell: the side of a cell must be positive (got %s)" % cell)
    reach = max(float(max(np.abs(d["x"]).max(), np.abs(d["y"]).max())) for d, _ in panels)
    m = int(np.ceil(reach / cell - 0.5)) + 1
    if 2 * m + 1 > MAX_CELLS:
        raise SystemExit("map --cell: %g L0 gives %d cells a side, more than %d (valid: at least "
                         "%.3g L0)" % (cell, 2 * m + 1, MAX_CELLS, 2 * reach / (MAX_CELLS - 3)))
    return cell * (np.arange(-m, m + 2) - 0.5)


def grid_response(d, edges):
    """The mean of dsigma_yy - dsigma_xx [p0] over the grains outside V whose
    centres lie in each cell (x, y: relative to the centre of V, which is
    the response's own, wherever V was placed in the packing); [nx, ny], x
    first; NaN: a cell without such a grain."""
    keep = ~d["inside"].astype(bool)
    value = (d["dstress"][:, 1] - d["dstress"][:, 0])[keep]
    x, y = d["x"][keep], d["y"][keep]
    total = np.histogram2d(x, y, bins=[edges, edges], weights=value)[0]
    count = np.histogram2d(x, y, bins=[edges, edges])[0]
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(count > 0, total / count, np.nan)


def ensemble_map(responses, cell=None):
    """The ensemble-mean map of several responses (realisations: other seeds
    or centres): each gridded about its own centre (grid_response), then per
    cell the mean over the files with grains there. Returns {edges, mean [nx,
    ny], n [nx, ny] (files per cell), R (the first file's), k (files)}."""
    panels = read_panels(responses)
    edges = grid_edges(panels, cell)
    grids = np.array([grid_response(d, edges) for d, _ in panels])
    n = np.isfinite(grids).sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(n > 0, np.nansum(grids, axis=0) / np.maximum(n, 1), np.nan)
    return {"edges": edges, "mean": mean, "n": n, "R": panels[0][1]["R"], "k": len(panels),
            "at": panels[0][1]}


def draw_grid_map(ax, m, diverging=False, limit=None):
    """An ensemble_map on ax, shaded as draw_map shades grains (symmetric
    limit: given, or the 98th percentile of |mean| over the cells); returns
    the mesh and the limit."""
    v = m["mean"][np.isfinite(m["mean"])]
    lim = limit or (float(np.percentile(np.abs(v), 98)) if v.size else 1.0) or 1.0
    e = m["edges"]
    mesh = ax.pcolormesh(e, e, m["mean"].T, cmap=plt.get_cmap("RdBu_r" if diverging else "Greys"),
                         norm=Normalize(vmin=-lim, vmax=lim))
    if m["R"]:
        ax.add_patch(Circle((0.0, 0.0), m["R"], fill=False, edgecolor="red", linewidth=0.8))
    ax.set_xlim(e[0], e[-1])
    ax.set_ylim(e[0], e[-1])
    ax.set_aspect("equal")
    return mesh, lim


def plot_ensemble_map(responses, out=None, label=None, diverging=False, limit=None, cell=None):
    """One panel: the ensemble-mean map of the responses (ensemble_map)."""
    m = ensemble_map(responses, cell)
    fig, ax = plt.subplots(figsize=(8, 7.2 if diverging else 8))
    mesh, lim = draw_grid_map(ax, m, diverging, limit)
    cell = m["edges"][1] - m["edges"][0]
    ax.set_xlabel(r"$x - x_c$ [$L_0$]   (cells of %.3g $L_0$)" % cell + ("" if diverging else
                  "\ndark: increase, white: decrease (limits $\\pm$%.3g $p_0$)" % lim))
    ax.set_ylabel(r"$y - y_c$ [$L_0$]")
    ax.set_title(odd_title(responses) + r"$\Delta\sigma_{yy} - \Delta\sigma_{xx}$, mean of %d:  "
                 % m["k"] + map_title(m["at"], label))
    return [save_map(fig, mesh, ax, diverging,
                     out or stem(first_file(responses), ".h5") + "-mean-map.png")]


def draw_collapse(ax, s, name="summary"):
    """f(theta) per radial class of a summary on ax, and the fit. A pooled
    summary (ensemble_of) draws per class the mean over its files of their
    bin means, shaded +-1 standard error, and the pooled fit. Returns per
    class (bin centres, profile, half-width of the band; None for one response)."""
    try:
        col = s["collapse"]
        edges, centres = col["class_edges"], np.array(col["bin_centres_deg"], dtype=float)
        profiles = [nan_list(p) for p in col["profiles"]]
        fo = s["fourier"]
    except (KeyError, TypeError) as e:
        raise SystemExit("%s: not an 'eshelby analyze' summary (%s)" % (name, e))
    ens = ensemble_of(s)
    sems = [None] * len(profiles)
    if ens:
        profiles = [nan_list(p) for p in ens["collapse"]["mean"]]
        sems = [nan_list(p) for p in ens["collapse"]["sem"]]
    cm = plt.get_cmap("viridis")
    n = len(profiles)
    for k, p in enumerate(profiles):
        c = cm(k / max(1, n - 1))
        ax.plot(centres, p, "o-", ms=2.5, lw=0.9, color=c,
                label=r"$%.2f \leq r < %.2f$" % (edges[k], edges[k + 1]))
        if sems[k] is not None:
            ax.fill_between(centres, p - sems[k], p + sems[k], color=c, alpha=0.25, lw=0)
    if ens:
        ax.fill_between([], [], [], color="0.6", alpha=0.5, lw=0,
                        label=r"mean of %d realisations $\pm$ 1 s.e." % ens["realisations"])
    if s.get("fit_ok") and fo["a0"] is not None:
        t = np.linspace(0.0, 360.0, 721)
        opt = s.get("options", {})
        ax.plot(t, series(t, fo["a0"], nan_list(fo["a"]), nan_list(fo["b"])), "k-", lw=2.5,
                label="%sfit, %s < r < %s" % ("pooled " if ens else "", fmt(opt.get("rmin")),
                                              fmt(opt.get("rmax"))))
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlim(0, 360)
    ax.set_xticks(np.arange(0, 361, 45))
    ax.set_xlabel(r"$\theta$ [deg]")
    ax.set_ylabel(r"$(\Delta\sigma_{yy} - \Delta\sigma_{xx})\, r^2 / (R^2 \alpha^* p_0)$")
    ax.set_title(r"collapse ($r$ in $L_0$): $\mu_m$ = %s, $\varepsilon_{yy}$ = %s%s"
                 % (fmt(s.get("mu")), fmt(s.get("eps_yy")),
                    ", %d realisations" % ens["realisations"] if ens else ""))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7, ncol=2)
    return [(centres, p, h) for p, h in zip(profiles, sems)]


def plot_collapse(summary, out=None):
    """Fig. 7 of a summary (its path, or the loaded dict with out given)."""
    s = load_summary(summary)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    draw_collapse(ax, s, summary if not isinstance(summary, dict) else "summary")
    fig.tight_layout()
    out = out or default_out(summary, "-collapse.png")
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    return [out]


def harmonics_figure(summaries, labels=(), signed=False, interval=None):
    """The figure of plot_harmonics (summaries: paths or loaded dicts). With
    signed and interval (68 or 95), each pooled summary's bars carry its
    bootstrap interval of a_k and b_k at that level."""
    if labels and len(labels) != len(summaries):
        raise SystemExit("%d labels for %d summaries" % (len(labels), len(summaries)))
    runs = []
    for i, path in enumerate(summaries):
        s = load_summary(path)
        name = "summary %d" % (i + 1) if isinstance(path, dict) else path
        try:
            fo, c = s["fourier"], nan_list(s["harmonics"])
        except (KeyError, TypeError) as e:
            raise SystemExit("%s: not an 'eshelby analyze' summary (%s)" % (name, e))
        label = labels[i] if labels else (
            r"$\mu_m$ = %s, $\varepsilon_{yy}$ = %s" % (fmt(s.get("mu")), fmt(s.get("eps_yy")))
            if s.get("mu") is not None else os.path.basename(stem(name, ".json")))
        ens = ensemble_of(s) if signed and interval else None
        cis = [None, None, None]
        if ens:
            for col, key in ((2, "a"), (3, "b")):
                cis[col - 1] = np.array([bootstrap_ends(ci, interval)
                                         for ci in ens["bootstrap"][key]], dtype=float)
        runs.append((label, c, nan_list(fo["a"]), nan_list(fo["b"]), cis))
    k = np.arange(1, KMAX + 1)
    w = 0.8 / len(runs)
    panels = [("$c_k$", 1)] if not signed else [("$a_k$ (sin)", 2), ("$b_k$ (cos)", 3)]
    fig, axes = plt.subplots(len(panels), 1, figsize=(7, 3.6 * len(panels)), squeeze=False)
    for ax, (name, col) in zip(axes[:, 0], panels):
        for i, run in enumerate(runs):
            ax.bar(k - 0.4 + w * (i + 0.5), run[col], width=w, label=run[0])
            ci = run[4][col - 1]
            if ci is not None:
                draw_intervals(ax, k - 0.4 + w * (i + 0.5), ci[:, 0], ci[:, 1], "k")
        ax.axhline(0.0, color="0.4", lw=0.6)
        ax.set_xticks(k)
        ax.set_xlabel("harmonic $k$")
        ax.set_ylabel(name)
        ax.grid(True, axis="y", alpha=0.3)
        ax.legend(fontsize=8)
    bars = any(run[4][1] is not None for run in runs)
    axes[0, 0].set_title("harmonics of the fit (per $\\alpha^* p_0$)" + (
        "; pooled: bootstrap %d%% intervals" % interval if bars else ""))
    fig.tight_layout()
    return fig


def plot_harmonics(summaries, out=None, labels=(), signed=False, interval=None):
    fig = harmonics_figure(summaries, labels, signed, interval)
    out = out or default_out(summaries[0], "-harmonics.png")
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    return [out]


def plot_theory(exx=None, eyy=None, out=None):
    """One panel per (exx, eyy) pair, default the paper's."""
    exx = exx or [0.3, 0.7]
    eyy = eyy or [-0.7, -0.3]
    if len(exx) != len(eyy):
        raise SystemExit("give as many --eyy as --exx (%d, %d)" % (len(exx), len(eyy)))
    n = len(exx)
    fig, axes = plt.subplots(1, n, figsize=(4.5 * n, 5.2), subplot_kw={"projection": "polar"},
                             squeeze=False)
    t = np.linspace(0.0, 360.0, 1441)
    for ax, ex, ey in zip(axes[0], exx, eyy):
        f = theory_f(t, ex, ey)
        pos, neg = np.where(f >= 0, f, np.nan), np.where(f < 0, -f, np.nan)
        ax.plot(np.radians(t), pos, "-", color="red", lw=1.8, label="f > 0")
        ax.plot(np.radians(t), neg, "--", color="blue", lw=1.4, label="f < 0 (|f|)")
        c = (ex + ey) / (4.0 * (ey - ex)) if ey != ex else np.nan
        te = 0.5 * np.degrees(np.arccos(c)) if abs(c) <= 1 else np.nan
        if np.isfinite(te):
            rmax = float(np.nanmax(np.abs(f)))
            for q in (te, 180 - te, 180 + te, 360 - te):
                ax.plot([0, np.radians(q)], [0, rmax], color="0.5", lw=0.6)
        ax.set_title(r"$e^*_{xx}$ = %g, $e^*_{yy}$ = %g" "\n" r"$\theta_E$ = %s deg"
                     % (ex, ey, fmt(te, "%.2f")), fontsize=10, pad=14)
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=2, fontsize=8)
    fig.subplots_adjust(left=0.06, right=0.94, top=0.8, bottom=0.1, wspace=0.35)
    out = out or "eshelby-theory.png"
    fig.savefig(out, dpi=DPI)
    plt.close(fig)
    return [out]


def map_command(a):
    if a.odd:
        if len(a.responses) % 2:
            raise SystemExit("map --odd: the responses come in pairs (a response, then its "
                             "reverse); %d given" % len(a.responses))
        a.responses = list(zip(a.responses[0::2], a.responses[1::2]))
    if not a.mean:
        if a.cell is not None:
            raise SystemExit("map: --cell needs --mean")
        return plot_map(a.responses, a.out, a.label, a.cmap == "diverging", a.limit)
    if len(a.label) > 1:
        raise SystemExit("map --mean: one label for its one panel (got %d)" % len(a.label))
    return plot_ensemble_map(a.responses, a.out, a.label[0] if a.label else None,
                             a.cmap == "diverging", a.limit, a.cell)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter,
                                 epilog="\n".join(__doc__.split("\n")[2:]))
    sub = ap.add_subparsers(dest="cmd", metavar="COMMAND")
    sub.required = True
    p = sub.add_parser("map", help="grains shaded by dsigma_yy - dsigma_xx (Fig. 6)")
    p.add_argument("responses", nargs="+", metavar="RESPONSE.h5")
    p.add_argument("-o", "--out", metavar="OUT.png")
    p.add_argument("--label", nargs="+", action="extend", default=[], metavar="L",
                   help="a title for each response's panel")
    p.add_argument("--cmap", choices=("grey", "diverging"), default="grey")
    p.add_argument("--limit", type=float, metavar="P0",
                   help="colour limit +-P0 [p0] (default: the 98th percentile of |value|), "
                   "to draw several maps on one scale")
    p.add_argument("--mean", action="store_true",
                   help="one map, the ensemble mean of the responses (realisations)")
    p.add_argument("--cell", type=float, metavar="L0",
                   help="--mean: the side of a cell (default 4 mean grain radii)")
    p.add_argument("--odd", action="store_true",
                   help="the responses are pairs (sigma*, -sigma*), each drawn as its odd part")
    p.set_defaults(func=map_command)
    p = sub.add_parser("collapse", help="f(theta) per radial class and the fit (Fig. 7)")
    p.add_argument("summary", metavar="SUMMARY.json")
    p.add_argument("-o", "--out", metavar="OUT.png")
    p.set_defaults(func=lambda a: plot_collapse(a.summary, a.out))
    p = sub.add_parser("harmonics", help="harmonic amplitudes of the fits (Fig. 9)")
    p.add_argument("summaries", nargs="+", metavar="SUMMARY.json")
    p.add_argument("-o", "--out", metavar="OUT.png")
    p.add_argument("--label", nargs="+", action="extend", default=[], metavar="L")
    p.add_argument("--signed", action="store_true", help="a_k and b_k instead of c_k")
    p.add_argument("--interval", type=int, choices=(68, 95),
                   help="with --signed: the pooled summaries' bootstrap intervals as error bars")
    p.set_defaults(func=lambda a: plot_harmonics(a.summaries, a.out, a.label, a.signed,
                                                 a.interval))
    p = sub.add_parser("theory", help="polar plot of the theory's f(theta) (Fig. 5)")
    p.add_argument("--exx", type=float, nargs="+", action="extend", metavar="E",
                   help="e*_xx of each panel (default 0.3 0.7)")
    p.add_argument("--eyy", type=float, nargs="+", action="extend", metavar="E",
                   help="e*_yy of each panel (default -0.7 -0.3)")
    p.add_argument("-o", "--out", metavar="OUT.png")
    p.set_defaults(func=lambda a: plot_theory(a.exx, a.eyy, a.out))
    args = ap.parse_args(argv)
    for path in args.func(args):
        print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
