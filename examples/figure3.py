#!/usr/bin/env python3
"""The paper's Figure 3 (a, d) from Python: the mean yield of 24 Lily robots
building the chain and the cross of 6 in the microscopic model (pair mode,
p_rev 0.01), RGS (S_max 2) against the extended Linchpin, 100 runs each.

    PYTHONPATH=build/default/python python3 examples/figure3.py            # figure3.png
    PYTHONPATH=build/default/python python3 examples/figure3.py --runs 10 --steps 20000 --out /tmp

The same runs as `flotilla sim deploy/scenarios/paper_chain.textproto` (and
paper_cross): a seed gives the same numbers here as there.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")  # files, not windows: this runs on servers and in CI
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import flotilla  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
PANELS = [("(a) chain", "chain6"), ("(d) cross", "cross6")]
RULESETS = [("rgs", "RGS (S_max 2)", "tab:blue"), ("linchpin", "Linchpin", "tab:orange")]


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=100)
    p.add_argument("--steps", type=int, default=100_000)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("."),
                   help="a folder for figure3.png, or the figure's own file name (.png, .svg, .pdf)")
    a = p.parse_args()

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    for ax, (title, name) in zip(axes, PANELS):
        target = flotilla.Target.load(ROOT / "deploy" / "targets" / f"{name}.textproto")
        for algo, label, colour in RULESETS:
            sim = flotilla.simulate(flotilla.synthesize(target, algo=algo, smax=2), modules=24, runs=a.runs,
                                    steps=a.steps, mode="pair", p_rev=0.01, seed=a.seed, sample_every=500)
            lo, hi = np.percentile(sim.yields, [10, 90], axis=0)
            ax.fill_between(sim.steps, lo, hi, color=colour, alpha=0.15, linewidth=0)
            ax.plot(sim.steps, sim.mean_yield(), color=colour, label=label)
            at = min(45_000, a.steps) // 500
            print(f"{name} {label}: mean yield {sim.mean_yield()[at]:.2f} at {sim.steps[at]:,} encounters, "
                  f"{sim.mean_yield()[-1]:.2f} at the end; {100 * sim.reached_max_fraction():.0f} % of runs at "
                  f"{sim.max_yield}")
        ax.set(title=title, xlabel="encounters", ylim=(0, sim.max_yield + 0.2))
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("mean yield (10-90 % of runs shaded)")
    axes[0].legend(loc="lower right")
    fig.suptitle(f"24 Lily robots, pair mode, {a.runs} runs each")
    fig.tight_layout()
    where = a.out if a.out.suffix in (".png", ".svg", ".pdf") else a.out / "figure3.png"
    where.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(where, dpi=120)
    print(f"wrote {where}")


if __name__ == "__main__":
    main()
