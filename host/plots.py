"""Figures in the spirit of the paper's Figs. 4, 6, 7 and 8 (matplotlib, Agg backend, PNG).

Orientation angles are drawn continuous: the desired angle unwrapped, the actual one as desired minus the wrapped
error, so alpha near +-pi does not jump across the plot. Every figure is written to a temporary file first and
moved into place (os.replace): an interrupted run leaves no half-written PNG.
"""
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from rmc.files import replacing  # noqa: E402
from rmc.sim.metrics import norms, pose_error  # noqa: E402

LAW_STYLE = {"resolved": dict(color="tab:red", lw=1.2, label="resolved (eq. 6)"),
             "pinv": dict(color="tab:blue", lw=1.0, ls="--", label="pseudo-inverse (eq. 5)"),
             "dls": dict(color="tab:green", lw=1.0, ls="-.", label="damped LS (eq. 5, DLS)")}
DESIRED = dict(color="k", lw=0.8, ls=":", label="desired")
ANGLE_NAMES = ("alpha", "beta", "gamma")
POS_NAMES = ("x", "y", "z")


def save(fig, path):
    """Write the figure as PNG atomically (rmc/files.py: a temporary file in the same directory, then renamed)."""
    try:
        with replacing(path) as tmp:
            fig.savefig(tmp, dpi=110, format="png")
    finally:
        plt.close(fig)
    return pathlib.Path(path)


def _continuous(result):
    """Desired and actual pose with the angles made continuous around the desired ones."""
    d = result.rho_d.copy()
    d[:, 3:] = np.unwrap(d[:, 3:], axis=0)
    a = d - pose_error(result.rho_d, result.rho)
    return d, a


def _stride(result, n=2000):
    return max(1, len(result.t) // n)


def run_figure(results, path, title=""):
    """One trajectory, one or more laws: 3-D path, x/y/z and alpha/beta/gamma trends, error norms."""
    laws = list(results)
    first = results[laws[0]]
    s = _stride(first)
    fig = plt.figure(figsize=(14, 8))
    ax = fig.add_subplot(2, 4, 1, projection="3d")
    d, _ = _continuous(first)
    ax.plot(d[::s, 0], d[::s, 1], d[::s, 2], **DESIRED)
    for law in laws:
        r = results[law]
        ax.plot(r.rho[::s, 0], r.rho[::s, 1], r.rho[::s, 2], **LAW_STYLE.get(law, {}))
    ax.set_xlabel("x (m)"), ax.set_ylabel("y (m)"), ax.set_zlabel("z (m)")
    ax.set_title("end-effector path")
    ax.legend(fontsize=7, loc="upper left")
    for j in range(3):
        a = fig.add_subplot(2, 4, 2 + j)
        a.plot(first.t[::s], d[::s, j], **DESIRED)
        for law in laws:
            r = results[law]
            a.plot(r.t[::s], _continuous(r)[1][::s, j], **LAW_STYLE.get(law, {}))
        a.set_title(f"{POS_NAMES[j]} (m)"), a.set_xlabel("t (s)")
    for j in range(3):
        a = fig.add_subplot(2, 4, 6 + j)
        a.plot(first.t[::s], d[::s, 3 + j], **DESIRED)
        for law in laws:
            r = results[law]
            a.plot(r.t[::s], _continuous(r)[1][::s, 3 + j], **LAW_STYLE.get(law, {}))
        a.set_title(f"{ANGLE_NAMES[j]} (rad)"), a.set_xlabel("t (s)")
    a = fig.add_subplot(2, 4, 5)
    for law in laws:
        r = results[law]
        p, _ = norms(pose_error(r.rho_d, r.rho))
        a.semilogy(r.t[::s], np.maximum(p[::s], 1e-4), **LAW_STYLE.get(law, {}))
    a.set_title("position error norm (mm)"), a.set_xlabel("t (s)")
    fig.suptitle(title)
    fig.tight_layout()
    return save(fig, path)


def paths_figure(runs, path):
    """Fig. 4 / 6 style: the four shapes in 3-D, desired and actual for each law. runs[shape][law] = SimResult."""
    fig = plt.figure(figsize=(12, 10))
    for k, shape in enumerate(runs):
        ax = fig.add_subplot(2, 2, k + 1, projection="3d")
        laws = runs[shape]
        first = next(iter(laws.values()))
        s = _stride(first)
        ax.plot(first.rho_d[::s, 0], first.rho_d[::s, 1], first.rho_d[::s, 2], **DESIRED)
        for law, r in laws.items():
            ax.plot(r.rho[::s, 0], r.rho[::s, 1], r.rho[::s, 2], **LAW_STYLE.get(law, {}))
        ax.set_title(f"{shape}")
        ax.set_xlabel("x (m)"), ax.set_ylabel("y (m)"), ax.set_zlabel("z (m)")
        if k == 0:
            ax.legend(fontsize=8, loc="upper left")
    fig.suptitle("Desired and actual end-effector paths (cf. paper Fig. 4)")
    fig.tight_layout()
    return save(fig, path)


def trends_figure(runs, path, angles=False):
    """Fig. 6 (positions) or Fig. 7 (orientations): time trends, one row per shape, one column per axis."""
    names = ANGLE_NAMES if angles else POS_NAMES
    off = 3 if angles else 0
    unit = "rad" if angles else "m"
    fig, axes = plt.subplots(len(runs), 3, figsize=(13, 2.6 * len(runs)), squeeze=False)
    for i, shape in enumerate(runs):
        laws = runs[shape]
        first = next(iter(laws.values()))
        s = _stride(first)
        d, _ = _continuous(first)
        for j in range(3):
            a = axes[i][j]
            a.plot(first.t[::s], d[::s, off + j], **DESIRED)
            for law, r in laws.items():
                a.plot(r.t[::s], _continuous(r)[1][::s, off + j], **LAW_STYLE.get(law, {}))
            a.set_title(f"{shape}: {names[j]} ({unit})", fontsize=9)
            if i == len(runs) - 1:
                a.set_xlabel("t (s)")
    axes[0][0].legend(fontsize=7)
    which = "orientations (cf. paper Fig. 7)" if angles else "positions (cf. paper Fig. 6)"
    fig.suptitle(f"Desired and actual end-effector {which}")
    fig.tight_layout()
    return save(fig, path)


def sweep_figure(runs, path, title="", unstable=()):
    """Fig. 8 style: position and orientation error norms over time for each gain. runs[gain] = SimResult;
    gains in `unstable` are drawn dashed and labelled so."""
    fig, (a, b) = plt.subplots(1, 2, figsize=(12, 4.5))
    cmap = plt.get_cmap("viridis")
    for k, (gain, r) in enumerate(runs.items()):
        s = _stride(r)
        p, o = norms(pose_error(r.rho_d, r.rho))
        style = dict(color=cmap(k / max(1, len(runs) - 1)), lw=1, ls="--" if gain in unstable else "-",
                     label=f"gain {gain:g}" + (" (unstable)" if gain in unstable else ""))
        a.semilogy(r.t[::s], np.maximum(p[::s], 1e-4), **style)
        b.semilogy(r.t[::s], np.maximum(o[::s], 1e-7), **style)
    a.set_title("position error norm (mm)"), a.set_xlabel("t (s)")
    b.set_title("orientation error norm (rad)"), b.set_xlabel("t (s)")
    a.legend(fontsize=8)
    fig.suptitle(title or "Gain sensitivity (cf. paper Fig. 8)")
    fig.tight_layout()
    return save(fig, path)


def sweep_intervals_figure(sweep, path, title=""):
    """Monte-Carlo gain sweep: mean position and orientation RMS per gain with 95 % intervals; gains with
    unstable runs marked with a red x and their count."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    gains = [r["gain"] for r in sweep["rows"]]
    for ax, key, label in ((axes[0], "pos_rms_mm", "position RMS (mm)"),
                           (axes[1], "orient_rms_rad", "orientation RMS (rad)")):
        for r in sweep["rows"]:
            d = r[key]
            if d["mean"] is not None:
                lo, hi = d["ci95"] if d["ci95"] else (d["mean"], d["mean"])
                ax.errorbar([r["gain"]], [d["mean"]], yerr=[[d["mean"] - lo], [hi - d["mean"]]], fmt="o",
                            color="tab:blue", capsize=4)
            if r["unstable_runs"]:
                y = d["mean"] if d["mean"] is not None else ax.get_ylim()[1]
                ax.plot([r["gain"]], [y], "x", color="tab:red", ms=12, mew=2)
                ax.annotate(f"{r['unstable_runs']}/{r['runs']} unstable", (r["gain"], y), fontsize=7,
                            color="tab:red", textcoords="offset points", xytext=(4, 6))
        if key == "pos_rms_mm" and sweep.get("best_gain_pos") is not None:
            ax.axvline(sweep["best_gain_pos"], color="0.6", lw=0.8, ls=":")
        ax.set_xlabel("gain k1 (1/s)"), ax.set_title(label + ", mean and 95 % interval"), ax.set_xticks(gains)
    fig.suptitle(title or "Gain sweep, Monte-Carlo")
    fig.tight_layout()
    return save(fig, path)


def errors_figure(runs, path):
    """Position and orientation error norms (eq. 25) over time, one column per shape, both laws."""
    fig, axes = plt.subplots(2, len(runs), figsize=(4 * len(runs), 6), squeeze=False)
    for j, shape in enumerate(runs):
        for law, r in runs[shape].items():
            s = _stride(r)
            p, o = norms(pose_error(r.rho_d, r.rho))
            axes[0][j].semilogy(r.t[::s], np.maximum(p[::s], 1e-4), **LAW_STYLE.get(law, {}))
            axes[1][j].semilogy(r.t[::s], np.maximum(o[::s], 1e-7), **LAW_STYLE.get(law, {}))
        axes[0][j].set_title(f"{shape}: position error (mm)", fontsize=9)
        axes[1][j].set_title(f"{shape}: orientation error (rad)", fontsize=9)
        axes[1][j].set_xlabel("t (s)")
    axes[0][0].legend(fontsize=7)
    fig.suptitle("End-effector error norms (eq. 25), default disturbance")
    fig.tight_layout()
    return save(fig, path)
