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


def _text_array(codes, cats):
    """A dictionary-encoded text column as pandas' ``string`` array: the distinct texts are
    made an array once and taken by code (``-1``: missing), no work per row in Python
    (``StringArray(objects)`` would check every row). With the Arrow-backed ``string``
    (pandas' default storage when pyarrow is installed) the take is Arrow's, into the
    array type ``string`` makes; otherwise pandas' take on the object-backed array."""
    import pandas as pd

    if pd.StringDtype().storage == "pyarrow":
        import pyarrow as pa

        if not cats:  # every cell missing (a column of empty texts)
            return pd.arrays.ArrowStringArray(pa.nulls(len(codes), pa.large_string()))
        taken = pa.array(list(cats), pa.large_string()).take(pa.array(codes, mask=codes < 0))
        return pd.arrays.ArrowStringArray(taken)
    return pd.array(list(cats), dtype="string").take(codes, allow_fill=True)


def _block_frame():
    """``pandas.api.internals.create_dataframe_from_blocks`` (pandas >= 3.0), else None."""
    try:
        from pandas.api.internals import create_dataframe_from_blocks
    except ImportError:
        return None
    return create_dataframe_from_blocks


def _array(kind, values, extra):
    import pandas as pd

    if kind == "str":
        return _text_array(values, extra)
    if extra is not None and kind == "i64":
        return pd.arrays.IntegerArray(values, extra)
    if extra is not None:
        return pd.arrays.BooleanArray(values, extra)
    return values


def to_pandas(cols: Columns):
    """A DataFrame: float64, int64 (``Int64`` with missing values), bool (``boolean`` with
    missing values) and ``string`` (pandas' StringDtype, ``<NA>`` for an empty cell).

    NumPy columns are not copied: with pandas >= 3.0 each becomes a block of the frame as it
    is (``create_dataframe_from_blocks``, no inference, no consolidation); older pandas build
    it from a dict with ``copy=False``."""
    import numpy as np
    import pandas as pd

    arrays = [_array(kind, values, extra) for _, kind, values, extra in cols]
    names = [c[0] for c in cols]
    from_blocks = _block_frame()
    if from_blocks is None or not cols:
        return pd.DataFrame(dict(zip(names, arrays)), copy=False)
    blocks = [
        (a.reshape(1, -1) if isinstance(a, np.ndarray) else a, np.array([k], dtype=np.intp))
        for k, a in enumerate(arrays)
    ]
    return from_blocks(blocks, index=pd.RangeIndex(len(arrays[0])), columns=pd.Index(names))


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
