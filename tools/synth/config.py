"""Reading the two inputs of the tool: the airframe parameters (`params/akroheli.toml`, entries
`{ value, unit, source }`, the same file the simulated plant reads) and the synthesis weights
(`tools/synth/weights.toml`, the thesis's scalings and weights with equation numbers)."""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

from .errors import SynthError

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_PARAMS = ROOT / "params" / "akroheli.toml"
DEFAULT_WEIGHTS = Path(__file__).resolve().parent / "weights.toml"

# Parameters the design plants use (section, key); each must be a finite number.
NEEDED_PARAMS = {
    "roll": ["lp", "l_beta1s", "a_beta1s", "a_dlat_star", "k_up", "k_vp"],
    "pitch": ["mq", "m_beta1c", "b_beta1c", "b_dlon_star", "k_uq", "k_vq"],
    "yaw": ["a11", "a12", "a13", "a21", "a22", "a23", "a31", "a32", "a33", "b1", "b2", "b3"],
    "heave": ["zw", "zaz", "zdcol"],
}

LOOP_NAMES = ["pos_1x", "pos_2x", "pos_3x", "vel_1x", "vel_2x", "roll", "pitch", "yaw", "heave"]


def _read_toml(path: Path) -> dict:
    try:
        return tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise SynthError(str(path), "file not found") from None
    except tomllib.TOMLDecodeError as e:
        raise SynthError(str(path), f"not valid TOML: {e}") from None


def load_params(path: Path = DEFAULT_PARAMS) -> dict[str, dict[str, float]]:
    """Returns {section: {key: value}} for the keys the design plants need."""
    raw = _read_toml(path)
    out: dict[str, dict[str, float]] = {}
    for sec, keys in NEEDED_PARAMS.items():
        out[sec] = {}
        for key in keys:
            where = f"{path}:{sec}.{key}"
            entry = raw.get(sec, {}).get(key)
            if entry is None:
                raise SynthError(where, "missing")
            if not isinstance(entry, dict) or "value" not in entry:
                raise SynthError(where, "expected { value, unit, source }")
            value = entry["value"]
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise SynthError(where, f"value {value!r} is not a finite number")
            out[sec][key] = float(value)
    return out


def _finite(where: str, v) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise SynthError(where, f"{v!r} is not a finite number")
    return float(v)


def _vector(where: str, v) -> list[float]:
    if not isinstance(v, list) or not v:
        raise SynthError(where, "expected a non-empty list of numbers")
    return [_finite(f"{where}[{i}]", x) for i, x in enumerate(v)]


def load_weights(path: Path = DEFAULT_WEIGHTS) -> dict:
    """Validates the weight file: settings plus one table per loop (schemes see weights.py)."""
    raw = _read_toml(path)
    settings = raw.get("synthesis")
    if not isinstance(settings, dict):
        raise SynthError(f"{path}:synthesis", "missing table")
    s = {
        "rates_hz": _vector(f"{path}:synthesis.rates_hz", settings.get("rates_hz")),
        "gamma_factor": _finite(f"{path}:synthesis.gamma_factor", settings.get("gamma_factor")),
        "gamma_max": _finite(f"{path}:synthesis.gamma_max", settings.get("gamma_max")),
        "reduction_tol_db": _finite(f"{path}:synthesis.reduction_tol_db", settings.get("reduction_tol_db")),
        "step_samples": int(_finite(f"{path}:synthesis.step_samples", settings.get("step_samples"))),
    }
    if s["gamma_factor"] < 1.0:
        raise SynthError(f"{path}:synthesis.gamma_factor", "must be >= 1 (sub-optimality factor)")
    if any(r <= 0 for r in s["rates_hz"]):
        raise SynthError(f"{path}:synthesis.rates_hz", "rates must be positive")
    loops = {}
    for name in LOOP_NAMES:
        t = raw.get(name)
        if not isinstance(t, dict):
            raise SynthError(f"{path}:{name}", "missing loop table")
        loops[name] = t
    unknown = set(raw) - set(LOOP_NAMES) - {"synthesis"}
    if unknown:
        raise SynthError(f"{path}:{sorted(unknown)[0]}", "unknown table")
    return {"synthesis": s, "loops": loops, "path": str(path)}


def number(path: str, loop: str, table: dict, key: str) -> float:
    """One finite number of a loop table, with an error naming loop and key."""
    if key not in table:
        raise SynthError(loop, f"weight file {path}: key '{key}' missing")
    return _finite(f"{loop}: weight file {path}: key '{key}'", table[key])


def vector(path: str, loop: str, table: dict, key: str) -> list[float]:
    if key not in table:
        raise SynthError(loop, f"weight file {path}: key '{key}' missing")
    return _vector(f"{loop}: weight file {path}: key '{key}'", table[key])
