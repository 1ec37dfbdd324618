"""Controller synthesis for akro (thesis ch. 7): H-infinity mixed-sensitivity design of every loop,
Hankel-singular-value order reduction, unscaling, Tustin discretisation and the controller files
`params/controllers_{50,100,200}hz.toml` the daemon flies with.

Run from the workspace root: `.venv/bin/python -m tools.synth` (see README.md).
"""

__all__ = ["SynthError"]

from .errors import SynthError  # noqa: E402
