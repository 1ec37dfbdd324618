"""Writing the controller files `controllers_<rate>hz.toml` (TOML by hand: a tiny, exact
subset — tables, strings, floats printed with 17 significant digits, arrays). Whether a committed
file is stale is staleness.py's question."""

from __future__ import annotations

import math
import tomllib

import numpy as np

FORMAT_VERSION = 1


def _float(x: float) -> str:
    x = float(x)
    if math.isnan(x):
        return "nan"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    s = repr(x)
    return s if ("." in s or "e" in s or "inf" in s) else s + ".0"


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float | np.floating):
        return _float(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(v, np.ndarray):
        v = v.tolist()
    if isinstance(v, list | tuple):
        if v and isinstance(v[0], list | tuple | np.ndarray):
            return "[\n" + "".join("    " + _value(r) + ",\n" for r in v) + "]"
        return "[" + ", ".join(_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v)}")


def dumps(doc: dict, header: str) -> str:
    """doc: {table_path: {key: value}} in order; table paths like "loops.roll.margins"."""
    out = [header.rstrip() + "\n"]
    for path, table in doc.items():
        out.append(f"\n[{path}]\n")
        for k, v in table.items():
            out.append(f"{k} = {_value(v)}\n")
    return "".join(out)
