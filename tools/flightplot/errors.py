"""Typed errors of the flightplot tool; the CLI maps every one of them to exit code 2."""


class FlightplotError(Exception):
    """Base of every input error the tool reports (exit code 2)."""


class TlogFormatError(FlightplotError):
    """A truncated or corrupted tlog; `offset` is the byte offset of the bad record."""

    def __init__(self, path, offset, reason):
        self.path, self.offset, self.reason = str(path), int(offset), reason
        super().__init__(f"{path}: corrupted or truncated tlog at byte offset {offset}: {reason}")


class EmptyLogError(FlightplotError):
    """A tlog with no bytes, or without any flight data to plot."""

    def __init__(self, path, reason):
        self.path, self.reason = str(path), reason
        super().__init__(f"{path}: empty log: {reason}")
