"""What the Python tests share: the command line they hold the module to
(ctest sets FLOTILLA_BIN and FLOTILLA_SOURCE_DIR) and ways to compare."""

import json
import os
import subprocess

import numpy as np

BIN = os.environ["FLOTILLA_BIN"]
SRC = os.environ["FLOTILLA_SOURCE_DIR"]


def target(name):
    return os.path.join(SRC, "deploy", "targets", f"{name}.textproto")


def cli_json(*args):
    """What `flotilla ARGS --format json` prints."""
    out = subprocess.run([BIN, *args, "--format", "json"], check=True, capture_output=True, text=True).stdout
    return json.loads(out)


def without_seconds(doc):
    """A JSON document without its wall-clock fields."""
    if isinstance(doc, dict):
        return {k: without_seconds(v) for k, v in doc.items() if k != "seconds"}
    if isinstance(doc, list):
        return [without_seconds(v) for v in doc]
    return doc


def same_table(a, b):
    """Equal structured arrays, NaN equal to NaN."""
    return a.dtype == b.dtype and all(
        np.array_equal(a[n], b[n], equal_nan=a[n].dtype.kind == "f") for n in a.dtype.names)
