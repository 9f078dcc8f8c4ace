"""Native columns as pandas DataFrames and pyarrow Tables.

The native module hands a table over as ``[(name, kind, values, mask), ...]``: ``kind`` is
``f64``, ``i64``, ``bool`` or ``str``; ``values`` a NumPy array that owns the Rust buffer
(``str``: a list, ``None`` for an empty cell); ``mask`` a boolean array, true where an
integer or boolean value is missing, or ``None``. See docs/python.md for the dtypes.
"""

from __future__ import annotations

from typing import Any, List, Optional, Tuple

Columns = List[Tuple[str, str, Any, Optional[Any]]]


def to_pandas(cols: Columns):
    """A DataFrame: float64, int64 (``Int64`` with missing values), bool (``boolean`` with
    missing values) and ``string`` (pandas' StringDtype, ``<NA>`` for an empty cell)."""
    import pandas as pd

    data = {}
    for name, kind, values, mask in cols:
        if kind == "str":
            data[name] = pd.array(values, dtype="string")
        elif mask is not None and kind == "i64":
            data[name] = pd.arrays.IntegerArray(values, mask)
        elif mask is not None:
            data[name] = pd.arrays.BooleanArray(values, mask)
        else:
            data[name] = values
    return pd.DataFrame(data, copy=False)


def to_arrow(cols: Columns):
    """A pyarrow Table: float64 and int64/bool columns without missing values wrap the NumPy
    buffer without a copy; text columns are ``string`` (null for an empty cell)."""
    import pyarrow as pa

    arrays, names = [], []
    for name, kind, values, mask in cols:
        if kind == "str":
            arrays.append(pa.array(values, type=pa.string()))
        elif mask is not None:
            arrays.append(pa.array(values, mask=mask))
        else:
            arrays.append(pa.array(values))
        names.append(name)
    return pa.Table.from_arrays(arrays, names=names)
