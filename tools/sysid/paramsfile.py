"""Writing the identified airframe: the reference params file copied line by line, with the
`value` and `source` of each identified entry replaced, then read back by the project's loader
(tools/synth/config.py, the reader of params/akroheli.toml in Python) to prove it loads."""
import re
import tomllib
from pathlib import Path

from tools.synth.config import load_params
from tools.synth.errors import SynthError

from .errors import SysidError

ENTRY = re.compile(r'^(?P<key>[a-z0-9_]+)(?P<pad>\s*)=\s*\{\s*value\s*=\s*(?P<value>[^,]+),\s*unit\s*=\s*"(?P<unit>[^"]*)",'
                   r'\s*source\s*=\s*"(?P<source>[^"]*)"\s*\}\s*$')
SECTION = re.compile(r"^\[(?P<name>[a-z0-9_]+)\]\s*$")


def read_reference(path):
    """{section: {key: value}} of a params file (every entry)."""
    try:
        raw = tomllib.loads(Path(path).read_text())
    except FileNotFoundError:
        raise SysidError(f"{path}: reference params file not found") from None
    except tomllib.TOMLDecodeError as e:
        raise SysidError(f"{path}: not valid TOML: {e}") from None
    out = {}
    for sec, tab in raw.items():
        if isinstance(tab, dict):
            out[sec] = {k: float(v["value"]) for k, v in tab.items() if isinstance(v, dict) and "value" in v}
    return out


def _fmt(v):
    return f"{v:.6g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.4e}"


def write_params(reference_path, rows, log_name, out_path):
    """Copy of the reference with `rows` (section, key, value, ci95, kind) substituted."""
    by_key = {(r.section, r.key): r for r in rows}
    lines, section, done = [], None, set()
    for line in Path(reference_path).read_text().splitlines():
        m = SECTION.match(line)
        if m:
            section = m["name"]
        e = ENTRY.match(line)
        if e and (section, e["key"]) in by_key:
            r = by_key[(section, e["key"])]
            if r.kind == "fixed":
                src = f"fixed prior for identification of {log_name} (was: {e['source']})"
            elif r.kind == "realisation":
                src = f"identified: {log_name}, ±{_fmt(r.ci95)} (95 %); one realisation of the identified transfer function"
            elif r.kind == "derived":
                src = f"identified: {log_name}, ±{_fmt(r.ci95)} (95 %), {r.note}"
            else:
                src = f"identified: {log_name}, ±{_fmt(r.ci95)} (95 %)"
            src = src.replace('"', "'")
            line = f'{e["key"]}{e["pad"]}= {{ value = {_fmt(r.value)}, unit = "{e["unit"]}", source = "{src}" }}'
            done.add((section, e["key"]))
        lines.append(line)
    missing = set(by_key) - done
    if missing:
        raise SysidError(f"{reference_path}: entries {sorted(missing)} not found in the reference file")
    Path(out_path).write_text("\n".join(lines) + "\n")
    try:
        load_params(Path(out_path))
    except SynthError as e:
        raise SysidError(f"written params file does not load: {e}") from None
    return out_path
