"""The examples (examples/) run as a user runs them, on small sizes, and
write their plots."""

import os
import subprocess
import sys

import pytest

SRC = os.environ["FLOTILLA_SOURCE_DIR"]

pytest.importorskip("matplotlib")


def run_example(name, *args):
    return subprocess.run([sys.executable, os.path.join(SRC, "examples", name), *args], check=True,
                          capture_output=True, text=True, env=os.environ, timeout=300).stdout


def is_png(path):
    with open(path, "rb") as f:
        return f.read(8) == b"\x89PNG\r\n\x1a\n" and os.path.getsize(path) > 10_000


def test_figure3_plots_the_chain_and_the_cross(tmp_path):
    out = run_example("figure3.py", "--runs", "6", "--steps", "10000", "--out", str(tmp_path))
    assert is_png(tmp_path / "figure3.png")
    # --out may also name the figure's file: a file, not a folder of that name.
    run_example("figure3.py", "--runs", "2", "--steps", "2000", "--out", str(tmp_path / "mine.png"))
    assert is_png(tmp_path / "mine.png")
    for line in ("chain6 RGS (S_max 2)", "chain6 Linchpin", "cross6 RGS (S_max 2)", "cross6 Linchpin"):
        assert line in out


def test_the_delay_sweep_plots_both_protocols(tmp_path):
    out = run_example("delay_sweep.py", "--runs", "3", "--delays", "0,1", "--out", str(tmp_path))
    assert is_png(tmp_path / "delay_sweep.png")
    assert "plain delay 1 s" in out and "locked delay 0 s" in out
