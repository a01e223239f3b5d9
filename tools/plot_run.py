#!/usr/bin/python3
"""Figures of a run folder (telemetry.csv + result.json), like the paper's Figs. 4-7:
errors with the t_f line, sliding surfaces, joint-limit activations, evasion signals.

    tools/plot_run.py RUN_DIR [RUN_DIR ...]     writes RUN_DIR/figures/*.png
"""
import csv
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def load(run):
    path = os.path.join(run, "telemetry.csv")
    try:
        with open(path) as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        sys.exit(f"plot_run.py: {path}: {e.strerror}")
    if not rows:
        sys.exit(f"plot_run.py: {path}: no rows")
    cols = {k: [float(r[k]) for r in rows] for k in rows[0]}
    result = {}
    rpath = os.path.join(run, "result.json")
    if os.path.exists(rpath):
        with open(rpath) as f:
            result = json.load(f)
    return cols, result


def vline(ax, t_f, label=True):
    if t_f is not None:
        ax.axvline(t_f, color="tab:green", linestyle=":", linewidth=1.5, label="$t_f$" if label else None)


def plot(run):
    c, res = load(run)
    t = c["t"]
    t_f = res.get("t_f")
    name = res.get("scenario", os.path.basename(os.path.normpath(run)))
    if res.get("disturbance_observer_gain"):
        name += f" with the disturbance observer ({res['disturbance_observer_gain']:g} 1/s)"
    out = os.path.join(run, "figures")
    os.makedirs(out, exist_ok=True)
    written = []

    fig, axes = plt.subplots(2, 1, figsize=(7, 5.5), sharex=True)
    for a, col in zip("xyz", ("tab:blue", "tab:orange", "tab:purple")):
        axes[0].plot(t, c[f"ep_{a}"], color=col, label=f"$e_{{p,{a}}}$")
        axes[0].plot(t, c[f"epd_{a}"], color=col, linestyle="--", linewidth=0.8)
        axes[1].plot(t, c[f"eo_{a}"], color=col, label=f"$e_{{\\xi,{a}}}$")
        axes[1].plot(t, c[f"eod_{a}"], color=col, linestyle="--", linewidth=0.8)
    for ax in axes:
        vline(ax, t_f)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_ylabel("position error (m)")
    axes[1].set_ylabel("orientation error (71)")
    axes[1].set_xlabel("t (s)")
    axes[0].set_title(f"{name}: task errors (solid) and TBG profiles $e_d$ (dashed)")
    fig.tight_layout()
    written.append(os.path.join(out, "errors.png"))
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for a in "xyz":
        axes[0].plot(t, c[f"sp_{a}"], label=f"$s_{{p,{a}}}$")
        axes[1].plot(t, c[f"so_{a}"], label=f"$s_{{\\xi,{a}}}$")
    for ax in axes:
        vline(ax, t_f)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_ylabel("position")
    axes[1].set_ylabel("orientation")
    axes[1].set_xlabel("t (s)")
    axes[0].set_title(f"{name}: sliding variables $s = k_3 \\varepsilon + \\dot\\varepsilon$")
    fig.tight_layout()
    written.append(os.path.join(out, "sliding.png"))
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(7, 3))
    for j in range(1, 6):
        ax.plot(t, c[f"jl_f_{j}"], label=f"joint {j}")
    vline(ax, t_f)
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("activation f")
    ax.set_xlabel("t (s)")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper right", fontsize=8, ncol=5)
    ax.set_title(f"{name}: joint-limit activations")
    fig.tight_layout()
    written.append(os.path.join(out, "joint_limits.png"))
    fig.savefig(written[-1], dpi=110)
    plt.close(fig)

    points = [k[len("obs_u_"):] for k in c if k.startswith("obs_u_")]
    if points:
        fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
        for p in points:
            axes[0].plot(t, c[f"obs_u_{p}"], label=p)
            axes[1].plot(t, c[f"obs_f_{p}"], label=p)
        dist = [d if d >= 0 else float("nan") for d in c["min_obstacle_distance"]]
        ax2 = axes[1].twinx()
        ax2.plot(t, dist, color="black", linewidth=0.8, label="min distance (Bullet)")
        ax2.set_ylabel("distance (m)")
        for ax in axes:
            vline(ax, t_f)
            ax.grid(alpha=0.3)
            ax.legend(loc="upper right", fontsize=8)
        axes[0].set_ylabel("evasion input $u_c$")
        axes[1].set_ylabel("activation f")
        axes[1].set_xlabel("t (s)")
        axes[0].set_title(f"{name}: obstacle avoidance (68)-(69)")
        fig.tight_layout()
        written.append(os.path.join(out, "evasion.png"))
        fig.savefig(written[-1], dpi=110)
        plt.close(fig)
    return written


def main():
    if len(sys.argv) < 2 or sys.argv[1] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if len(sys.argv) >= 2 else 2
    for run in sys.argv[1:]:
        for w in plot(run):
            print(w)
    return 0


if __name__ == "__main__":
    sys.exit(main())
