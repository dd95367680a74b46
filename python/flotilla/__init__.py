"""flotilla: programmable stochastic self-assembly of Lily robots, from Python.

The same C++ libraries as the ``flotilla`` command line (not a
re-implementation), so that a seed gives the same numbers here as there::

    import flotilla
    chain = flotilla.Target.load("deploy/targets/chain6.textproto")
    rgs = flotilla.synthesize(chain, algo="rgs", smax=2)
    sim = flotilla.simulate(rgs, modules=24, runs=100, steps=100000, seed=1)
    sim.yields.mean(axis=0)      # the mean yield curve, at sim.steps
    agents = flotilla.simulate(rgs, level="agents", link_delay=0.5, runs=20)
    agents.times, agents.faults["aborted"]
    run = flotilla.Run("runs/demo")   # a run folder: its summary, history, recording as tables

Errors are ``flotilla.Error`` (a ValueError) with the command line's
messages, file:line:col for a bad file.
"""

import json
import sys

import numpy as np

from . import _flotilla
from ._tables import frame, maybe_frame, table
from .runs import History, Recording, Run, Study, load_history

__all__ = ["Error", "Target", "Ruleset", "Simulation", "synthesize", "simulate", "History", "Recording", "Run",
           "Study", "load_history", "frame"]

Error = _flotilla.Error
Target = _flotilla.Target


class Ruleset:
    """A ruleset with the target it builds: from ``synthesize`` or ``Ruleset.load``."""

    def __init__(self, native):
        self._native = native

    @staticmethod
    def load(path):
        """Reads a ruleset file (``flotilla synth -o``), checked as the command line checks it."""
        return Ruleset(_flotilla.Ruleset.load(str(path)))

    target = property(lambda self: self._native.target, doc="the target (a flotilla.Target)")
    name = property(lambda self: self._native.name, doc='as the command line names it, e.g. "rgs S_max 2"')
    algorithm = property(lambda self: self._native.algorithm)
    smax = property(lambda self: self._native.smax)
    connectors = property(lambda self: self._native.connectors)

    @property
    def rules(self):
        """Every rule: dicts of kind ("link", "update", "unlink"), reverse, lhs and rhs
        (pairs of (a, h) labels), p (None: the simulator's default) and text (the paper's notation)."""
        return self._native.rules()

    def analysis(self, modules=24):
        """What ``flotilla synth --format json`` prints: the rules, their counts, the build plan, the maximum yield of ``modules``."""
        return json.loads(self._native._analysis_json(modules))

    def check(self):
        """The synthesis invariants (``flotilla synth --check``): the violations, [] when it holds them all."""
        return self._native.check()

    def verify(self, modules=None, max_states=1_000_000, async_updates=False, protocol="plain"):
        """Exhaustive verification (``flotilla synth --verify``) of a swarm of ``modules`` (default twice the target):
        its "verify" JSON as a dict. ``async_updates=True`` delivers updates one at a time (``--async``);
        ``protocol="locked"`` verifies the locked protocol."""
        return json.loads(self._native._verify_json(modules, max_states, async_updates, protocol))

    def save(self, path):
        """Writes the ruleset file (as ``flotilla synth -o``), whole or not at all."""
        self._native.save(str(path))

    def __str__(self):
        return self._native._paper_text(24)

    def __repr__(self):
        return f"<flotilla.Ruleset {self.name} for {self.target.name}: {len(self.rules)} rules>"


def synthesize(target, algo="rgs", smax=2, root=0, flip=()):
    """Synthesizes a ruleset for ``target`` (a Target, or a target file's path) with
    "rgs" (the paper's two stages), "gs", "linchpin" or "singleton"."""
    if not isinstance(target, Target):
        target = Target.load(str(target))
    return Ruleset(_flotilla.synthesize(target, algo, smax, root, list(flip)))


class Simulation:
    """An ensemble: the microscopic model, or the agent level (robot controllers on virtual time).

    steps: the sampled steps, shape (samples,): encounters, or physics steps in the tank;
    yields: the yield of every run at each, shape (runs, samples), uint16 (flat after a run stopped);
    first_target_step, max_yield_step: per run, -1 where never reached;
    final_yield, links, unlinks, wrong_structures: per run;
    summary: what ``flotilla sim --format json`` prints of the same runs.

    The agent level adds: times, the simulated seconds of each sample, shape (runs, samples)
    (NaN after a run ended); first_target_time, max_yield_time, end_time: per run, seconds
    (NaN where never); faults: per run, a dict of arrays (aborted, stale_firings, wrong_structures,
    timeout_releases, lost_latches, bonds_lost, label_resets, messages, numerical_resets);
    run_index: which random stream (seed, i) each row drew from; histories: with
    ``history=True``, each run's History.
    """

    def __init__(self, raw):
        self.level = raw["level"]
        self.world = raw["world"]
        self.steps = raw["steps"]
        self.yields = raw["yields"]
        self.first_target_step = raw["first_target_step"]
        self.max_yield_step = raw["max_yield_step"]
        self.final_yield = raw["final_yield"]
        self.links = raw["links"]
        self.unlinks = raw["unlinks"]
        self.wrong_structures = raw["wrong_structures"]
        self.max_yield = raw["max_yield"]
        self.seed = raw["seed"]
        self.summary = json.loads(raw["summary_json"])
        agents = self.level == "agents"
        self.times = raw["times"] if agents else None
        self.first_target_time = raw["first_target_time"] if agents else None
        self.max_yield_time = raw["max_yield_time"] if agents else None
        self.end_time = raw["end_time"] if agents else None
        self.faults = raw["faults"] if agents else None
        self.run_index = raw["run_index"] if agents else np.arange(self.yields.shape[0], dtype=np.uint32)
        self.histories = [History(h) for h in raw["histories"]] if "histories" in raw else None

    @property
    def runs(self):
        return self.yields.shape[0]

    def mean_yield(self):
        """The mean yield at each sampled step."""
        return self.yields.mean(axis=0)

    def mean_time(self):
        """Agent level: the mean simulated time of each sample (over the runs still going)."""
        if self.times is None:
            raise ValueError("the microscopic model has no simulated time: its steps are encounters")
        return np.nanmean(self.times, axis=0) if self.runs else np.full(len(self.steps), np.nan)

    def reached_max_fraction(self):
        return float(np.mean(self.max_yield_step >= 0)) if self.runs else 0.0

    def per_run(self, as_frame=False):
        """One row a run: run, final_yield, first_target_step, max_yield_step, links, unlinks,
        wrong_structures, and at the agent level the times and every fault."""
        columns = {"run": self.run_index, "final_yield": self.final_yield,
                   "first_target_step": self.first_target_step, "max_yield_step": self.max_yield_step,
                   "links": self.links, "unlinks": self.unlinks, "wrong_structures": self.wrong_structures}
        if self.level == "agents":
            columns.update(first_target_time=self.first_target_time, max_yield_time=self.max_yield_time,
                           end_time=self.end_time)
            columns.update({k: v for k, v in self.faults.items() if k != "wrong_structures"})
        return maybe_frame(table(columns), as_frame)

    def __repr__(self):
        where = "" if self.level == "micro" else f" ({self.level}, {self.world})"
        return f"<flotilla.Simulation{where} {self.runs} runs x {len(self.steps)} samples, max yield {self.max_yield}>"


def _progress_printer(stream):
    """A one-line bar on ``stream``, redrawn in place (a terminal or a notebook)."""
    last = [-1]

    def show(done, total):
        if done == last[0]:
            return
        last[0] = done
        width = 30
        filled = width * done // max(total, 1)
        stream.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {done}/{total} runs")
        if done == total:
            stream.write("\n")
        stream.flush()

    return show


def _progress(progress):
    if callable(progress):
        return progress
    if progress is None:
        interactive = "ipykernel" in sys.modules or getattr(sys.stderr, "isatty", lambda: False)()
        return _progress_printer(sys.stderr) if interactive else None
    return _progress_printer(sys.stderr) if progress else None


def simulate(ruleset=None, modules=None, runs=None, steps=None, mode=None, p_rev=None, seed=None, threads=None,
             sample_every=None, reverse_p_rev=False, stop_at_yield=None, progress=None, *, level=None, world=None,
             duration=None, flow=None, encounter_rate=None, link_delay=None, loss=None, duplication=None,
             reordering=None, link_rate=None, retry=None, latch_timeout=None, unlink_rate=None, protocol=None,
             history=False, scenario=None, sampler=None):
    """Runs an ensemble of ``runs`` runs: the microscopic model (the paper's well-mixed encounters),
    or with ``level="agents"`` one controller per robot exchanging labels over emulated links.

    Every argument is the ``flotilla sim`` flag of that name, with its default (24 modules, 100 runs,
    100,000 steps, "pair" mode, p_rev 0.01, seed 1, every core); run i draws from the random stream
    (seed, i), so a seed gives the numbers ``flotilla sim`` gives, whatever ``threads``.
    ``mode``: "pair", "pw-edge" or "pw-sweep". ``stop_at_yield``: end a run once its yield reaches it.
    ``sampler``: "steps" (every encounter drawn and tried, the default) or "events" (rejection-free:
    only the encounters that can fire a rule; the same law, other draws for a seed).

    The agent level: ``world`` "well-mixed" (default) or "tank" (the Bullet tank: ``duration``
    simulated seconds a run, ``flow`` a flow-field CSV); ``encounter_rate`` (whole swarm, per second);
    the link: ``link_delay`` (seconds, or a spec such as "uniform:0.1,0.5" or "exp:0.5"), ``loss``,
    ``duplication``, ``reordering``, ``link_rate``, ``retry``; ``latch_timeout``, ``unlink_rate``;
    ``protocol`` "plain" or "locked"; ``history=True`` keeps every run's History.

    ``scenario``: a scenario file (deploy/scenarios/), taken as ``flotilla sim SCENARIO`` takes it,
    the other arguments overriding its fields and ``ruleset`` (if given) standing in for its rulesets;
    a scenario that compares several rulesets needs one given.

    ``progress``: True or False for a bar on stderr (default: when stderr is a terminal or a
    notebook), or a callable (done, total). The GIL is released while the runs go; Ctrl-C (a
    notebook's stop) stops them and raises KeyboardInterrupt.
    """
    if ruleset is None and scenario is None:
        raise TypeError("simulate() needs a ruleset (flotilla.synthesize or Ruleset.load) or a scenario file")
    if ruleset is not None and not isinstance(ruleset, Ruleset):
        raise TypeError("simulate() takes a flotilla.Ruleset (from flotilla.synthesize or Ruleset.load)")
    options = dict(modules=modules, runs=runs, steps=steps, mode=mode, p_rev=p_rev, seed=seed, threads=threads,
                   sample_every=sample_every, reverse_p_rev=reverse_p_rev, stop_at_yield=stop_at_yield, level=level,
                   world=world, duration=duration, flow=None if flow is None else str(flow),
                   encounter_rate=encounter_rate, link_delay=link_delay, loss=loss, duplication=duplication,
                   reordering=reordering, link_rate=link_rate, retry=retry, latch_timeout=latch_timeout,
                   unlink_rate=unlink_rate, protocol=protocol, history=history, sampler=sampler)
    raw = _flotilla._simulate(None if ruleset is None else ruleset._native, "" if scenario is None else str(scenario),
                              {k: v for k, v in options.items() if v is not None}, _progress(progress))
    return Simulation(raw)
