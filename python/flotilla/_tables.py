"""Tables: the columns the C++ side hands over, as one numpy structured array
(``t["time"]``, ``t[t["robot"] == 3]``), or a pandas DataFrame when asked."""

import numpy as np


def table(columns):
    """A structured array of named 1-D columns of one length, in their order."""
    names = list(columns)
    arrays = [np.asarray(columns[n]) for n in names]
    rows = len(arrays[0]) if arrays else 0
    out = np.empty(rows, dtype=[(n, a.dtype) for n, a in zip(names, arrays)])
    for n, a in zip(names, arrays):
        out[n] = a
    return out


def frame(t):
    """The table as a pandas DataFrame (pandas is optional: Debian's python3-pandas)."""
    try:
        import pandas
    except ImportError as e:
        raise ImportError("data frames need pandas (apt-get install python3-pandas, or pip install pandas); "
                          "without it, use the numpy table") from e
    return pandas.DataFrame(t)


def maybe_frame(t, as_frame):
    return frame(t) if as_frame else t
