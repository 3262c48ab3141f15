"""The polynomial coefficients of codegen/runtime/rmc_f32_math.h: near-minimax fits of the absolute error by
Lawson's algorithm (iteratively reweighted least squares on a dense grid), printed rounded to float (%.9g).

    python -m bench.f32_kernel_fit

Each fit is of the part beyond the leading terms, in z = x^2, with the absolute-error weight of the whole:
sin r = r + r z S(z), cos r = 1 - z/2 + z^2 C(z) (|r| <= pi/4), atan t = t + t z A(z) (|t| <= tan(pi/8)),
asin x = x + x z P(z) (|x| <= 1/2); the reductions run a little past pi/4 and tan(pi/8), so the fits do too.
The header's stated bounds are what host/c/f32_math_check.c measures with the rounded coefficients, not these.
"""
import numpy as np

GRID = 40000


def lawson(target, weight, z, degree, iterations=400):
    """Coefficients of the polynomial p (degree) minimising max |weight (p(z) - target)|, and that maximum."""
    basis = np.vander(z, degree + 1, increasing=True) * weight[:, None]
    y = target * weight
    w = np.full(len(z), 1.0 / len(z))
    for _ in range(iterations):
        sw = np.sqrt(w)
        c, *_ = np.linalg.lstsq(basis * sw[:, None], y * sw, rcond=None)
        e = np.abs(basis @ c - y)
        w = w * e
        w /= w.sum()
    return c, float(np.max(np.abs(basis @ c - y)))


def fits():
    r = np.linspace(1e-5, np.pi / 4 * 1.001, GRID)
    t = np.linspace(1e-5, np.tan(np.pi / 8) * 1.002, GRID)
    x = np.linspace(1e-5, 0.5, GRID)
    zr, zt, zx = r * r, t * t, x * x
    return {
        "sin S": lawson((np.sin(r) - r) / (r * zr), r * zr, zr, 2),
        "cos C": lawson((np.cos(r) - 1 + zr / 2) / (zr * zr), zr * zr, zr, 2),
        "atan A": lawson((np.arctan(t) - t) / (t * zt), t * zt, zt, 3),
        "asin P": lawson((np.arcsin(x) - x) / (x * zx), x * zx, zx, 4),
    }


def main():
    for name, (c, err) in fits().items():
        print(f"{name}: " + ", ".join(f"{np.float32(v):.9g}" for v in c) + f"  (fit error {err:.2g})")


if __name__ == "__main__":
    main()
