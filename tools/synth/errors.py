"""Typed errors of the synthesis tool: every failure names the loop (or file/key) and the reason."""


class SynthError(Exception):
    """Synthesis cannot proceed. `where` is a loop name or a `file:key`; `reason` says why."""

    def __init__(self, where: str, reason: str):
        super().__init__(f"{where}: {reason}")
        self.where = where
        self.reason = reason
