#!/usr/bin/env python3
"""Plots `protok bench-lights --json` output: frame time against light count, one line
per strategy (log-log). Usage: plot_lights.py many_lights.jsonl out.png"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    src, out = sys.argv[1], sys.argv[2]
    rows = [json.loads(l) for l in open(src) if l.strip()]
    runs = [r for r in rows if r.get("name") == "many_lights"]
    switch = next((r for r in rows if r.get("name") == "variant_switch"), None)
    fig, ax = plt.subplots(figsize=(7, 4.2), dpi=110)
    labels = {
        "uber": "übershader variants",
        "dynamic": "dynamic branching",
        "multipass": "multi-pass (one pass per light)",
        "deferred": "deferred shading",
    }
    for s in ["uber", "dynamic", "multipass", "deferred"]:
        pts = sorted((r["lights"], r["median_ms"]) for r in runs if r["strategy"] == s)
        if pts:
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", label=labels[s])
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("lights")
    ax.set_ylabel("ms per frame (median)")
    r0 = runs[0] if runs else {}
    title = f"many_lights scene, {r0.get('width')}x{r0.get('height')}, {r0.get('threads')} threads"
    if switch:
        title += f"\n{switch['variants_compiled']} übershader variants; a variant switch costs {switch['us_per_switch']:.2f} µs"
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(out)


if __name__ == "__main__":
    main()
