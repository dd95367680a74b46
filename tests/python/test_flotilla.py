"""The Python module against the command line: the same code, so the same
answers for the same inputs and seeds (ctest runs this with PYTHONPATH at
the build's python/ and FLOTILLA_BIN at its flotilla)."""

import os
import signal
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import flotilla
from cli import BIN, cli_json, target, without_seconds

CHAIN = target("chain6")
CROSS = target("cross6")


# Targets ------------------------------------------------------------------

def test_a_target_file_loads_with_its_shape():
    t = flotilla.Target.load(CHAIN)
    assert (t.name, t.size, t.connectors) == ("chain6", 6, 4)
    assert [e[:2] for e in t.edges] == [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)]
    assert t.cells[5] == (5, 0)


def test_a_target_from_cells_bonds_its_neighbours():
    t = flotilla.Target.from_cells([(0, 0), (1, 0), (2, 0), (1, 1)], name="tee")
    assert t.size == 4 and len(t.edges) == 3
    again = flotilla.Target.from_cells([(0, 0), (1, 0), (2, 0), (1, 1)], bonds=[(0, 1), (1, 2), (1, 3)], name="tee")
    assert again.edges == t.edges


def test_a_bad_target_says_what_is_wrong():
    with pytest.raises(flotilla.Error, match="cycle"):
        flotilla.Target.from_cells([(0, 0), (1, 0), (1, 1), (0, 1)])  # a square: its bonds close a cycle
    with pytest.raises(flotilla.Error, match="no such file|cannot"):
        flotilla.Target.load("/nonexistent/target.textproto")


def test_a_bad_target_file_is_named_with_its_line(tmp_path):
    bad = tmp_path / "bad.textproto"
    bad.write_text('name: "x"\nconnectors: 4\nmodule { x: 0 y: 0 }\nbond { a: 0 b: 7 }\n')
    with pytest.raises(flotilla.Error) as e:
        flotilla.Target.load(str(bad))
    assert f"{bad}:4:" in str(e.value)
    cli = subprocess.run([BIN, "synth", str(bad)], capture_output=True, text=True)
    assert cli.returncode == 2 and str(e.value) in cli.stderr  # the command line's message


# Synthesis ----------------------------------------------------------------

@pytest.mark.parametrize("algo", ["rgs", "gs", "linchpin", "singleton"])
def test_the_analysis_is_what_the_command_line_prints(algo):
    r = flotilla.synthesize(flotilla.Target.load(CROSS), algo=algo, smax=2)
    assert r.analysis() == cli_json("synth", CROSS, "--algo", algo, "--smax", "2")
    assert len(r.rules) == len(r.analysis()["rules"])


def test_rules_carry_their_kind_labels_and_notation():
    r = flotilla.synthesize(CHAIN)  # a path is taken as a target file
    assert r.name == "rgs S_max 2"
    kinds = {rule["kind"] for rule in r.rules}
    assert kinds <= {"link", "update", "unlink"} and "link" in kinds
    first = r.rules[0]
    assert len(first["lhs"]) == 2 and len(first["lhs"][0]) == 2 and isinstance(first["text"], str)
    assert "->" in first["text"]


def test_a_synthesis_holds_its_invariants_and_verifies():
    r = flotilla.synthesize(CHAIN)
    assert r.check() == []
    v = r.verify(modules=12)
    assert v["ok"] is True
    cli = cli_json("synth", CHAIN, "--verify", "--modules", "12")["verify"]
    assert without_seconds(v) == without_seconds(cli)


def test_a_saved_ruleset_is_the_command_lines_file_and_loads_back(tmp_path):
    r = flotilla.synthesize(CHAIN)
    mine, theirs = tmp_path / "mine.textproto", tmp_path / "theirs.textproto"
    r.save(mine)
    subprocess.run([BIN, "synth", CHAIN, "-o", str(theirs)], check=True, capture_output=True)
    assert mine.read_text() == theirs.read_text()
    back = flotilla.Ruleset.load(mine)
    assert [x["text"] for x in back.rules] == [x["text"] for x in r.rules]
    assert back.target.edges == r.target.edges


def test_bad_options_are_errors():
    t = flotilla.Target.load(CHAIN)
    with pytest.raises(flotilla.Error, match="unknown algorithm"):
        flotilla.synthesize(t, algo="magic")
    with pytest.raises(flotilla.Error, match="S_max"):
        flotilla.synthesize(t, smax=0)
    with pytest.raises(flotilla.Error, match="locked"):
        flotilla.synthesize(t).verify(protocol="locked")


# Simulation ---------------------------------------------------------------

def test_a_simulation_gives_numpy_curves_and_the_command_lines_summary():
    r = flotilla.synthesize(CHAIN)
    sim = flotilla.simulate(r, runs=12, steps=20000, seed=3, progress=False)
    samples = 20000 // 100 + 1  # the command line samples 200 times a run by default
    assert sim.yields.shape == (12, samples) and sim.yields.dtype == np.uint16
    assert sim.steps.shape == (samples,) and sim.steps.dtype == np.uint64 and sim.steps[-1] == 20000
    assert sim.first_target_step.dtype == np.int64 and sim.first_target_step.shape == (12,)
    assert sim.final_yield.dtype == np.int32 and (sim.final_yield <= sim.max_yield).all()
    assert sim.max_yield == 4 and (sim.yields[:, 0] == 0).all()
    assert (sim.yields[:, -1] == sim.final_yield).all()
    cli = cli_json("sim", "--target", CHAIN, "--runs", "12", "--steps", "20000", "--seed", "3")
    assert without_seconds(sim.summary) == without_seconds(cli)
    mean = [p["yield"]["mean"] for p in cli["rulesets"][0]["curve"]]
    assert np.allclose(sim.mean_yield(), mean)


def test_threads_do_not_change_the_numbers():
    r = flotilla.synthesize(CHAIN, algo="linchpin")
    one = flotilla.simulate(r, runs=6, steps=5000, seed=9, threads=1, mode="pw-edge", progress=False)
    two = flotilla.simulate(r, runs=6, steps=5000, seed=9, threads=2, mode="pw-edge", progress=False)
    assert np.array_equal(one.yields, two.yields)
    assert np.array_equal(one.max_yield_step, two.max_yield_step)
    other = flotilla.simulate(r, runs=6, steps=5000, seed=10, threads=2, mode="pw-edge", progress=False)
    assert not np.array_equal(one.yields, other.yields)


def test_the_rejection_free_sampler_is_asked_for_by_name_and_said():
    r = flotilla.synthesize(CHAIN)
    sim = flotilla.simulate(r, runs=20, steps=10**9, seed=4, sampler="events", progress=False)
    assert sim.summary["sampler"] == "events"
    assert sim.summary["rulesets"][0]["reached_max_fraction"] == 1.0  # a billion encounters, only the events run
    again = flotilla.simulate(r, runs=20, steps=10**9, seed=4, sampler="events", progress=False)
    assert np.array_equal(sim.max_yield_step, again.max_yield_step)
    assert flotilla.simulate(r, runs=2, steps=1000, progress=False).summary["sampler"] == "steps"
    with pytest.raises(flotilla.Error, match="sampler"):
        flotilla.simulate(r, sampler="sideways")


def test_progress_is_reported_to_a_callable():
    seen = []
    flotilla.simulate(flotilla.synthesize(CHAIN), runs=4, steps=2000, progress=lambda d, t: seen.append((d, t)))
    assert seen and seen[-1] == (4, 4)
    assert all(t == 4 for _, t in seen)


def test_an_exception_in_the_progress_callback_stops_the_runs():
    def boom(done, total):
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        flotilla.simulate(flotilla.synthesize(CHAIN), runs=200, steps=100000, progress=boom)


def test_bad_simulation_options_are_the_command_lines_errors():
    r = flotilla.synthesize(CHAIN)
    with pytest.raises(flotilla.Error, match="--modules: a swarm needs at least 2 modules"):
        flotilla.simulate(r, modules=1)
    with pytest.raises(flotilla.Error, match="6-module target"):
        flotilla.simulate(r, modules=5)
    with pytest.raises(flotilla.Error, match="p_rev must lie in"):
        flotilla.simulate(r, p_rev=2)
    with pytest.raises(flotilla.Error, match="mode"):
        flotilla.simulate(r, mode="sideways")
    with pytest.raises(TypeError):
        flotilla.simulate("not a ruleset")


def test_ctrl_c_stops_a_long_simulation_cleanly():
    script = textwrap.dedent(f"""
        import sys, flotilla
        r = flotilla.synthesize({CHAIN!r})
        print("started", flush=True)
        try:
            flotilla.simulate(r, runs=100000, steps=100000, threads=1, progress=False)
            print("finished")
        except KeyboardInterrupt:
            print("interrupted", flush=True)
            sys.exit(0)
    """)
    p = subprocess.Popen([sys.executable, "-c", script], stdout=subprocess.PIPE, text=True, env=os.environ)
    try:
        assert p.stdout.readline().strip() == "started"
        # The synthesis is done; give the runs a moment to start, then Ctrl-C.
        import time
        time.sleep(1.0)
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
    assert p.returncode == 0
    assert out.strip() == "interrupted"
