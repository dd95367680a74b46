"""What runs leave on disk, as numpy tables: recordings (MCAP), histories,
run folders (``flotilla run``) and study folders (``--runs``/``--sweep``).
Read by the same C++ readers as ``flotilla check`` and ``flotilla replay``,
so a cut recording gives what it holds, and a bad file is a flotilla.Error
naming it."""

import csv
import json
import pathlib
import re
import warnings

import numpy as np

from . import _flotilla
from ._tables import maybe_frame, table

Error = _flotilla.Error

KINDS = ("link", "update", "unlink")
"""History: the ``kind`` column's codes."""


class History:
    """One run's history: every rule application with both halves.

    applications: t_c, t_p (simulated seconds of the coordinator's and the
    participant's half, NaN where never), txn, kind (0 link, 1 update,
    2 unlink), rule, swapped, robot_c, slot_c, robot_p, slot_p (-1: its
    half never came) and both robots' labels before and after (a, n);
    losses (bonds released without an unlink rule), resets (robots back to
    the initial label), deaths (robots the world gave up): tables with t.
    """

    def __init__(self, raw):
        self.run = raw.get("run", 0)
        self.modules = raw["modules"]
        self.end_time = raw["end_time"]
        self.applications = table(raw["applications"])
        self.losses = table(raw["losses"])
        self.resets = table(raw["resets"])
        self.deaths = table(raw["deaths"])

    def frame(self, name="applications"):
        """One of the tables as a pandas DataFrame."""
        return maybe_frame(getattr(self, name), True)

    def __repr__(self):
        return (f"<flotilla.History run {self.run}: {self.modules} robots, {len(self.applications)} applications, "
                f"{len(self.losses)} bonds lost>")


def load_history(path):
    """Every run's history in a history file (``history.pb``, ``flotilla sim --history``)
    or a recording: a list of History."""
    return [History(h) for h in _flotilla._load_history(str(path))]


class Recording:
    """A recording (``recording.mcap`` of a run, ``flotilla sim --record``).

    Each table has a ``time`` column (simulated seconds) and one column per
    field of the topic's message (idl/flotilla.proto), in simulated-time
    order; ``as_frame=True`` gives a pandas DataFrame. A recording cut short
    gives what it holds (``integrity`` says what was lost).
    """

    TOPICS = {
        "robot_status": "/flotilla/robot_status",
        "rule_events": "/flotilla/rule_event",
        "poses": "/flotilla/pose",
        "latches": "/flotilla/latch_state",
        "world_status": "/flotilla/world_status",
        "clock": "/flotilla/clock",
        "links": "/flotilla/link",
    }

    def __init__(self, path):
        self.path = str(path)
        self._native = _flotilla._Recording(self.path)
        self._tables = {}

    @property
    def integrity(self):
        """complete, indexed, file_bytes, bytes_lost, chunks_dropped, and what (a sentence when not complete)."""
        return self._native.integrity()

    @property
    def counts(self):
        """Messages by channel."""
        return self._native.counts()

    @property
    def plan(self):
        """The run's plan (idl/flotilla.proto RunPlan) as a dict."""
        return json.loads(self._native.plan_json())

    def table(self, name, as_frame=False):
        """A table by name: one of Recording.TOPICS."""
        if name not in self.TOPICS:
            raise KeyError(f"no table {name!r} in a recording (one of {', '.join(self.TOPICS)})")
        if name not in self._tables:
            raw = self._native.channel(self.TOPICS[name])
            if raw["skipped"]:
                warnings.warn(f"{self.path}: {raw['skipped']} samples of {self.TOPICS[name]} did not parse; skipped")
            self._tables[name] = table(raw["columns"])
        return maybe_frame(self._tables[name], as_frame)

    def robot_status(self, as_frame=False):
        """Every robot status heard: robot_id, label_a, label_n, latched_mask, bonded_mask, busy, committed, aborted, lost, ..."""
        return self.table("robot_status", as_frame)

    def rule_events(self, as_frame=False):
        """Every half of every rule application: robot, txn, kind (0 link, 1 update, 2 unlink, 3 label reset,
        4 a bond lost), rule, slot, peer, labels before and after."""
        return self.table("rule_events", as_frame)

    def poses(self, as_frame=False):
        """Every pose (spatial worlds): time, robot, x, y (m), yaw (rad)."""
        return self.table("poses", as_frame)

    def latches(self, as_frame=False):
        """Every latch change: robot, slot, peer, peer_slot, contact, state (1 contact, 2 bond, 3 released)."""
        return self.table("latches", as_frame)

    def world_status(self, as_frame=False):
        """The world's status over time: state, yield, max_yield, robots_alive, encounters, links, faults, ..."""
        return self.table("world_status", as_frame)

    def history(self):
        """The run's history rebuilt from its rule events, as ``flotilla check`` rebuilds it."""
        h = History(self._native.history())
        return h

    def __repr__(self):
        return f"<flotilla.Recording {self.path}: {sum(self.counts.values())} messages>"


def _read_json(path):
    try:
        with open(path, encoding="utf-8") as f:
            return json.load(f)
    except json.JSONDecodeError as e:
        raise Error(f"{path}:{e.lineno}:{e.colno}: {e.msg}") from None


def _number_key(p):
    m = re.search(r"(\d+)$", p.stem if p.is_file() else p.name)
    return int(m.group(1)) if m else -1


class Run:
    """A run folder of ``flotilla run`` (or one run of a study).

    summary: summary.json (what ``flotilla run`` reported; None if the run
    never wrote one); plan: plan.textproto as a dict; world: world.json;
    agents: every agent process's report (agent-K.json), by K; recording:
    a Recording, or None when the run was not recorded.
    """

    def __init__(self, path):
        self.path = pathlib.Path(path)
        if not (self.path / "plan.textproto").is_file():
            raise Error(f"{self.path}: not a run folder (it has no plan.textproto)")
        self.plan = json.loads(_flotilla._load_plan_json(str(self.path / "plan.textproto")))
        summary = self.path / "summary.json"
        self.summary = _read_json(summary) if summary.is_file() else None
        world = self.path / "world.json"
        self.world = _read_json(world) if world.is_file() else None
        self.agents = [_read_json(p) for p in sorted(self.path.glob("agent-*.json"), key=_number_key)]
        rec = self.path / "recording.mcap"
        self.recording = Recording(rec) if rec.is_file() else None

    def history(self):
        """The run's History: history.pb as the world wrote it, else rebuilt from the recording."""
        pb = self.path / "history.pb"
        if pb.is_file():
            return load_history(pb)[0]
        if self.recording is not None:
            return self.recording.history()
        raise Error(f"{self.path}: no history.pb and no recording")

    @property
    def outcome(self):
        return self.summary.get("outcome") if self.summary else None

    def __repr__(self):
        return f"<flotilla.Run {self.path}: {self.outcome or 'no summary'}>"


def _csv_table(path):
    """A CSV file with a header as a table: numbers as float64, the rest as str."""
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    if not rows:
        raise Error(f"{path}: empty")
    header, body = rows[0], rows[1:]
    for i, r in enumerate(body, start=2):
        if len(r) != len(header):
            raise Error(f"{path}:{i}: {len(r)} fields, the header has {len(header)}")
    columns = {}
    for j, name in enumerate(header):
        values = [r[j] for r in body]
        try:
            columns[name] = np.array([float(v) for v in values], dtype=np.float64)
        except ValueError:
            columns[name] = np.array(values, dtype=str)
    return table(columns)


def _field(doc, key, where, kind=None):
    """doc[key], or an Error naming the file and what is missing or wrong."""
    if not isinstance(doc, dict) or key not in doc:
        raise Error(f"{where}: no \"{key}\"")
    v = doc[key]
    number = kind in ((int, float), int, float)
    if kind is not None and (not isinstance(v, kind) or number and isinstance(v, bool)):
        raise Error(f"{where}: \"{key}\" is {type(v).__name__}, not {getattr(kind, '__name__', 'a number')}")
    return v


STUDY_FORMAT = "flotilla.run-study.v1"
FAULTS = ("wrong_structures", "timeout_releases", "stale_firings", "bonds_lost", "label_resets")


class Study:
    """A study folder of ``flotilla run --runs N [--sweep KEY=...]``.

    summary: study.json; key: the swept key (None without a sweep);
    values: the swept values ([nan] without a sweep); missing: the folders of a Slurm job array's runs
    that did not end (left out of the table); table(): study.csv, one row a (level, value);
    per_run(): one row a run of either level; run(v, i): run i of value v as a Run.
    """

    def __init__(self, path):
        self.path = pathlib.Path(path)
        where = self.path / "study.json"
        if not where.is_file():
            raise Error(f"{self.path}: not a study folder (it has no study.json)")
        self.summary = _read_json(where)
        fmt = self.summary.get("format") if isinstance(self.summary, dict) else None
        if fmt != STUDY_FORMAT:
            raise Error(f"{where}: format {fmt!r}, not {STUDY_FORMAT!r}")
        self.key = self.summary.get("sweep") or None
        self._values = _field(self.summary, "values", where, list)
        # A study of --runs alone has one setting and no value: NaN stands for it.
        self.values = [_field(v, "value", f"{where}: values[{i}]", (int, float)) if self.key else float("nan")
                       for i, v in enumerate(self._values)]
        # A Slurm job array's runs that did not end (their folders): not in the table.
        self.missing = list((self.summary.get("slurm") or {}).get("missing_runs") or [])

    def table(self, as_frame=False):
        """study.csv: per level and value, runs, reached fraction, times to the target, faults per run."""
        return maybe_frame(_csv_table(self.path / "study.csv"), as_frame)

    def per_run(self, as_frame=False):
        """One row a run: level ("processes" or "agents"), value, run, reached (the target's
        yield), final_yield, target_yield_time (s, NaN where never), aborted, the faults, wall_s."""
        where = self.path / "study.json"
        rows = []
        for k, v in enumerate(self._values):
            levels = [("processes", _field(v, "runs", f"{where}: values[{k}]", list))]
            if "agents" in v:
                levels.append(("agents", _field(v["agents"], "runs", f"{where}: values[{k}].agents", list)))
            for level, runs in levels:
                for i, r in enumerate(runs):
                    at = f"{where}: values[{k}]{'.agents' if level == 'agents' else ''}.runs[{i}]"
                    t = _field(r, "target_yield_time_s", at, (int, float))
                    faults = _field(r, "faults", at, dict)
                    # The run's own index: its folder's (a job array may leave out runs).
                    folder = r.get("folder") if isinstance(r, dict) else None
                    index = int(folder.rsplit("-", 1)[1]) if isinstance(folder, str) and "-" in folder else i
                    rows.append((level, self.values[k], index, t >= 0, _field(r, "final_yield", at, (int, float)),
                                 t if t >= 0 else np.nan, _field(r, "aborted", at, (int, float)),
                                 *[_field(faults, f, f"{at}.faults", int) for f in FAULTS],
                                 _field(r, "wall_s", at, (int, float))))
        names = ("level", "value", "run", "reached", "final_yield", "target_yield_time", "aborted", *FAULTS, "wall_s")
        dtypes = ("U9", "f8", "i4", "?", "f8", "f8", "f8", *["u8"] * len(FAULTS), "f8")
        out = np.array(rows, dtype=list(zip(names, dtypes)))
        return maybe_frame(out, as_frame)

    def run(self, value, i):
        """Run ``i`` of the ``value``-th swept value (0-based; value 0 without a sweep)."""
        return Run(self.path / f"value-{value}" / f"run-{i}") if self.key else Run(self.path / f"run-{i}")

    def __repr__(self):
        return f"<flotilla.Study {self.path}: {self.key} = {self.values}>"
