"""Thesis-style flight plots (Gerig 2008, ch. 8) and a one-page HTML report from an akrod tlog.

    .venv/bin/python -m tools.flightplot LOG.tlog --out DIR
"""
from .errors import EmptyLogError, FlightplotError, TlogFormatError
from .tlog import Flight, read_tlog

__all__ = ["EmptyLogError", "FlightplotError", "TlogFormatError", "Flight", "read_tlog"]
