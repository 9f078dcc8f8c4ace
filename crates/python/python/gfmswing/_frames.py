"""Native columns as pandas DataFrames and pyarrow Tables.

The native module hands a table over as ``[(name, kind, values, extra), ...]``: ``kind`` is
``f64``, ``i64``, ``bool`` or ``str``; ``values`` a NumPy array that owns the Rust buffer.
For ``str`` columns ``values`` are ``int32`` codes into ``extra``, the list of distinct
texts (``-1``: an empty cell, missing); for the others ``extra`` is a boolean mask, true
where an integer or boolean value is missing, or ``None``. See docs/python.md for the dtypes.
"""

from __future__ import annotations

from typing import Any, List, Optional, Tuple

Columns = List[Tuple[str, str, Any, Optional[Any]]]


def _texts(codes, cats, missing):
    """The texts of a dictionary-encoded column as an object array (``missing`` where -1)."""
    import numpy as np

    lut = np.empty(len(cats) + 1, dtype=object)
    lut[: len(cats)] = cats
    lut[len(cats)] = missing
    return lut[codes]


def to_pandas(cols: Columns):
    """A DataFrame: float64, int64 (``Int64`` with missing values), bool (``boolean`` with
    missing values) and ``string`` (pandas' StringDtype, ``<NA>`` for an empty cell)."""
    import pandas as pd

    data = {}
    for name, kind, values, mask in cols:
        if kind == "str":
            data[name] = pd.arrays.StringArray(_texts(values, mask, pd.NA))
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
    try:
        import pyarrow as pa
    except ImportError as e:
        raise ImportError("to_arrow() needs pyarrow: pip install pyarrow") from e

    arrays, names = [], []
    for name, kind, values, mask in cols:
        if kind == "str":
            codes = pa.array(values, mask=values < 0)
            arrays.append(pa.DictionaryArray.from_arrays(codes, pa.array(mask, type=pa.string())).cast(pa.string()))
        elif mask is not None:
            arrays.append(pa.array(values, mask=mask))
        else:
            arrays.append(pa.array(values))
        names.append(name)
    return pa.Table.from_arrays(arrays, names=names)
