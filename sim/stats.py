"""Statistics over Monte-Carlo runs: mean, sample standard deviation, the 95 % confidence interval of the mean by
Student's t, and the paired comparison of two sets of runs on the same seeds.

The t quantile is computed here (no scipy): the t density integrated by Simpson's rule and inverted by bisection,
to about 1e-9.
"""
import math

import numpy as np

LEVEL = 0.95


def t_density(x, df):
    c = math.exp(math.lgamma((df + 1) / 2) - math.lgamma(df / 2)) / math.sqrt(df * math.pi)
    return c * (1 + x * x / df) ** (-(df + 1) / 2)


def t_cdf(x, df, n=4000):
    """P(T <= x) for x >= 0: 1/2 plus the density's integral from 0 (Simpson's rule, n intervals)."""
    s = np.linspace(0.0, x, n + 1)
    f = t_density(s, df)
    return 0.5 + (x / n / 3) * (f[0] + f[-1] + 4 * f[1:-1:2].sum() + 2 * f[2:-1:2].sum())


def t_quantile(p, df):
    """The p quantile (p > 1/2) of Student's t with df degrees of freedom."""
    lo, hi = 0.0, 1.0
    while t_cdf(hi, df) < p:
        lo, hi = hi, 2 * hi
    for _ in range(60):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if t_cdf(mid, df) < p else (lo, mid)
    return (lo + hi) / 2


def describe(values, level=LEVEL):
    """{"mean", "std", "ci95", "n"} of finite values (None for what fewer than two values cannot give)."""
    x = np.asarray([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    n = len(x)
    if n == 0:
        return {"mean": None, "std": None, "ci95": None, "n": 0}
    mean = float(np.mean(x))
    if n < 2:
        return {"mean": mean, "std": None, "ci95": None, "n": 1}
    std = float(np.std(x, ddof=1))
    half = t_quantile(0.5 + level / 2, n - 1) * std / math.sqrt(n)
    return {"mean": mean, "std": std, "ci95": [mean - half, mean + half], "n": n}


def significant(d):
    """Does the interval of a difference exclude zero?"""
    return d["ci95"] is not None and (d["ci95"][0] > 0 or d["ci95"][1] < 0)


def paired(a, b, level=LEVEL):
    """The per-seed differences a - b (lists in seed order; None where a run does not count), described."""
    d = [x - y for x, y in zip(a, b) if x is not None and y is not None]
    out = describe(d, level)
    out["significant"] = significant(out)
    return out
