"""Recordings and history files from Python, read by the command line's own
readers: tables of every channel, a cut recording read for what it holds,
and bad files named in the error."""

import json
import subprocess

import numpy as np
import pytest

import flotilla
from cli import BIN, target

CHAIN4 = target("chain4")


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    """Run 0 of an agent-level ensemble in the tank, recorded, and its history file."""
    d = tmp_path_factory.mktemp("rec")
    rec, hist = d / "run.mcap", d / "h.pb"
    subprocess.run([BIN, "sim", "--target", CHAIN4, "--modules", "8", "--level", "agents", "--world", "tank",
                    "--duration", "120", "--runs", "1", "--seed", "4", "--record", str(rec), "--history", str(hist)],
                   check=True, capture_output=True)
    return rec, hist


def test_every_channel_is_a_table_in_time_order(recorded):
    r = flotilla.Recording(recorded[0])
    assert r.integrity["complete"] and r.integrity["bytes_lost"] == 0
    assert r.plan["modules"] == 8
    status = r.robot_status()
    assert len(status) == r.counts["/flotilla/robot_status"] > 0
    assert {"time", "robot_id", "label_a", "label_n", "bonded_mask", "busy", "lost"} <= set(status.dtype.names)
    assert status["robot_id"].dtype == np.uint32 and status["busy"].dtype == np.bool_
    assert (np.diff(status["time"]) >= 0).all() and status["robot_id"].max() < 8
    events = r.rule_events()
    assert len(events) == r.counts["/flotilla/rule_event"] > 0
    assert np.allclose(events["time"], events["sim_time_ns"] * 1e-9)
    poses = r.poses()
    assert len(poses) > 0 and set(np.unique(poses["robot"])) == set(range(8))
    assert np.hypot(poses["x"], poses["y"]).max() < 2.0  # inside the tank
    world = r.world_status()
    assert world["yield"].max() <= world["max_yield"].max() == 2
    with pytest.raises(KeyError, match="no table"):
        r.table("weather")


def test_a_recordings_history_is_the_history_file(recorded):
    from_recording = flotilla.Recording(recorded[0]).history()
    from_file = flotilla.load_history(recorded[1])[0]
    assert len(from_recording.applications) == len(from_file.applications) > 0
    for n in ("txn", "kind", "rule", "robot_c", "robot_p", "after_c_a", "after_p_a"):
        assert np.array_equal(from_recording.applications[n], from_file.applications[n]), n


def test_frames_when_pandas_is_there(recorded):
    pandas = pytest.importorskip("pandas")
    r = flotilla.Recording(recorded[0])
    f = r.rule_events(as_frame=True)
    assert isinstance(f, pandas.DataFrame) and len(f) == len(r.rule_events())
    assert isinstance(flotilla.load_history(recorded[1])[0].frame(), pandas.DataFrame)


def test_a_cut_recording_gives_what_it_holds(recorded, tmp_path):
    whole = recorded[0].read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole[: len(whole) * 6 // 10])
    r = flotilla.Recording(cut)
    assert not r.integrity["complete"] and r.integrity["bytes_lost"] > 0 and r.integrity["what"]
    full = flotilla.Recording(recorded[0])
    assert 0 < len(r.robot_status()) < len(full.robot_status())
    assert r.history().modules == 8


def test_bad_files_are_named(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_text("not a recording\n")
    with pytest.raises(flotilla.Error, match=str(junk)):
        flotilla.Recording(junk)
    with pytest.raises(flotilla.Error, match="no such file|cannot open|No such file"):
        flotilla.Recording(tmp_path / "missing.mcap")
    with pytest.raises(flotilla.Error, match=str(junk)):
        flotilla.load_history(junk)
    with pytest.raises(flotilla.Error, match="not a run folder"):
        flotilla.Run(tmp_path)
    with pytest.raises(flotilla.Error, match="not a study folder"):
        flotilla.Study(tmp_path)


def test_a_study_folder_is_checked_field_by_field(tmp_path):
    run = {"target_yield_time_s": 120.5, "final_yield": 2.0, "aborted": 3.0, "wall_s": 1.5,
           "faults": {"wrong_structures": 0, "timeout_releases": 0, "stale_firings": 0, "bonds_lost": 0,
                      "label_resets": 0}}
    never = dict(run, target_yield_time_s=-1.0)
    doc = {"format": "flotilla.run-study.v1", "sweep": "link.loss",
           "values": [{"value": 0.0, "runs": [dict(run), never]}, {"value": 0.2, "runs": [dict(run)]}]}
    path = tmp_path / "study.json"
    path.write_text(json.dumps(doc))
    study = flotilla.Study(tmp_path)
    assert study.key == "link.loss" and study.values == [0.0, 0.2]
    t = study.per_run()
    assert list(t["reached"]) == [True, False, True] and np.isnan(t["target_yield_time"][1])
    del doc["values"][1]["runs"][0]["aborted"]
    path.write_text(json.dumps(doc))
    with pytest.raises(flotilla.Error, match=r"study.json: values\[1\].runs\[0\]: no \"aborted\""):
        flotilla.Study(tmp_path).per_run()
    doc["values"][0]["value"] = "none"
    path.write_text(json.dumps(doc))
    with pytest.raises(flotilla.Error, match=r"values\[0\]: \"value\" is str, not a number"):
        flotilla.Study(tmp_path)
    path.write_text(json.dumps(dict(doc, format="something else")))
    with pytest.raises(flotilla.Error, match="format 'something else'"):
        flotilla.Study(tmp_path)
    path.write_text('{"format": "flotilla.run-study.v1",\n "values": [')
    with pytest.raises(flotilla.Error, match=r"study.json:2:\d+: "):
        flotilla.Study(tmp_path)
