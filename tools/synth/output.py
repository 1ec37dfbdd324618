"""Writing the controller files `controllers_<rate>hz.toml` (TOML by hand: a tiny, exact
subset — tables, strings, floats printed with 17 significant digits, arrays) and comparing two
such files numerically (the staleness test)."""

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


def compare(a_text: str, b_text: str, rtol: float = 1e-6, atol: float = 1e-9) -> list[str]:
    """Differences between two controller files: keys missing on either side, strings that
    differ, numbers that differ by more than atol + rtol·|b|. Empty list when equal."""
    diffs: list[str] = []

    def walk(a, b, path):
        if isinstance(a, dict) and isinstance(b, dict):
            for k in sorted(set(a) | set(b)):
                if k not in a or k not in b:
                    diffs.append(f"{path}.{k}: only in {'committed' if k in b else 'regenerated'}")
                else:
                    walk(a[k], b[k], f"{path}.{k}")
        elif isinstance(a, list) and isinstance(b, list):
            if len(a) != len(b):
                diffs.append(f"{path}: length {len(a)} != {len(b)}")
            else:
                for i, (x, y) in enumerate(zip(a, b)):
                    walk(x, y, f"{path}[{i}]")
        elif isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
            if math.isnan(a) and math.isnan(b):
                return
            if math.isinf(a) or math.isinf(b):
                if a != b:
                    diffs.append(f"{path}: {a} != {b}")
                return
            if abs(a - b) > atol + rtol * abs(b):
                diffs.append(f"{path}: {a!r} != {b!r}")
        elif a != b:
            diffs.append(f"{path}: {a!r} != {b!r}")

    walk(tomllib.loads(a_text), tomllib.loads(b_text), "")
    return diffs
