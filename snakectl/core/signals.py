"""SIGINT and SIGTERM as one exception, so that a run stops the same honest way on either.

:func:`install` makes both signals raise :class:`Signalled` (a ``KeyboardInterrupt``, which the
loops already turn into a run that stops with what it recorded) and notes every signal in
:func:`received`, so that code that caught the exception (e.g. a loop) can still tell a SIGTERM
from a Ctrl-C. Inside :func:`deferred` a signal is only noted: a short write (a summary) then
finishes instead of being cut in half.
"""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager

#: The signals that stop a run, with the summary's ``stop_reason`` for each.
STOP_SIGNALS = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated"}

_received: list[int] = []
_deferring = 0


class Signalled(KeyboardInterrupt):
    """A stop signal arrived (``signum``: SIGINT or SIGTERM)."""

    def __init__(self, signum: int | str = signal.SIGINT, *_more):
        if isinstance(signum, int):
            message = signal.Signals(signum).name
        else:  # re-raised by a library as type(exc)(its own message), as dm_control's mjcf does
            message, signum = str(signum), (_received[-1] if _received else signal.SIGINT)
        super().__init__(message)
        self.signum = int(signum)


def _handler(signum, frame) -> None:
    _received.append(int(signum))
    if not _deferring:
        raise Signalled(signum)


def install() -> dict:
    """Make SIGINT and SIGTERM raise :class:`Signalled` in the main thread (also when the shell
    started the process with SIGINT ignored, as it does for background jobs).

    Returns
    -------
    dict
        The handlers it replaced, for :func:`restore`.
    """
    return {signum: signal.signal(signum, _handler) for signum in STOP_SIGNALS}


def restore(previous: dict) -> None:
    """Put back the handlers :func:`install` replaced (a caller of ``main`` in-process, e.g. a
    test runner, keeps its own)."""
    for signum, handler in previous.items():
        signal.signal(signum, handler if handler is not None else signal.SIG_DFL)


def received() -> tuple[int, ...]:
    """Every stop signal this process has received, in order."""
    return tuple(_received)


def name(signum: int) -> str:
    """``SIGINT`` or ``SIGTERM``."""
    return signal.Signals(signum).name


def exit_status(signum: int) -> int:
    """The shell's status of a process stopped by a signal: 128 + the signal's number (130, 143)."""
    return 128 + int(signum)


@contextmanager
def deferred() -> Iterator[None]:
    """Within the block, a stop signal is noted (:func:`received`) but raises nothing."""
    global _deferring
    _deferring += 1
    try:
        yield
    finally:
        _deferring -= 1


def raise_if_received(since: int) -> None:
    """Raise :class:`Signalled` if a stop signal arrived after the first ``since`` of
    :func:`received`. A loop calls it between its compiled chunks: a signal whose exception was
    swallowed on the way (a handler that runs inside a C library's call into Python, which
    clears the error) would otherwise only be noted, and the run would go on to its end."""
    if len(_received) > since:
        raise Signalled(_received[since])


def arrived_since(since: int) -> bool:
    """Whether a stop signal arrived after the first ``since`` of :func:`received`. A loop asks
    it of an exception other than ``KeyboardInterrupt``: a library that turned the signal's
    exception into one of its own (a callback's error wrapped as ``RuntimeError``) has still
    been interrupted, and the run stops as interrupted, not as failed."""
    return len(_received) > since


@contextmanager
def atomic() -> Iterator[None]:
    """Within the block, a stop signal waits; once the block is done it is raised
    (:class:`Signalled`): the block runs whole or not at all, and the signal is not lost."""
    n = len(_received)
    with deferred():
        yield
    got = _received[n:]
    if got:
        raise Signalled(got[0])


__all__ = [
    "STOP_SIGNALS",
    "Signalled",
    "arrived_since",
    "atomic",
    "deferred",
    "exit_status",
    "install",
    "name",
    "raise_if_received",
    "received",
    "restore",
]
