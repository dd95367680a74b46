#!/usr/bin/env python3
"""Update-rule propagation delay from Python: 24 robots at the agent level
build the Lily chain with RGS (S_max 2) over a lossy link whose per-hop
delay is swept, under the plain and the locked protocol; plotted are the
time to the target and the faults against the delay.

    PYTHONPATH=build/default/python python3 examples/delay_sweep.py       # delay_sweep.png
    PYTHONPATH=build/default/python python3 examples/delay_sweep.py --runs 4 --delays 0,1 --out /tmp

The robots, the link and the ruleset are
deploy/scenarios/delay_chain.textproto's, so a value here is `flotilla sim
deploy/scenarios/delay_chain.textproto --link-delay D --runs N` (and
`--protocol locked`).
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import flotilla  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "deploy" / "scenarios" / "delay_chain.textproto"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=50)
    p.add_argument("--delays", default="0,0.1,0.5,1,2", help="per-hop delays (s), comma-separated")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", type=pathlib.Path, default=pathlib.Path("."),
                   help="a folder for delay_sweep.png, or the figure's own file name (.png, .svg, .pdf)")
    a = p.parse_args()
    delays = [float(d) for d in a.delays.split(",")]

    fig, (time_ax, abort_ax, fault_ax) = plt.subplots(1, 3, figsize=(14, 4))
    for protocol, colour in (("plain", "tab:red"), ("locked", "tab:green")):
        median, q10, q90, aborted, stale, wrong, reached = [], [], [], [], [], [], []
        for d in delays:
            sim = flotilla.simulate(scenario=SCENARIO, runs=a.runs, seed=a.seed, link_delay=d, protocol=protocol)
            t = sim.max_yield_time[~np.isnan(sim.max_yield_time)]
            median.append(np.median(t) if len(t) else np.nan)
            q10.append(np.percentile(t, 10) if len(t) else np.nan)
            q90.append(np.percentile(t, 90) if len(t) else np.nan)
            aborted.append(sim.faults["aborted"].mean())
            stale.append(sim.faults["stale_firings"].mean())
            wrong.append(sim.faults["wrong_structures"].mean())
            reached.append(sim.reached_max_fraction())
            print(f"{protocol} delay {d:g} s: {100 * reached[-1]:.0f} % of runs at the target, median time "
                  f"{median[-1]:.0f} s, aborted {aborted[-1]:.1f} and stale-label firings {stale[-1]:.2f} a run")
        time_ax.fill_between(delays, q10, q90, color=colour, alpha=0.15, linewidth=0)
        time_ax.plot(delays, median, "o-", color=colour, label=f"{protocol}: median (10-90 % shaded)")
        abort_ax.plot(delays, aborted, "o-", color=colour, label=protocol)
        fault_ax.plot(delays, stale, "o-", color=colour, label=f"{protocol}: stale-label firings")
        fault_ax.plot(delays, wrong, "s--", color=colour, label=f"{protocol}: wrong structures")
    time_ax.set(xlabel="per-hop delay (s)", ylabel="simulated time to the maximum yield (s)")
    abort_ax.set(xlabel="per-hop delay (s)", ylabel="aborted transactions per run", yscale="log")
    fault_ax.set(xlabel="per-hop delay (s)", ylabel="faults per run")
    fault_ax.set_ylim(bottom=0)
    for ax in (time_ax, abort_ax, fault_ax):
        ax.grid(alpha=0.3)
        ax.legend(fontsize="small")
    fig.suptitle(f"chain of 6, 24 robots, RGS (S_max 2), lossy link, {a.runs} runs a point")
    fig.tight_layout()
    where = a.out if a.out.suffix in (".png", ".svg", ".pdf") else a.out / "delay_sweep.png"
    where.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(where, dpi=120)
    print(f"wrote {where}")


if __name__ == "__main__":
    main()
