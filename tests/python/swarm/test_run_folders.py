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
