"""SIGINT, SIGTERM and SIGHUP as one exception, `Interrupted`, raised only where no run file is half-written.

`catching_interrupts()` (the `ghgg` command installs it first thing) turns the three signals into Interrupted. It is
raised at once, except inside `interrupts_deferred()` (a run directory's creation, an iteration's save, the clean-up
of a resume: raised when the block ends), and again by `raise_if_interrupted()` at the loop's safe points: Python
swallows an exception raised inside a callback (JAX's garbage-collection callback runs at any allocation), so a
signal stays pending until it has ended the command. Without `catching_interrupts` nothing changes (library use:
Ctrl-C is Python's KeyboardInterrupt). Only the standard library here, so that the handlers are in place before
JAX or MuJoCo is imported.
"""

from __future__ import annotations

import contextlib
import functools
import signal
import sys
from collections.abc import Iterator

__all__ = ["INTERRUPT_SIGNALS", "Interrupted", "catching_interrupts", "interrupts_deferred", "raise_if_interrupted"]

INTERRUPT_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class Interrupted(BaseException):
    """One of INTERRUPT_SIGNALS arrived; a BaseException, so that no `except Exception` treats it as an error."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(signal.Signals(self.signum).name)

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name

    @property
    def exit_status(self) -> int:
        """128 + the signal's number, as a shell reports a process the signal ended: 130, 143, 129."""
        return 128 + self.signum


class _State:
    pending: int | None = None  # the first signal not yet handled by the command
    deferred = 0  # depth of interrupts_deferred blocks


def _on_signal(signum: int, frame: object) -> None:
    if _State.pending is None:
        _State.pending = signum
    if not _State.deferred:
        raise Interrupted(_State.pending)


def _unraisable(report: sys.UnraisableHookArgs, shown=sys.unraisablehook) -> None:
    """Python's report of an exception it could not raise (it was raised inside a callback), except for an
    Interrupted: that one stays pending and ends the command at the next safe point, in one line."""
    if not isinstance(report.exc_value, Interrupted):
        shown(report)


@contextlib.contextmanager
def catching_interrupts() -> Iterator[None]:
    """Within the block, INTERRUPT_SIGNALS raise Interrupted (see the module docstring); the earlier handlers and
    a clean state come back after it."""
    # A signal ignored from the start stays ignored: `nohup ghgg train ... &` must outlive its terminal.
    earlier = {signum: signal.signal(signum, _on_signal) for signum in INTERRUPT_SIGNALS
               if signal.getsignal(signum) is not signal.SIG_IGN}
    earlier_hook, sys.unraisablehook = sys.unraisablehook, functools.partial(_unraisable, shown=sys.unraisablehook)
    try:
        yield
    finally:
        for signum, handler in earlier.items():
            signal.signal(signum, handler)
        sys.unraisablehook = earlier_hook
        _State.pending, _State.deferred = None, 0


@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """A block that an interrupt must not cut short: it is not begun once one is pending, and otherwise completes
    before the interrupt is raised."""
    raise_if_interrupted()
    _State.deferred += 1
    try:
        yield
    finally:
        _State.deferred -= 1
    raise_if_interrupted()  # reached only when the block ended without an exception


def raise_if_interrupted() -> None:
    """Raise Interrupted if a signal is pending (outside interrupts_deferred): for the safe points of a loop."""
    if _State.pending is not None and not _State.deferred:
        raise Interrupted(_State.pending)
