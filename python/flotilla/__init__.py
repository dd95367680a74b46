"""flotilla: programmable stochastic self-assembly of Lily robots, from Python.

The same C++ libraries as the ``flotilla`` command line (not a
re-implementation), so that a seed gives the same numbers here as there::

    import flotilla
    chain = flotilla.Target.load("deploy/targets/chain6.textproto")
    rgs = flotilla.synthesize(chain, algo="rgs", smax=2)
    sim = flotilla.simulate(rgs, modules=24, runs=100, steps=100000, seed=1)
    sim.yields.mean(axis=0)      # the mean yield curve, at sim.steps

Errors are ``flotilla.Error`` (a ValueError) with the command line's
messages, file:line:col for a bad file.
"""

import json
import sys

import numpy as np

from . import _flotilla

__all__ = ["Error", "Target", "Ruleset", "Simulation", "synthesize", "simulate"]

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
    """An ensemble of the microscopic model.

    steps: the sampled steps (encounters), shape (samples,);
    yields: the yield of every run at each, shape (runs, samples), uint16;
    first_target_step, max_yield_step: per run, -1 where never reached;
    final_yield, links, unlinks, wrong_structures: per run;
    summary: what ``flotilla sim --format json`` prints of the same runs.
    """

    def __init__(self, raw):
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

    @property
    def runs(self):
        return self.yields.shape[0]

    def mean_yield(self):
        """The mean yield at each sampled step."""
        return self.yields.mean(axis=0)

    def reached_max_fraction(self):
        return float(np.mean(self.max_yield_step >= 0)) if self.runs else 0.0

    def __repr__(self):
        return f"<flotilla.Simulation {self.runs} runs x {len(self.steps)} samples, max yield {self.max_yield}>"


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


def simulate(ruleset, modules=None, runs=None, steps=None, mode=None, p_rev=None, seed=None, threads=None,
             sample_every=None, reverse_p_rev=False, stop_at_yield=None, progress=None):
    """Runs the microscopic model (the paper's well-mixed encounters) ``runs`` times.

    Defaults are the command line's (24 modules, 100 runs, 100,000 steps, "pair" mode, p_rev 0.01,
    seed 1, every core); run i draws from the random stream (seed, i), so a seed gives the numbers
    ``flotilla sim`` gives, whatever ``threads``. ``mode``: "pair", "pw-edge" or "pw-sweep".
    ``stop_at_yield``: end a run once its yield reaches it. ``progress``: True or False for a bar on
    stderr (default: when stderr is a terminal or a notebook), or a callable (done, total).
    The GIL is released while the runs go; Ctrl-C (a notebook's stop) stops them and raises
    KeyboardInterrupt.
    """
    if not isinstance(ruleset, Ruleset):
        raise TypeError("simulate() takes a flotilla.Ruleset (from flotilla.synthesize or Ruleset.load)")
    raw = _flotilla._simulate(ruleset._native, modules, runs, steps, mode, p_rev, seed, threads, sample_every,
                              reverse_p_rev, stop_at_yield, _progress(progress))
    return Simulation(raw)
