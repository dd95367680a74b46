"""Run and study folders of real process swarms (`flotilla run` in virtual
time on DDS domain 13, tests/README.md) read from Python: ctest runs this
as python_swarm_tests, one swarm at a time with the other swarm tests."""

import os
import subprocess

import numpy as np
import pytest

import flotilla

BIN = os.environ["FLOTILLA_BIN"]
SRC = os.environ["FLOTILLA_SOURCE_DIR"]
DOMAIN = "13"

SCENARIO = f"""
name: "python run folder"
target_file: "{SRC}/deploy/targets/chain4.textproto"
synthesis {{ algorithm: "rgs" smax: 2 }}
modules: 8
seed: 1
agents {{
  encounter_rate_hz: 1
  retry_s: 1
  latch_timeout_s: 30
  link {{ delay: "0.2" }}
}}
swarm {{ time: "virtual" }}
stop {{ target_yield: 0 time_limit_s: 20000 }}
"""


def flotilla_run(tmp_path, *args):
    scenario = tmp_path / "scenario.textproto"
    scenario.write_text(SCENARIO)
    subprocess.run([BIN, "run", str(scenario), "--domain", DOMAIN, *args], check=True, capture_output=True,
                   timeout=300)


def test_a_run_folder_reads_back(tmp_path):
    out = tmp_path / "run"
    flotilla_run(tmp_path, "--out", str(out))
    run = flotilla.Run(out)
    assert run.outcome == "target yield reached" and run.summary["exit_code"] == 0
    assert run.plan["modules"] == 8 and run.plan["virtual_time"] is True
    assert len(run.agents) == 8 and run.world is not None
    h = run.history()
    assert h.modules == 8 and len(h.applications) > 0 and len(h.deaths) == 0
    rebuilt = run.recording.history()
    assert np.array_equal(rebuilt.applications["txn"], h.applications["txn"])
    assert run.recording.world_status()["yield"].max() == 2
    # The run's orderly end: every robot ends with its last state, none is lost.
    st = run.recording.robot_status()
    assert not st["lost"].any()
    assert set(st[st["ended"]]["robot_id"].tolist()) == set(range(8))
    assert (st[st["ended"]]["time"] > 0).all()
    # Every half a robot committed is in the history (a last half may still
    # lack its peer's when the run stops).
    halves = int((~np.isnan(h.applications["t_c"])).sum() + (~np.isnan(h.applications["t_p"])).sum())
    assert sum(a["controller"]["committed"] for a in run.agents) == halves


def test_a_study_folder_reads_back(tmp_path):
    out = tmp_path / "study"
    flotilla_run(tmp_path, "--out", str(out), "--runs", "2", "--sweep", "link.delay=0,0.5", "--compare-agents",
                 "--no-record")
    study = flotilla.Study(out)
    assert study.key == "link.delay" and study.values == [0.0, 0.5]
    t = study.table()
    assert len(t) == 4 and set(t["level"]) == {"processes", "agents"}
    assert list(t["link.delay"]) == [0.0, 0.0, 0.5, 0.5]
    runs = study.per_run()
    assert len(runs) == 8 and runs["reached"].all() and not np.isnan(runs["target_yield_time"]).any()
    processes = runs[runs["level"] == "processes"]
    for row in t[t["level"] == "processes"]:
        mine = processes[processes["value"] == row["link.delay"]]
        assert np.isclose(mine["target_yield_time"].mean(), row["target_yield_time_mean_s"], rtol=1e-3)
        assert np.isclose(mine["aborted"].mean(), row["aborted_per_run"], rtol=1e-3)
    one = study.run(1, 0)
    assert one.plan["link"] and one.recording is None and one.history().modules == 8
    pytest.importorskip("pandas")
    assert len(study.per_run(as_frame=True)) == 8


def test_a_study_of_runs_alone_reads_back(tmp_path):
    # No sweep: one setting, no value; its figure is the runs' times to the target.
    out = tmp_path / "runs"
    flotilla_run(tmp_path, "--out", str(out), "--runs", "2", "--no-record")
    study = flotilla.Study(out)
    assert study.key is None and len(study.values) == 1 and np.isnan(study.values[0])
    assert len(study.table()) == 1
    runs = study.per_run()
    assert len(runs) == 2 and runs["reached"].all() and list(runs["run"]) == [0, 1]
    assert study.run(0, 1).history().modules == 8
    svg = (out / "study.svg").read_text()
    assert "runs at the target yield (fraction)" in svg and "simulated time (s)" in svg
    # Each tick label once: the axis's numbers are not drawn over each other.
    import re
    ticks = re.findall(r'text-anchor="end">([^<]+)</text>', svg)
    assert len(ticks) == len(set(ticks)), ticks


def test_an_interrupted_study_counts_only_the_runs_that_ended(tmp_path):
    import signal
    scenario = tmp_path / "scenario.textproto"
    scenario.write_text(SCENARIO)
    out = tmp_path / "cut"
    p = subprocess.Popen([BIN, "run", str(scenario), "--domain", DOMAIN, "--out", str(out), "--runs", "4",
                          "--no-record"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    said = []
    for line in p.stdout:
        said.append(line)
        if "run 1/4:" in line:
            p.send_signal(signal.SIGINT)  # while run 2 goes (or before it starts: it takes the signal then)
            break
    said.extend(p.stdout)
    assert p.wait(timeout=120) == 3, "".join(said)
    text = "".join(said)
    cut = [l for l in said if "interrupted, not counted" in l]
    ended = [l for l in said if ": exit " in l]
    assert len(cut) == 1 and len(ended) >= 1, text
    study = flotilla.Study(out)
    assert study.summary["interrupted"] is True
    assert len(study.per_run()) == len(ended), text
    assert int(study.table()["runs"][0]) == len(ended)
    assert f"{len(ended)} runs, target reached" in text or f"{len(ended)} run, target reached" in text


def test_closing_a_kept_open_dashboard_leaves_the_runs_result(tmp_path):
    # On a terminal the dashboard stays open after the run until Ctrl-C: that
    # Ctrl-C closes the page, and the run's code and wall time stay its own.
    import pty
    import signal
    import time
    scenario = tmp_path / "scenario.textproto"
    scenario.write_text(SCENARIO)
    out = tmp_path / "held"
    master, slave = pty.openpty()
    started = time.monotonic()
    # Five simulated seconds cannot build two chains (five encounters at most): exit 1.
    p = subprocess.Popen([BIN, "run", str(scenario), "--domain", DOMAIN, "--out", str(out), "--time-limit", "5",
                          "--dashboard=0"], stdin=slave, stdout=slave, stderr=subprocess.STDOUT)
    os.close(slave)
    said = b""
    held_at = None
    while p.poll() is None and time.monotonic() - started < 120:
        try:
            said += os.read(master, 4096)
        except OSError:
            break
        if held_at is None and b"Ctrl-C closes it" in said:
            held_at = time.monotonic() - started
            time.sleep(2)  # the page held open a while
            p.send_signal(signal.SIGINT)
    os.close(master)
    assert held_at is not None, said.decode(errors="replace")
    assert p.wait(timeout=60) == 1, said.decode(errors="replace")
    run = flotilla.Run(out)
    assert run.summary["exit_code"] == 1 and run.summary["world"]["end"] == "time_limit"
    assert run.summary["wall_s"] <= held_at, (run.summary["wall_s"], held_at)
