"""Hostile controllers for the reliability tests (importable by scenario files as
``hostile:<Class>`` with ``tests/`` on the path)."""

from __future__ import annotations

import signal
import threading
import time


class Scripted:
    """Commands ``u = 0`` until sample ``at``, then misbehaves (see subclasses)."""

    def __init__(self, at: int = 3, period: float = 0.1, command: str = "u"):
        self.at, self.period, self.command = at, period, command
        self.k = 0

    def reset(self, t0: float) -> None:
        self.k = 0

    def step(self, t, measurements):
        self.k += 1
        if self.k > self.at:
            return self.misbehave(t)
        return {self.command: 0.0}

    def misbehave(self, t):
        raise NotImplementedError


class Hangs(Scripted):
    """Blocks (sleeps for minutes) from sample ``at`` on."""

    def misbehave(self, t):
        time.sleep(600)
        return {self.command: 0.0}


class HangsInReset(Scripted):
    def reset(self, t0: float) -> None:
        time.sleep(600)


class RaisesInReset(Scripted):
    def reset(self, t0: float) -> None:
        raise RuntimeError("calibration table missing")


class Overflows(Scripted):
    """Returns an int too large for a float."""

    def misbehave(self, t):
        return {self.command: 10**400}


class MixedKeys(Scripted):
    """Returns unknown commands whose keys cannot be sorted together."""

    def misbehave(self, t):
        return {1: 0.0, "x": 1.0, (2, 3): 0.5}


class Interrupts(Scripted):
    """Sends SIGINT (Ctrl-C) to its process's main thread at sample ``at``, as a terminal's
    Ctrl-C reaches a process: when the controller runs in the master's watchdog thread, a
    process-directed kill() would be taken by this thread itself, and the main thread would
    see it only once this call returns."""

    def misbehave(self, t):
        signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
        time.sleep(5)          # the interrupt arrives meanwhile
        return {self.command: 0.0}


class BadItems(Scripted):
    """Returns a mapping whose iteration fails (an unforeseen defect in a controller)."""

    class _Broken(dict):
        def items(self):
            raise AttributeError("broken mapping")

    def misbehave(self, t):
        return self._Broken(u=0.0)
