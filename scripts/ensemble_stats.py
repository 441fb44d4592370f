#!/usr/bin/python3
"""Statistical comparison of two ensembles of responses, bin by bin.

  ensemble_stats.py A.json B.json [--scale-a S] [--scale-b S] [--unpaired]
                    [--flips 4096] [-o OUT.json]

A.json and B.json are summaries of `eshelby analyze` on several files (their
`realisations` records, each with its own band-fit bin means `fit_values`, and
their `ensemble` block). The question asked: do S_a g_A and S_b g_B have the
same ensemble mean in every angular bin of the band fit? For instance
linearity (alpha* = 1e-3 against 1e-2), reversal (sigma* against -sigma*), or
the twins against the static response: the band-fit values are divided by
their own file's alpha* (eshelby analyze), so a linear response compares at
S_a = S_b = 1; other scales test a response off by a factor.

Paired (the default; the two summaries pool the same snapshots in the same
order, as the campaign writes them): per bin, the realisations' differences
d_j = S_a a_j - S_b b_j, their mean and its standard error give a Student t
of n - 1 degrees of freedom (n the realisations filling the bin in both); a
bin whose differences are all round-off (1e-12 of the values) counts z = 0.
Unpaired (--unpaired): Welch's t from the two ensembles' per-bin means and
standard errors. Each t is turned into the normal deviate z of the same
two-sided probability, so that every bin weighs as one degree of freedom
whatever its n; chi2 = sum z^2 over the bins compared, its degrees of freedom
their number, and the p-value P(chi2_dof >= chi2).

The chi2 treats the bins as independent. Neighbouring bins of one response
are correlated (the field is smooth on the scale of a bin), which leaves the
mean of chi2 / dof at 1 under the hypothesis but widens its spread: with a
noise smooth over six bins, 22% of p-values fall below 0.05 instead of 5%
(tests/test_ensemble_stats.py). The paired test therefore also gives the
sign-flip p-value (sign_flip: exact whatever the correlation, from all 2^n
patterns of signs of the realisations' differences, or --flips of them drawn
from seed 1 when there are more); that is the one to assert on.
A test robust to a heavy-tailed floor (a few realisations far from the rest):
each realisation's amplitude along a reference profile (amplitude, e.g. a
twin's profile along the static response of its own snapshot), then the exact
sign test of the median amplitude (sign_test), which uses only how many lie
above and below.
tests/test_ensemble_stats.py checks the special functions against tables and
the p-values' calibration on synthetic ensembles.
"""
import argparse
import json
import math
import os
import random
import statistics
import sys

# ---- special functions ------------------------------------------------------

_EPS = 1e-15
_TINY = 1e-300


def _nonzero(v):
    """v, or a tiny number in its place: the modified Lentz method's guard."""
    return _TINY if abs(v) < _TINY else v


def _gamma_series(a, x):
    """P(a, x) by its series (x < a + 1)."""
    term = total = 1.0 / a
    k = a
    for _ in range(10000):
        k += 1.0
        term *= x / k
        total += term
        if abs(term) < abs(total) * _EPS:
            break
    return total * math.exp(-x + a * math.log(x) - math.lgamma(a))


def _gamma_fraction(a, x):
    """Q(a, x) by its continued fraction (x >= a + 1), modified Lentz."""
    b = x + 1.0 - a
    c = 1.0 / _TINY
    d = 1.0 / b
    h = d
    for i in range(1, 10000):
        an = -i * (i - a)
        b += 2.0
        d = 1.0 / _nonzero(an * d + b)
        c = _nonzero(b + an / c)
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < _EPS:
            break
    return math.exp(-x + a * math.log(x) - math.lgamma(a)) * h


def chi2_sf(x, dof):
    """P(chi2 with dof degrees of freedom >= x)."""
    if x <= 0.0:
        return 1.0
    if math.isinf(x):
        return 0.0
    a, y = 0.5 * dof, 0.5 * x
    return 1.0 - _gamma_series(a, y) if y < a + 1.0 else _gamma_fraction(a, y)


def _beta_fraction(a, b, x):
    """The continued fraction of the incomplete beta function, modified Lentz."""
    qab, qap, qam = a + b, a + 1.0, a - 1.0
    c, d = 1.0, 1.0 / _nonzero(1.0 - qab * x / qap)
    h = d
    for m in range(1, 10000):
        m2 = 2 * m
        aa = m * (b - m) * x / ((qam + m2) * (a + m2))
        d = 1.0 / _nonzero(1.0 + aa * d)
        c = _nonzero(1.0 + aa / c)
        h *= d * c
        aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2))
        d = 1.0 / _nonzero(1.0 + aa * d)
        c = _nonzero(1.0 + aa / c)
        delta = d * c
        h *= delta
        if abs(delta - 1.0) < _EPS:
            break
    return h


def betainc(a, b, x):
    """The regularised incomplete beta function I_x(a, b)."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    front = math.exp(math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b) + a * math.log(x) +
                     b * math.log1p(-x))
    if x < (a + 1.0) / (a + b + 2.0):
        return front * _beta_fraction(a, b, x) / a
    return 1.0 - front * _beta_fraction(b, a, 1.0 - x) / b


def t_sf(t, dof):
    """P(T >= t) for Student's t with dof degrees of freedom (real dof > 0)."""
    tail = 0.5 * betainc(0.5 * dof, 0.5, dof / (dof + t * t))
    return tail if t >= 0.0 else 1.0 - tail


def z_of_t(t, dof):
    """The normal deviate with the two-sided probability of |t|, sign kept."""
    p = max(2.0 * t_sf(abs(t), dof), _TINY)
    if p >= 1.0:
        return 0.0
    return math.copysign(-statistics.NormalDist().inv_cdf(0.5 * p), t)


def t_quantile(q, dof):
    """The t with P(T <= t) = q for Student's t with dof degrees of freedom
    (0 < q < 1), by bisection on t_sf to 1e-12 relative."""
    if not 0.0 < q < 1.0:
        raise ValueError("a quantile needs 0 < q < 1 (got %g)" % q)
    if q < 0.5:
        return -t_quantile(1.0 - q, dof)
    lo, hi = 0.0, 1.0
    while t_sf(hi, dof) > 1.0 - q:
        lo, hi = hi, 2.0 * hi
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if t_sf(mid, dof) > 1.0 - q:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-12 * hi:
            break
    return 0.5 * (lo + hi)


def t_interval(values, confidence):
    """(mean, standard error, low, high): the two-sided Student-t interval of
    the mean of values (two or more independent realisations) at the given
    confidence, e.g. 0.95."""
    v = [x for x in values if _finite(x)]
    if len(v) < 2:
        raise ValueError("an interval needs two or more finite values (got %d)" % len(v))
    m, se = statistics.fmean(v), statistics.stdev(v) / math.sqrt(len(v))
    h = t_quantile(0.5 + 0.5 * confidence, len(v) - 1) * se
    return m, se, m - h, m + h


# ---- comparisons ------------------------------------------------------------


_ROUNDOFF = 1e-12  # relative: differences this small are round-off


def _finite(v):
    return v is not None and math.isfinite(v)


def _result(zs, bins, kind):
    chi2 = sum(z * z for z in zs)
    dof = len(zs)
    return {"test": kind, "bins": bins, "dof": dof, "chi2": chi2,
            "chi2_per_dof": chi2 / dof if dof else float("nan"),
            "p_value": chi2_sf(chi2, dof) if dof else float("nan"), "z": zs}


def paired(a, b, scale_a=1.0, scale_b=1.0):
    """Bin-by-bin paired comparison of the summaries a and b (dicts). Raises
    ValueError unless both pool the same number of files with the same bins."""
    ra, rb = a.get("realisations") or [], b.get("realisations") or []
    if len(ra) != len(rb) or len(ra) < 2:
        raise ValueError("a paired comparison needs the same number of realisations, two or "
                         "more, in both (%d and %d)" % (len(ra), len(rb)))
    nb = len(ra[0]["fit_values"])
    if any(len(r["fit_values"]) != nb for r in ra + rb):
        raise ValueError("the realisations' band fits have different bins")
    zs, bins = [], []
    for i in range(nb):
        d = [scale_a * x["fit_values"][i] - scale_b * y["fit_values"][i] for x, y in zip(ra, rb)
             if _finite(x["fit_values"][i]) and _finite(y["fit_values"][i])]
        if len(d) < 2:
            continue
        m, sd = statistics.fmean(d), statistics.stdev(d)
        # differences of round-off size (10 x 0.1 x g against g) are none
        size = max(max(abs(scale_a * x["fit_values"][i]), abs(scale_b * y["fit_values"][i]))
                   for x, y in zip(ra, rb)
                   if _finite(x["fit_values"][i]) and _finite(y["fit_values"][i]))
        if abs(m) <= _ROUNDOFF * size and sd <= _ROUNDOFF * size:
            z = 0.0
        elif sd == 0.0:
            z = math.copysign(math.inf, m)
        else:
            z = z_of_t(m / (sd / math.sqrt(len(d))), len(d) - 1)
        zs.append(z)
        bins.append(i)
    return _result(zs, bins, "paired")


def sign_flip(a, b, scale_a=1.0, scale_b=1.0, flips=4096, seed=1):
    """The paired test's randomisation p-value, exact whatever the bins'
    correlation. Under the hypothesis each realisation's difference vector
    d_j = S_a a_j - S_b b_j is as likely as -d_j, so every pattern of signs
    s_j gives an equally likely T(s) = sum over bins of t^2 (t: the bin's
    paired Student t of the s_j d_j). p = the fraction of patterns with T(s) >=
    T(observed): all 2^n of them when 2^n <= flips, else the observed one and
    flips - 1 drawn at random from seed. Only bins finite in every
    realisation enter; a bin whose differences are all round-off is left out.
    Returns {"p_value", "patterns", "exhaustive", "bins", "T"}; its smallest
    possible p-value is 2 / 2^n (the pattern and its negative give one T)."""
    ra, rb = a.get("realisations") or [], b.get("realisations") or []
    if len(ra) != len(rb) or len(ra) < 2:
        raise ValueError("a paired comparison needs the same number of realisations, two or "
                         "more, in both (%d and %d)" % (len(ra), len(rb)))
    n = len(ra)
    cols, bins = [], []
    for i in range(len(ra[0]["fit_values"])):
        if not all(_finite(x["fit_values"][i]) and _finite(y["fit_values"][i]) for x, y in zip(ra, rb)):
            continue
        d = [scale_a * x["fit_values"][i] - scale_b * y["fit_values"][i] for x, y in zip(ra, rb)]
        size = max(max(abs(scale_a * x["fit_values"][i]), abs(scale_b * y["fit_values"][i]))
                   for x, y in zip(ra, rb))
        if max(abs(v) for v in d) <= _ROUNDOFF * size:
            continue
        cols.append(d)
        bins.append(i)
    # t^2 = (n - 1) u / (1 - u), u = (sum s_j d_j)^2 / (n sum d_j^2): the sum of
    # squares does not change with the signs
    q = [n * sum(v * v for v in d) for d in cols]

    def stat(signs):
        total = 0.0
        for d, qq in zip(cols, q):
            s1 = sum(sg * v for sg, v in zip(signs, d))
            u = s1 * s1 / qq
            total += (n - 1) * u / (1.0 - u) if u < 1.0 - 1e-15 else 1e300
        return total
    observed = stat([1.0] * n)
    exhaustive = 2 ** n <= flips
    if exhaustive:
        patterns = [[-1.0 if (m >> j) & 1 else 1.0 for j in range(n)] for m in range(2 ** n)]
    else:
        rnd = random.Random(seed)
        patterns = [[1.0] * n] + [[rnd.choice((-1.0, 1.0)) for _ in range(n)] for _ in range(flips - 1)]
    # T ties to round-off (the pattern and its negative) count as at least T
    hits = sum(stat(sg) >= observed * (1.0 - 1e-12) for sg in patterns)
    return {"p_value": hits / len(patterns), "patterns": len(patterns), "exhaustive": exhaustive,
            "bins": bins, "T": observed}


def amplitude(values, reference):
    """The least-squares amplitude A of values along reference, bin by bin:
    sum v r / sum r^2 over the bins finite in both (values = A x reference
    gives A exactly). Raises ValueError when no bin is finite in both or the
    reference is zero there."""
    pairs = [(v, r) for v, r in zip(values, reference) if _finite(v) and _finite(r)]
    rr = sum(r * r for _, r in pairs)
    if not pairs or rr == 0.0:
        raise ValueError("no bin where both profiles are finite and the reference is not zero")
    return sum(v * r for v, r in pairs) / rr


def sign_test(values, centre):
    """The exact two-sided sign test of the median of values (independent
    realisations) against centre: with n_above of them above and n_below
    below (equal ones left out, n = n_above + n_below), p = min(1, 2 P(X <=
    min(n_above, n_below))) for X binomial(n, 1/2). It assumes only that the
    values are independent, whatever their law's tails. Returns {"p_value",
    "above", "below"}; its smallest possible p-value is 2 / 2^n."""
    v = [x for x in values if _finite(x)]
    above, below = sum(x > centre for x in v), sum(x < centre for x in v)
    n = above + below
    tail = sum(math.comb(n, i) for i in range(min(above, below) + 1)) / 2.0 ** n
    return {"p_value": min(1.0, 2.0 * tail), "above": above, "below": below}


def unpaired(a, b, scale_a=1.0, scale_b=1.0):
    """Bin-by-bin Welch comparison of the ensemble blocks of a and b."""
    ea, eb = a.get("ensemble"), b.get("ensemble")
    if not ea or not eb:
        raise ValueError("both summaries need an ensemble block (two files or more)")
    fa, fb = ea["band_fit"], eb["band_fit"]
    if len(fa["mean"]) != len(fb["mean"]):
        raise ValueError("the ensembles' band fits have different bins")
    zs, bins = [], []
    for i in range(len(fa["mean"])):
        ma, sa, na = fa["mean"][i], fa["sem"][i], fa["n"][i]
        mb, sb, nbi = fb["mean"][i], fb["sem"][i], fb["n"][i]
        if not all(_finite(v) for v in (ma, sa, mb, sb)) or na < 2 or nbi < 2:
            continue
        va, vb = (scale_a * sa) ** 2, (scale_b * sb) ** 2
        m = scale_a * ma - scale_b * mb
        if va + vb == 0.0:
            z = 0.0 if m == 0.0 else math.copysign(math.inf, m)
        else:
            welch = (va + vb) ** 2 / (va * va / (na - 1) + vb * vb / (nbi - 1))
            z = z_of_t(m / math.sqrt(va + vb), welch)
        zs.append(z)
        bins.append(i)
    return _result(zs, bins, "unpaired")


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--scale-a", type=float, default=1.0)
    ap.add_argument("--scale-b", type=float, default=1.0)
    ap.add_argument("--unpaired", action="store_true")
    ap.add_argument("--flips", type=int, default=4096)
    ap.add_argument("-o", "--output")
    o = ap.parse_args(argv)
    try:
        with open(o.a) as f:
            a = json.load(f)
        with open(o.b) as f:
            b = json.load(f)
        r = (unpaired if o.unpaired else paired)(a, b, o.scale_a, o.scale_b)
        if not o.unpaired:
            f = sign_flip(a, b, o.scale_a, o.scale_b, max(o.flips, 2))
            r.update({"p_sign_flip": f["p_value"], "patterns": f["patterns"]})
    except (OSError, ValueError) as e:
        print("ensemble_stats.py: %s" % e, file=sys.stderr)
        return 2
    except KeyError as e:
        print("ensemble_stats.py: %s or %s lacks %s: not a summary of pooled files by this "
              "version of eshelby analyze" % (o.a, o.b, e), file=sys.stderr)
        return 2
    r.update({"a": o.a, "b": o.b, "scale_a": o.scale_a, "scale_b": o.scale_b})
    print("%s: %s x %g against %s x %g over %d bins: chi2/dof %.3f, p %.3g%s"
          % (r["test"], o.a, o.scale_a, o.b, o.scale_b, r["dof"], r["chi2_per_dof"], r["p_value"],
             "; sign-flip p %.3g (%d patterns)" % (r["p_sign_flip"], r["patterns"]) if "patterns" in r else ""))
    if o.output:
        with open(o.output + ".tmp", "w") as f:
            json.dump(r, f, indent=1)
        os.replace(o.output + ".tmp", o.output)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
