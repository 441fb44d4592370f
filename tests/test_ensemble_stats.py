#!/usr/bin/python3
"""scripts/ensemble_stats.py: the special functions and the bin-by-bin tests.

  /usr/bin/python3 tests/test_ensemble_stats.py

1. chi2_sf and t_sf against closed forms and tables (relative 1e-9): chi2
   with 2, 10 and 72 degrees of freedom against the Poisson sum, with 1
   against erfc, its 0.95 quantile for 1 giving 0.05; t's 0.975 quantiles for
   3 and 10 degrees giving 0.025, t with 1 and 2 against their closed forms;
   z_of_t with many degrees of freedom is t itself (1e-5 at 1e6 dof);
   t_quantile against tables (0.975 of 3 and 10 dof, 0.9995 of 7) and the
   Cauchy law, and t_interval of 1, 2, 3 at 95% (2 +- 4.3027 / sqrt 3).
2. Calibration under the hypothesis. 400 synthetic pairs of ensembles (seeds
   1..400, all kept) of K = 8 realisations over 72 bins: a shared field per
   realisation (its packing, sd 1, common to A and B) plus each run's own noise
   (sd 0.3), the same means in A and B. The paired p-values are uniform: the
   fraction below 0.05 lies in [0.02, 0.085] (20 expected, binomial sd 4.4:
   8 to 34 of 400), and their Kolmogorov distance from the uniform law is below
   0.082 (its 1% critical value at n = 400). The same for the unpaired test on
   the same data with A's means shifted by nothing but with independent fields
   (A and B from separate packings).
3. Power. A's mean moved by 0.3 (one noise sd, a third of the packing sd) in
   every bin: the paired p-value is below 1e-6 in every one of 20 pairs.
2b. The sign-flip test where the bins are correlated (each run's noise a smooth
   field of harmonics 1 to 6): of 200 pairs under the hypothesis (seeds
   1..200, K = 8, all 256 patterns), the fraction with p <= 0.05 lies in
   [0.015, 0.095] (binomial: 10 expected, sd 3.1); means 0.3 apart give the
   smallest p, 2/256; B against itself p = 1 with no bin left; 100 drawn
   patterns when 2^K exceeds flips.
4. Scaling: A = 10 B exactly, compared with scale_a = 1/10, gives chi2 = 0 and
   p = 1; B against -B with scale_b = -1 the same; B against B + 1 everywhere
   gives p = 0 (an exact offset, infinitely many standard errors).
5. Bad input: different counts of realisations raise ValueError.
"""
import math
import os
import random
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "scripts"))

import ensemble_stats as es  # noqa: E402
from checklist import FAILS, check  # noqa: E402

NB, K = 72, 8


def rel(a, b):
    return abs(a - b) / abs(b)


def summary(rows):
    """A summary dict as `eshelby analyze` writes for pooled files: the
    realisations' fit_values and the ensemble block's per-bin statistics."""
    k = len(rows)
    mean = [sum(r[i] for r in rows) / k for i in range(NB)]
    sem = [math.sqrt(sum((r[i] - mean[i]) ** 2 for r in rows) / (k - 1)) / math.sqrt(k)
           for i in range(NB)]
    return {"realisations": [{"fit_values": list(r)} for r in rows],
            "ensemble": {"band_fit": {"mean": mean, "sem": sem, "n": [k] * NB}}}


def pair(seed, shift=0.0, shared=True):
    rnd = random.Random(seed)
    truth = [math.cos(4.0 * math.radians(5.0 * i + 2.5)) for i in range(NB)]
    a, b = [], []
    for _ in range(K):
        field = [rnd.gauss(0.0, 1.0) for _ in range(NB)]
        other = field if shared else [rnd.gauss(0.0, 1.0) for _ in range(NB)]
        a.append([t + shift + f + rnd.gauss(0.0, 0.3) for t, f in zip(truth, field)])
        b.append([t + f + rnd.gauss(0.0, 0.3) for t, f in zip(truth, other)])
    return summary(a), summary(b)


def smooth_pair(seed, shift=0.0):
    """Like pair(), with each run's own noise a smooth random field of sd
    about 0.3, so that neighbouring bins are correlated."""
    rnd = random.Random(seed)
    truth = [math.cos(4.0 * math.radians(5.0 * i + 2.5)) for i in range(NB)]

    def field(sd):
        modes = [(k, rnd.uniform(0.0, 2 * math.pi), rnd.gauss(0.0, sd / math.sqrt(3.0))) for k in range(1, 7)]
        return [sum(c * math.cos(k * math.radians(5.0 * i + 2.5) + ph) for k, ph, c in modes) for i in range(NB)]
    a, b = [], []
    for _ in range(K):
        shared = field(1.0)
        a.append([t + shift + f + g for t, f, g in zip(truth, shared, field(0.3))])
        b.append([t + f + g for t, f, g in zip(truth, shared, field(0.3))])
    return summary(a), summary(b)


def ks_uniform(ps):
    ps = sorted(ps)
    n = len(ps)
    return max(max((i + 1) / n - p, p - i / n) for i, p in enumerate(ps))


def main():
    # 1. special functions, against closed forms and tables
    def poisson_tail(x, dof):  # chi2 with even dof: e^{-x/2} sum_{j < dof/2} (x/2)^j / j!
        return math.exp(-x / 2) * sum((x / 2) ** j / math.factorial(j) for j in range(dof // 2))
    worst = max(rel(es.chi2_sf(x, d), poisson_tail(x, d))
                for d in (2, 10, 72) for x in (0.1, 1.0, 5.0, 18.307038053275146, 50.0, 92.8, 150.0))
    check(worst < 1e-9, "chi2_sf, even dof 2, 10, 72 against the Poisson sum: worst relative %.2e"
          % worst)
    worst = max(rel(es.chi2_sf(x, 1), math.erfc(math.sqrt(x / 2))) for x in (0.01, 1.0, 3.841458820694124, 10.0, 30.0))
    check(worst < 1e-9, "chi2_sf, 1 dof against erfc: worst relative %.2e" % worst)
    check(rel(es.chi2_sf(3.841458820694124, 1), 0.05) < 1e-9, "chi2 0.95 quantile of 1 dof: %.12g"
          % es.chi2_sf(3.841458820694124, 1))
    for t, dof in ((3.182446305284263, 3), (2.228138851986274, 10)):
        v = es.t_sf(t, dof)
        check(rel(v, 0.025) < 1e-9, "t_sf(%g, %d) = %.12g (0.025)" % (t, dof, v))
    worst = max(max(rel(es.t_sf(t, 1), 0.5 - math.atan(t) / math.pi),
                    rel(es.t_sf(t, 2), 0.5 - t / (2.0 * math.sqrt(2.0 + t * t))))
                for t in (-3.0, -0.5, 0.3, 1.0, 4.0, 20.0))
    check(worst < 1e-9, "t_sf, 1 and 2 dof against their closed forms: worst relative %.2e" % worst)
    # t quantiles from tables (0.975 of 3 and 10 dof, 0.9995 of 7) and t with 1
    # dof (the Cauchy law) in closed form; the interval of 1, 2, 3 at 95%
    for q, dof, want in ((0.975, 3, 3.182446305284263), (0.975, 10, 2.228138851986274),
                         (0.9995, 7, 5.407882520753), (0.025, 3, -3.182446305284263),
                         (0.9, 1, math.tan(math.pi * 0.4))):
        v = es.t_quantile(q, dof)
        check(rel(v, want) < 1e-9, "t_quantile(%g, %d) = %.12g (%.12g)" % (q, dof, v, want))
    m, se, lo, hi = es.t_interval([1.0, 2.0, 3.0], 0.95)
    check(m == 2.0 and rel(se, 1 / math.sqrt(3)) < 1e-12 and rel(hi - m, 4.302652729911275 / math.sqrt(3)) < 1e-9
          and rel(m - lo, hi - m) < 1e-12, "t_interval of 1, 2, 3 at 95%%: %.12g .. %.12g" % (lo, hi))
    check(abs(es.z_of_t(2.0, 1e6) - 2.0) < 1e-5 and abs(es.z_of_t(-1.0, 1e6) + 1.0) < 1e-5,
          "z_of_t with 1e6 dof: %.8f %.8f" % (es.z_of_t(2.0, 1e6), es.z_of_t(-1.0, 1e6)))

    # 2. calibration under the hypothesis
    for kind, shared, test in (("paired", True, es.paired), ("unpaired", False, es.unpaired)):
        ps = [test(*pair(seed, 0.0, shared))["p_value"] for seed in range(1, 401)]
        low = sum(p < 0.05 for p in ps) / len(ps)
        d = ks_uniform(ps)
        check(0.02 <= low <= 0.085, "%s, same means: %.3f of 400 p-values below 0.05 "
              "(0.02 .. 0.085)" % (kind, low))
        check(d < 0.082, "%s, same means: Kolmogorov distance %.3f from uniform (< 0.082)"
              % (kind, d))

    # 2b. the sign-flip test where bins are correlated: each run's noise a
    # smooth field (harmonics 1..6 of random phase, about six bins wide) that
    # the bin-by-bin chi2 cannot see as one; all 2^8 sign patterns
    flip_p, chi_p = [], []
    for seed in range(1, 201):
        a, b = smooth_pair(seed)
        flip_p.append(es.sign_flip(a, b)["p_value"])
        chi_p.append(es.paired(a, b)["p_value"])
    low = sum(p <= 0.05 for p in flip_p) / len(flip_p)
    check(0.015 <= low <= 0.095, "sign flip, correlated bins, same means: %.3f of 200 p-values at most "
          "0.05 (0.015 .. 0.095; the parametric chi2's: %.3f)" % (low, sum(p <= 0.05 for p in chi_p) / 200))
    r = es.sign_flip(*smooth_pair(500, 0.3))
    check(r["exhaustive"] and r["patterns"] == 256 and abs(r["p_value"] - 2 / 256) < 1e-15,
          "sign flip, means 0.3 apart: p %.4g, the smallest of 256 patterns (2 / 256)" % r["p_value"])
    r = es.sign_flip(b, b)
    check(r["p_value"] == 1.0 and not r["bins"], "sign flip, B against B: p %g, no bin left" % r["p_value"])
    r = es.sign_flip(*pair(9), flips=100)
    check(not r["exhaustive"] and r["patterns"] == 100 and 0.0 < r["p_value"] <= 1.0,
          "sign flip, 2^8 patterns over flips = 100: 100 drawn, p %g" % r["p_value"])

    # 3. power
    worst = max(es.paired(*pair(1000 + s, 0.3))["p_value"] for s in range(20))
    check(worst < 1e-6, "paired, means 0.3 apart: largest p of 20 pairs %.3g (< 1e-6)" % worst)

    # 4. scaling and exact cases
    _, b = pair(7)
    a10 = summary([[10.0 * v for v in r["fit_values"]] for r in b["realisations"]])
    r = es.paired(a10, b, scale_a=0.1)
    check(r["chi2"] == 0.0 and r["p_value"] == 1.0 and r["dof"] == NB,
          "10 B against B, scale_a 1/10: chi2 %g, p %g over %d bins" % (r["chi2"], r["p_value"],
                                                                        r["dof"]))
    neg = summary([[-v for v in r_["fit_values"]] for r_ in b["realisations"]])
    r = es.paired(b, neg, scale_b=-1.0)
    check(r["chi2"] == 0.0 and r["p_value"] == 1.0, "B against -B, scale_b -1: chi2 %g, p %g"
          % (r["chi2"], r["p_value"]))
    plus = summary([[v + 1.0 for v in r_["fit_values"]] for r_ in b["realisations"]])
    r = es.paired(plus, b)
    check(r["p_value"] == 0.0, "B + 1 against B: p %g" % r["p_value"])

    # 4b. the amplitude along a reference and the sign test of its median
    ref = [math.cos(4 * math.radians(5 * i)) for i in range(72)]
    vals = [1.3 * x for x in ref]
    vals[3], ref[5] = None, float("nan")
    v = es.amplitude(vals, ref)
    check(rel(v, 1.3) < 1e-14, "amplitude of 1.3 x the reference, two bins missing: %.15g" % v)
    try:
        es.amplitude([1.0, None], [None, 2.0])
        check(False, "an amplitude without a common bin accepted")
    except ValueError as e:
        check("no bin" in str(e), "an amplitude without a common bin refused: %s" % e)
    # closed forms: 8 of 10 above, 2 x (1 + 10 + 45) / 1024; 12 of 12 above,
    # 2 / 4096; equal values left out; 5 above and 5 below, 1
    for values, centre, want in (([2.0] * 8 + [0.0] * 2, 1.0, 112 / 1024), ([5.0] * 12, 1.0, 2 / 4096),
                                 ([5.0] * 12 + [1.0] * 3, 1.0, 2 / 4096), ([0.0] * 5 + [2.0] * 5, 1.0, 1.0)):
        r = es.sign_test(values, centre)
        check(r["p_value"] == want, "sign test, %d above and %d below %g: p %.6g (%.6g)"
              % (r["above"], r["below"], centre, r["p_value"], want))
    # calibration and power on Cauchy values (no mean, no variance): 400 sets of
    # 24 about median 1, at most 5% below 0.05 (the test is exact and discrete,
    # so below); 100 sets about median 3 with a scale of 0.2 (10 scales above:
    # each value above 1 with probability 0.968, 21 or more of 24 above with
    # 0.9935) rejected at p <= 0.001
    rnd = random.Random(3)

    def cauchy(m, s, n):
        return [m + s * math.tan(math.pi * (rnd.random() - 0.5)) for _ in range(n)]
    low = sum(es.sign_test(cauchy(1.0, 0.2, 24), 1.0)["p_value"] <= 0.05 for _ in range(400)) / 400
    check(0.01 <= low <= 0.05, "sign test, Cauchy values about the median tested: %.3f of 400 p-values "
          "at most 0.05 (0.01 .. 0.05)" % low)
    seen = sum(es.sign_test(cauchy(3.0, 0.2, 24), 1.0)["p_value"] <= 0.001 for _ in range(100))
    check(seen >= 95, "sign test, Cauchy values 10 scales above the median tested: %d of 100 rejected at "
          "p <= 0.001 (95 or more)" % seen)

    # 5. bad input
    try:
        es.paired(pair(3)[0], summary(b["realisations"] and
                                      [x["fit_values"] for x in b["realisations"][:3]]))
        check(False, "different realisation counts accepted")
    except ValueError as e:
        check("same number" in str(e), "different counts refused: %s" % e)

    print("%d check(s) failed" % len(FAILS) if FAILS else "all checks passed")
    return 1 if FAILS else 0


if __name__ == "__main__":
    sys.exit(main())
