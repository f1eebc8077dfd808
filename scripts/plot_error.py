#!/usr/bin/env python3
"""Plots `glint bench error` rows: error against CPU time and against samples per pixel, log-log, one line per
estimator and sampler, with the least-squares slope of each in the legend. Usage:
    plot_error.py ROWS.csv OUT.png [--title TEXT] [--metric relmse|mse]
"""
import argparse
import csv
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def slope(xs, ys):
    pts = [(math.log(x), math.log(y)) for x, y in zip(xs, ys) if x > 0 and y > 0]
    if len(pts) < 2:
        return float("nan")
    n = len(pts)
    sx = sum(p[0] for p in pts)
    sy = sum(p[1] for p in pts)
    sxx = sum(p[0] * p[0] for p in pts)
    sxy = sum(p[0] * p[1] for p in pts)
    d = n * sxx - sx * sx
    return (n * sxy - sx * sy) / d if d else float("nan")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("rows")
    ap.add_argument("out")
    ap.add_argument("--title", default="")
    ap.add_argument("--metric", default="relmse", choices=["relmse", "mse"])
    a = ap.parse_args()
    series = {}
    with open(a.rows, newline="") as f:
        for r in csv.DictReader(f):
            key = f"{r['integrator']} {r['sampler']}"
            threshold = float(r.get("noise_threshold") or 0)
            if threshold > 0:
                key += f" adaptive {threshold:g}"
            s = series.setdefault(key, {"spp": [], "seconds": [], "mse": [], "relmse": []})
            for k in ("seconds", "mse", "relmse"):
                s[k].append(float(r[k]))
            s["spp"].append(float(r.get("mean_spp") or r["spp"]))
    if not series:
        raise SystemExit(f"plot_error.py: {a.rows} has no rows")
    fig, (ax_t, ax_n) = plt.subplots(1, 2, figsize=(12, 5))
    for key, s in sorted(series.items()):
        y = s[a.metric]
        ax_t.loglog(s["seconds"], y, "o-", label=f"{key} (slope {slope(s['seconds'], y):.2f})")
        ax_n.loglog(s["spp"], y, "o-", label=f"{key} (slope {slope(s['spp'], y):.2f})")
    label = "relMSE (epsilon 0.01)" if a.metric == "relmse" else "MSE"
    for ax, xl in ((ax_t, "CPU seconds"), (ax_n, "samples per pixel (mean)")):
        ax.set_xlabel(xl)
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        if a.metric == "relmse":
            ax.axhline(0.01, color="grey", lw=0.8, ls="--")
    ax_t.set_title(f"{label} against time")
    ax_n.set_title(f"{label} against samples")
    if a.title:
        fig.suptitle(a.title)
    fig.tight_layout()
    fig.savefig(a.out, dpi=100)


if __name__ == "__main__":
    main()
