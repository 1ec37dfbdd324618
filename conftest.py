"""Suite-wide pytest hooks (every tests folder below this one).

scripts/test.sh runs the suite on two pytest-xdist workers (`-n 2 --dist loadfile`: a file's tests,
and so its module fixtures, stay on one worker). Most tests wait on simulated time that the daemon
paces, and need little CPU; a test marked `serial` measures or waits on wall time (a reply within
so many seconds, a rate per wall second, a MAVProxy session with its wall-clock timeouts) and runs
with no other test beside it: it takes an exclusive lock, every other test a shared one. Without
xdist (a plain `pytest`, one process) the marker changes nothing."""
import fcntl
import os
import tempfile

import pytest


def pytest_configure(config):
    config.addinivalue_line("markers", "serial: measures or waits on wall time: under pytest-xdist no other test runs beside it")


class _Locks:
    """A readers-writer lock across the xdist workers of one run (flock on two files), writers
    first: a serial test takes the turnstile, then the lock exclusively, so that no new test starts
    while it waits for the running ones to end."""

    def __init__(self, run_id):
        base = os.path.join(tempfile.gettempdir(), f"pytest-serial-{run_id}")
        self.turnstile = open(base + ".turnstile", "a")
        self.lock = open(base + ".lock", "a")
        self.held = None  # "serial" or "shared"

    def acquire(self, serial):
        if serial:
            fcntl.flock(self.turnstile, fcntl.LOCK_EX)
            fcntl.flock(self.lock, fcntl.LOCK_EX)
            self.held = "serial"
        else:
            fcntl.flock(self.turnstile, fcntl.LOCK_EX)
            fcntl.flock(self.turnstile, fcntl.LOCK_UN)
            fcntl.flock(self.lock, fcntl.LOCK_SH)
            self.held = "shared"

    def release(self):
        fcntl.flock(self.lock, fcntl.LOCK_UN)
        if self.held == "serial":
            fcntl.flock(self.turnstile, fcntl.LOCK_UN)
        self.held = None


_locks = None


def _is_serial(item):
    return item is not None and item.get_closest_marker("serial") is not None


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    """Setup (module and session fixtures included), call and teardown of a test under the lock.
    A worker keeps the exclusive lock over consecutive serial tests; a shared one is given back
    after each test, so that a waiting serial test gets its turn."""
    global _locks
    workerinput = getattr(item.config, "workerinput", None)
    if workerinput is None:
        yield
        return
    if _locks is None:
        _locks = _Locks(workerinput["testrunuid"])
    serial = _is_serial(item)
    if _locks.held != ("serial" if serial else "shared"):
        if _locks.held is not None:
            _locks.release()
        _locks.acquire(serial)
    try:
        yield
    finally:
        if not (serial and _is_serial(nextitem)):
            _locks.release()
