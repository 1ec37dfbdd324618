"""Typed errors of the sysid tool. The CLI maps them to exit codes: 2 bad input (corrupted,
truncated or empty tlog, bad option), 3 not identifiable (no or too little excitation)."""
from tools.flightplot.errors import EmptyLogError, TlogFormatError  # noqa: F401  (re-exported)


class SysidError(Exception):
    """Base of every input error of the tool (exit code 2)."""


class NotIdentifiableError(SysidError):
    """The data cannot determine the model: no chirp segment, too little input power, or a
    rank-deficient sensitivity. Never accompanied by numbers (exit code 3)."""

    def __init__(self, what, reason):
        self.what, self.reason = what, reason
        super().__init__(f"{what}: not identifiable: {reason}")
