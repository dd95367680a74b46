"""The agent level and the tank from Python against `flotilla sim --level
agents` for the same seeds: the same runs, so the same summary, and per-run
arrays that say what the summary sums up."""

import subprocess

import numpy as np
import pytest

import flotilla
from cli import BIN, SRC, cli_json, same_table, target, without_seconds

CHAIN = target("chain6")
CHAIN4 = target("chain4")


def test_the_agent_level_is_the_command_lines_for_a_seed():
    r = flotilla.synthesize(CHAIN)
    a = flotilla.simulate(r, level="agents", runs=6, steps=20000, seed=3, link_delay=0.5, loss=0.05,
                          duplication=0.02, reordering=0.05, progress=False)
    cli = cli_json("sim", "--target", CHAIN, "--level", "agents", "--runs", "6", "--steps", "20000", "--seed", "3",
                   "--link-delay", "0.5", "--loss", "0.05", "--duplication", "0.02", "--reordering", "0.05")
    assert without_seconds(a.summary) == without_seconds(cli)
    assert (a.level, a.world) == ("agents", "well-mixed")
    samples = 20000 // 100 + 1
    assert a.yields.shape == (6, samples) and a.times.shape == (6, samples) and a.times.dtype == np.float64
    assert (np.diff(a.times, axis=1)[~np.isnan(np.diff(a.times, axis=1))] >= 0).all()  # time only goes on
    assert list(a.run_index) == list(range(6))
    faults = cli["rulesets"][0]["faults"]
    for name in ("aborted", "stale_firings", "wrong_structures", "messages", "bonds_lost"):
        assert a.faults[name].dtype == np.uint64 and a.faults[name].shape == (6,)
        assert int(a.faults[name].sum()) == faults[name]
    reached = a.first_target_time[~np.isnan(a.first_target_time)]
    assert len(reached) == cli["rulesets"][0]["first_target_time_s"]["count"]
    assert np.isclose(reached.mean(), cli["rulesets"][0]["first_target_time_s"]["mean"])
    assert np.allclose(a.mean_time(), cli["rulesets"][0]["sample_time_s"])


def test_the_tank_is_the_command_lines_for_a_seed():
    r = flotilla.synthesize(CHAIN4)
    t = flotilla.simulate(r, modules=8, level="agents", world="tank", duration=40, runs=2, seed=5, progress=False)
    cli = cli_json("sim", "--target", CHAIN4, "--modules", "8", "--level", "agents", "--world", "tank",
                   "--duration", "40", "--runs", "2", "--seed", "5")
    assert without_seconds(t.summary) == without_seconds(cli)
    assert t.world == "tank" and t.times[0, 0] == 0 and np.nanmax(t.times) == pytest.approx(40, abs=1)


def test_threads_do_not_change_the_agent_level():
    r = flotilla.synthesize(CHAIN4)
    kw = dict(modules=8, level="agents", runs=4, steps=4000, seed=11, link_delay="exp:0.3", progress=False)
    one, two = flotilla.simulate(r, threads=1, **kw), flotilla.simulate(r, threads=2, **kw)
    assert np.array_equal(one.yields, two.yields) and np.array_equal(one.times, two.times)
    assert np.array_equal(one.faults["aborted"], two.faults["aborted"])


def test_histories_are_what_the_command_line_writes(tmp_path):
    r = flotilla.synthesize(CHAIN4)
    a = flotilla.simulate(r, modules=8, level="agents", runs=3, steps=3000, seed=2, link_delay=0.2,
                          history=True, protocol="locked", progress=False)
    path = tmp_path / "h.pb"
    subprocess.run([BIN, "sim", "--target", CHAIN4, "--modules", "8", "--level", "agents", "--runs", "3", "--steps",
                    "3000", "--seed", "2", "--link-delay", "0.2", "--protocol", "locked", "--history", str(path)],
                   check=True, capture_output=True)
    theirs = flotilla.load_history(path)
    assert [h.run for h in a.histories] == [h.run for h in theirs] == [0, 1, 2]
    for mine, cli in zip(a.histories, theirs):
        assert mine.modules == 8 and len(mine.applications) > 0
        assert same_table(mine.applications, cli.applications)
    apps = a.histories[0].applications
    assert set(np.unique(apps["kind"])) <= {0, 1, 2} and apps["swapped"].dtype == np.bool_
    assert (np.diff(apps["t_c"]) >= 0).all()  # in order of the coordinator's half
    assert a.per_run()["links"].sum() == sum(int((h.applications["kind"] == 0).sum()) for h in a.histories)


def test_per_run_tables_and_frames():
    r = flotilla.synthesize(CHAIN4)
    a = flotilla.simulate(r, modules=8, level="agents", runs=3, steps=3000, seed=2, progress=False)
    t = a.per_run()
    assert t.shape == (3,) and {"run", "final_yield", "aborted", "max_yield_time", "stale_firings"} <= set(t.dtype.names)
    pandas = pytest.importorskip("pandas")
    f = a.per_run(as_frame=True)
    assert isinstance(f, pandas.DataFrame) and list(f["run"]) == [0, 1, 2]
    micro = flotilla.simulate(r, modules=8, runs=3, steps=3000, progress=False).per_run()
    assert "aborted" not in micro.dtype.names and list(micro["run"]) == [0, 1, 2]


def test_bad_agent_options_are_the_command_lines_errors():
    r = flotilla.synthesize(CHAIN)
    with pytest.raises(flotilla.Error) as e:
        flotilla.simulate(r, level="agents", link_delay="soon", runs=1)
    cli = subprocess.run([BIN, "sim", "--target", CHAIN, "--level", "agents", "--link-delay", "soon"],
                         capture_output=True, text=True)
    assert cli.returncode == 2 and str(e.value) in cli.stderr
    with pytest.raises(flotilla.Error, match="level"):
        flotilla.simulate(r, level="molecules")
    with pytest.raises(flotilla.Error, match="history needs the agent level"):
        flotilla.simulate(r, history=True, runs=1)
    with pytest.raises(TypeError, match="loss must be a number"):
        flotilla.simulate(r, level="agents", loss="a little")
    with pytest.raises(ValueError, match="no simulated time"):
        flotilla.simulate(r, runs=1, steps=100, progress=False).mean_time()


def test_a_scenario_is_taken_as_the_command_line_takes_it():
    scenario = f"{SRC}/deploy/scenarios/delay_chain.textproto"
    sim = flotilla.simulate(scenario=scenario, runs=3, link_delay=1, progress=False)
    cli = cli_json("sim", scenario, "--runs", "3", "--link-delay", "1")
    assert without_seconds(sim.summary) == without_seconds(cli)
    assert sim.level == "agents" and sim.runs == 3 and sim.summary["rulesets"][0]["name"] == "rgs S_max 2"
    # A ruleset given stands in for the scenario's; a scenario of several needs one.
    linchpin = flotilla.synthesize(CHAIN, algo="linchpin")
    assert flotilla.simulate(linchpin, scenario=scenario, runs=1, progress=False).summary["rulesets"][0]["name"] == \
        "linchpin"
    paper = f"{SRC}/deploy/scenarios/paper_chain.textproto"
    with pytest.raises(flotilla.Error, match="compares 2 rulesets"):
        flotilla.simulate(scenario=paper, runs=1)
    with pytest.raises(flotilla.Error, match="no such file|cannot"):
        flotilla.simulate(scenario="/nonexistent.textproto")
    with pytest.raises(TypeError, match="needs a ruleset"):
        flotilla.simulate()
