#!/usr/bin/python3
"""The figures and the report of a study made by `eshelby run`.

  /usr/bin/python3 scripts/report.py OUT

OUT is the study's folder. Writes OUT/figures/ (the paper's Figs. 2, 3, 5, 6, 7,
8 and 9 as PNG), OUT/report.html (one self-contained page: the figures are
embedded), OUT/report.md (the same, with the figures as links) and
OUT/summary.json (every number of the report). Every number comes from the
JSON summaries of `eshelby analyze`, the states files and the biaxial time
series; none is typed in.
"""
import base64
import html
import json
import os
import sys
import time
from types import SimpleNamespace

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import plot_inclusion as pi  # noqa: E402
from plot_inclusion import plt, np, DPI, fmt  # noqa: E402

STATE_TITLES = {"beginning": "beginning", "max_density": "maximum density",
                "max_stress": "maximum stress"}
STATES = ("beginning", "max_density", "max_stress")


def load(out):
    with open(os.path.join(out, "study.json")) as f:
        study = json.load(f)
    runs = []
    for mu in study["frictions"]:
        tag = "mu%g" % mu
        with open(os.path.join(out, tag, "states.json")) as f:
            states = json.load(f)
        inc = {}
        for lab in study["labels"]:
            with open(os.path.join(out, tag, "inc-%s.json" % lab)) as f:
                inc[lab] = json.load(f)
        with pi.open_h5(os.path.join(out, tag, "biaxial.h5")) as f:
            o = f["observables"]
            series = {k: np.asarray(o[k]["value"][()]) for k in ("eps_yy", "eps_v", "sigma_yy")}
        runs.append({"mu": mu, "tag": tag, "states": states, "inc": inc, "series": series})
    return study, runs


def colours(n):
    cm = plt.get_cmap("viridis")
    return [cm(0.15 + 0.7 * k / max(1, n - 1)) for k in range(n)]


def fig_loading(runs, key, ylabel, title, path):
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    marks = {"beginning": "o", "max_density": "s", "max_stress": "^"}
    for run, c in zip(runs, colours(len(runs))):
        s = run["series"]
        y = s[key] * (100 if key == "eps_v" else 1)
        ax.plot(100 * s["eps_yy"], y, "-", color=c, lw=1.2, label=r"$\mu_m$ = %g" % run["mu"])
        for lab in STATES:
            p = run["states"]["picks"][lab]
            v = p[key] * (100 if key == "eps_v" else 1)
            ax.plot(100 * p["snapshot_eps_yy"], v, marks[lab], color=c, mfc="white", ms=6)
    for lab in STATES:
        ax.plot([], [], marks[lab], color="0.3", mfc="white", label=STATE_TITLES[lab])
    ax.set_xlabel(r"$\varepsilon_{yy}$ [%] (compression positive)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def fig_maps(out, runs, study, path):
    rows = sorted(runs, key=lambda r: -r["mu"])  # the paper's order: largest friction on top
    fig, axes = plt.subplots(len(rows), 3, figsize=(10.5, 3.6 * len(rows)), squeeze=False)
    for i, run in enumerate(rows):
        for j, lab in enumerate(STATES):
            ax = axes[i, j]
            d, at = pi.read_response(os.path.join(out, run["tag"], "inc-%s.h5" % lab))
            _, lim = pi.draw_map(ax, d, at)
            ax.set_xticks([])
            ax.set_yticks([])
            s = run["inc"][lab]
            ax.set_xlabel(r"$\varepsilon_{yy}$ = %.3f%%   (limits $\pm$%.2g $p_0$)"
                          % (100 * s["eps_yy"], lim), fontsize=8)
            if i == 0:
                ax.set_title(STATE_TITLES[lab], fontsize=10)
            if j == 0:
                ax.set_ylabel(r"$\mu_m$ = %g" % run["mu"], fontsize=10)
    fig.suptitle(r"$\Delta\sigma_{yy} - \Delta\sigma_{xx}$ (dark: increase, white: decrease), "
                 r"N = %d, $\alpha^*$ = %g" % (study["n"], runs[0]["inc"]["beginning"]["alpha"]),
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)  # nine maps of every grain: a lighter file
    plt.close(fig)


def fig_angles(runs, path):
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for run, c in zip(runs, colours(len(runs))):
        pts = sorted((s["eps_yy"], s["band_angle_mean_deg"], s["band_angle_sem_deg"])
                     for s in run["inc"].values() if s.get("band_angle_mean_deg") is not None)
        if pts:
            e, m, err = (np.array(v, dtype=float) for v in zip(*pts))
            ax.errorbar(100 * e, m, yerr=err, fmt="o-", color=c, ms=4, capsize=3,
                        label=r"$\mu_m$ = %g" % run["mu"])
    ax.axhline(45.0, color="0.3", lw=0.8, ls="--")
    ax.set_xlabel(r"$\varepsilon_{yy}$ [%]")
    ax.set_ylabel("band angle [deg] (mean of four, standard error)")
    ax.set_title("angle of the diagonal bands")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)


def figures(out, study, runs):
    fd = os.path.join(out, "figures")
    os.makedirs(fd, exist_ok=True)
    figs = []

    def add(name, caption):
        figs.append((os.path.join("figures", name), caption))
        return os.path.join(fd, name)

    fig_loading(runs, "sigma_yy", r"$\sigma_{yy} / p_0$", "stress-strain (Fig. 2)",
                add("fig2-stress.png", "Fig. 2: the axial stress (top wall) against eps_yy, "
                    "with the three states marked."))
    fig_loading(runs, "eps_v", r"$\varepsilon_v = \varepsilon_{xx} + \varepsilon_{yy}$ [%]",
                "volumetric strain (Fig. 3; compaction positive)",
                add("fig3-volume.png", "Fig. 3: the volumetric strain (compaction positive; "
                    "the maximum density is its maximum)."))
    pi.cmd_theory(SimpleNamespace(exx=None, eyy=None, out=add(
        "fig5-theory.png", "Fig. 5: the theory's f(theta) for a compressive and a dilating "
        "eigenstrain.")))
    fig_maps(out, runs, study, add("fig6-maps.png", "Fig. 6: the response "
             "dsigma_yy - dsigma_xx at the three states, one row per friction."))
    mid = runs[len(runs) // 2]
    pi.cmd_collapse(SimpleNamespace(
        summary=os.path.join(out, mid["tag"], "inc-beginning.json"),
        out=add("fig7-collapse.png", "Fig. 7: the 1/r^2 collapse at the beginning, mu = %g."
                % mid["mu"])))
    fig_angles(runs, add("fig8-angles.png", "Fig. 8: the band angle against eps_yy, one curve "
                         "per friction; the dashed line is 45 degrees."))
    pi.cmd_harmonics(SimpleNamespace(
        summaries=[os.path.join(out, r["tag"], "inc-beginning.json") for r in runs],
        label=[r"$\mu_m$ = %g" % r["mu"] for r in runs], signed=False,
        out=add("fig9-harmonics.png", "Fig. 9: the harmonic amplitudes c_k at the beginning, "
                "per friction.")))
    return figs


def numbers(out, study, runs):
    first = runs[0]["inc"]["beginning"]
    with open(os.path.join(out, "config.ini")) as f:
        config = f.read()
    res = {"name": study["name"], "n": study["n"], "eshelby_version": first.get("eshelby_version"),
           "git": first.get("git"), "config": config, "frictions": []}
    for run in runs:
        st = run["states"]
        rows = []
        for lab in study["labels"]:
            s, p = run["inc"][lab], st["picks"].get(lab, {})
            rows.append({"state": lab, "eps_yy": s["eps_yy"],
                         "band_angles_deg": s["band_angles_deg"],
                         "band_angle_mean_deg": s["band_angle_mean_deg"],
                         "band_angle_sem_deg": s["band_angle_sem_deg"],
                         "harmonics": s["harmonics"], "b4": s["b4"], "b4_over_D": s["b4_over_D"],
                         "sliding_fraction": p.get("sliding_fraction"),
                         "coordination": p.get("coordination"), "sigma_yy": p.get("sigma_yy")})
        res["frictions"].append({"mu": run["mu"], "peak_sigma_yy": st["peak_sigma_yy"],
                                 "eps_yy_at_peak": st["eps_yy_at_peak"],
                                 "max_eps_v": st["max_eps_v"],
                                 "eps_yy_at_max_eps_v": st["eps_yy_at_max_eps_v"],
                                 "states": rows})
    return res


def f(v, spec="%.3g"):
    return fmt(v, spec)


def tables(res):
    """Markdown tables: one per friction, plus the peak stresses."""
    lines = ["| mu | peak sigma_yy / p0 | at eps_yy | max eps_v (density) | at eps_yy |",
             "|---|---|---|---|---|"]
    for fr in res["frictions"]:
        lines.append("| %g | %s | %s%% | %s%% | %s%% |" % (
            fr["mu"], f(fr["peak_sigma_yy"], "%.3f"), f(100 * fr["eps_yy_at_peak"], "%.3f"),
            f(100 * fr["max_eps_v"], "%.3f"), f(100 * fr["eps_yy_at_max_eps_v"], "%.3f")))
    out = [("Peak stress and maximum density per friction", lines)]
    for fr in res["frictions"]:
        t = ["| state | eps_yy | band angles [deg] | mean +- s.e. | b4 | c_1..c_8 (per alpha* p0) "
             "| b4 / D | sliding | Z |", "|---|---|---|---|---|---|---|---|---|"]
        for r in sorted(fr["states"], key=lambda r: r["eps_yy"]):
            t.append("| %s | %s%% | %s | %s +- %s | %s | %s | %s | %s | %s |" % (
                STATE_TITLES.get(r["state"], r["state"]), f(100 * r["eps_yy"], "%.4f"),
                ", ".join(f(a, "%.1f") for a in r["band_angles_deg"]),
                f(r["band_angle_mean_deg"], "%.1f"), f(r["band_angle_sem_deg"], "%.1f"),
                f(r["b4"], "%.3f"), " ".join(f(c, "%.2f") for c in r["harmonics"]),
                f(r["b4_over_D"], "%.3f"), f(r["sliding_fraction"], "%.3f"),
                f(r["coordination"], "%.3f")))
        out.append(("mu = %g" % fr["mu"], t))
    return out


def md_table_to_html(lines):
    rows = [l.strip("|").split("|") for l in lines if not set(l) <= set("|-")]
    h = ["<table>", "<tr>" + "".join("<th>%s</th>" % html.escape(c.strip()) for c in rows[0]) + "</tr>"]
    for r in rows[1:]:
        h.append("<tr>" + "".join("<td>%s</td>" % html.escape(c.strip()) for c in r) + "</tr>")
    return "\n".join(h + ["</table>"])


def write(out, study, figs, res):
    when = time.strftime("%Y-%m-%d %H:%M")
    intro = ("Study **%s**: N = %d grains, frictions %s; the inclusion at the three states "
             "of each biaxial test and at %d more strains for the band-angle curve. "
             "Written by `eshelby run` (eshelby %s, git %s) on %s from the JSON summaries in "
             "this folder; the configuration of every stage is config.ini, and summary.json "
             "holds it with every number below." % (
                 study["name"], study["n"], ", ".join("%g" % m for m in study["frictions"]),
                 len(study["labels"]) - 3, res["eshelby_version"], res["git"], when))
    md = ["# %s" % study["name"], "", intro, ""]
    for title, t in tables(res):
        md += ["## " + title, ""] + t + [""]
    md += ["## Figures", ""]
    for p, cap in figs:
        md += ["![%s](%s)" % (cap, p), "", cap, ""]
    with open(os.path.join(out, "report.md"), "w") as fo:
        fo.write("\n".join(md))
    h = ["<!DOCTYPE html>", "<html><head><meta charset='utf-8'><title>%s</title>" % html.escape(study["name"]),
         "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}"
         "table{border-collapse:collapse;font-size:13px;margin-bottom:1em}"
         "td,th{border:1px solid #bbb;padding:2px 6px;text-align:right}img{max-width:100%}</style>",
         "</head><body>", "<h1>%s</h1>" % html.escape(study["name"]),
         "<p>%s</p>" % html.escape(intro).replace("**", "")]
    for title, t in tables(res):
        h += ["<h2>%s</h2>" % html.escape(title), md_table_to_html(t)]
    h.append("<h2>Figures</h2>")
    for p, cap in figs:
        with open(os.path.join(out, p), "rb") as fi:
            data = base64.b64encode(fi.read()).decode()
        h += ["<figure><img src='data:image/png;base64,%s' alt='%s'>" % (data, html.escape(cap)),
              "<figcaption>%s</figcaption></figure>" % html.escape(cap)]
    h.append("</body></html>")
    with open(os.path.join(out, "report.html"), "w") as fo:
        fo.write("\n".join(h))
    res["figures"] = [p for p, _ in figs]
    with open(os.path.join(out, "summary.json"), "w") as fo:
        json.dump(res, fo, indent=1)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    out = argv[0]
    study, runs = load(out)
    figs = figures(out, study, runs)
    write(out, study, figs, numbers(out, study, runs))
    print(os.path.join(out, "report.html"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
