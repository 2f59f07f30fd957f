"""SIGINT and SIGTERM: end the run in one line, with the previous results intact.

A signal handler runs between two bytecodes of the main thread, wherever it is. Raising there is
safe in our own code (staging folders are removed on the way out), but not while a module is
being imported (an extension module's initialization fails half-way: matplotlib's ft2font was
seen to) or inside a finalizer (the exception is printed and dropped). So the handler raises at
once only outside such frames; inside them it records the signal and delivers it again to the main
thread every ``RETRY_S`` seconds (``signal.pthread_kill`` from a timer thread, which also ends a
blocking call) until it arrives outside them, where it is raised; ``check()``, called at safe
points (every progress report, before the results are moved into place, when a command ends),
raises it there if it comes first. Without the repeated delivery a signal received in an import
waited for the next progress report, which a long step gives only after seconds.

Python also drops an exception raised in a function that C code calls and whose errors it cannot
pass on (a weakref callback during a garbage collection, say, as matplotlib's callback registries
have): it reports it through ``sys.unraisablehook`` ("Exception ignored in ...", several lines)
and goes on. ``install`` hooks that too: the signal's own exception dropped there is recorded
again, without the report, and delivered again as a deferred one, so that it still ends the run
(a signal lost that way left a run going to its end).

A second signal while the first is still deferred stops the program at once, as a second Ctrl-C
does in pytest and IPython (an import that hangs, e.g. matplotlib building its font cache on a
fresh machine, must not hold the user): inside an import it is raised there (the import fails,
the staging folders are removed on the way out, exit status 130 or 143); inside a finalizer,
where a raised exception would be printed and dropped, the process writes its one line and ends
with that status at once (``os._exit``).
"""
from __future__ import annotations

import os
import signal
import sys
import threading

__all__ = ["Terminated", "check", "install", "restore"]


class Terminated(BaseException):
    """SIGTERM, raised in the main thread so that staging folders are cleaned up on the way out."""


_pending: list = []   # signals received at an unsafe point, raised by check() or on redelivery

#: Seconds between the deliveries of a deferred signal (``_redeliver``).
RETRY_S = 0.02

_redelivery = threading.Event()   # set for the delivery that _redeliver sends, cleared by the handler


def _exception(signum):
    return KeyboardInterrupt() if signum == signal.SIGINT else Terminated()


def _unsafe(frame) -> bool:
    """True inside an import (importlib's frozen bootstrap), a finalizer (``__del__``) or the
    unraisable hook (``_unraisable``: what it raises is dropped too)."""
    while frame is not None:
        code = frame.f_code
        if code.co_filename.startswith("<frozen importlib") or code.co_name == "__del__" \
                or code is _unraisable.__code__:
            return True
        frame = frame.f_back
    return False


#: exit status and one-line message of each signal (as flutter.app.cli reports them)
_EXIT = {signal.SIGINT: (130, "interrupted (SIGINT)"), signal.SIGTERM: (143, "terminated (SIGTERM)")}


def _in_finalizer(frame) -> bool:
    while frame is not None:
        if frame.f_code.co_name == "__del__":
            return True
        frame = frame.f_back
    return False


def _exit_now(signum) -> None:
    """End the process at once with the signal's status and one line (a second signal inside a
    finalizer, where an exception would be dropped)."""
    code, what = _EXIT.get(signum, (128 + int(signum), f"signal {int(signum)}"))
    os.write(2, f"flutter-analysis: {what} twice; stopped at once\n".encode())
    os._exit(code)


#: One number per ``install`` and ``restore``: a redelivery scheduled under an earlier one is not
#: sent (a late timer of one install delivered its signal into the next).
_generation = [0]


def _schedule_redelivery() -> None:
    timer = threading.Timer(RETRY_S, _redeliver, args=(_generation[0],))
    timer.daemon = True
    timer.start()


def _redeliver(generation=None) -> None:
    """Deliver the deferred signal to the main thread again (timer thread), unless it was raised
    or the handlers it was deferred under are gone (``generation``)."""
    if _pending and generation == _generation[0]:
        _redelivery.set()
        signal.pthread_kill(threading.main_thread().ident, _pending[0])


def _handler(signum, frame):
    if _redelivery.is_set():   # our own delivery of the deferred signal, not a second one
        _redelivery.clear()
        if not _pending:        # check() raised it meanwhile
            return
        if _unsafe(frame):
            _schedule_redelivery()
            return
        _pending.clear()
        raise _exception(signum)
    if _unsafe(frame) and not _pending:
        _pending.append(signum)   # the first: deferred to the next safe point
        _schedule_redelivery()
        return
    # ours to raise, or a second signal while the first is deferred: stop at once
    if _pending and _in_finalizer(frame):
        _pending.clear()
        _exit_now(signum)
    _pending.clear()
    raise _exception(signum)


def check() -> None:
    """Raise the signal recorded at an unsafe point, if any (KeyboardInterrupt or Terminated)."""
    if _pending:
        signum = _pending[0]
        _pending.clear()
        raise _exception(signum)


#: The signal whose exception each class is (``_unraisable``).
_SIGNALS = {KeyboardInterrupt: signal.SIGINT, Terminated: signal.SIGTERM}


def _unraisable(unraisable) -> None:
    """``sys.unraisablehook`` while installed: a signal's exception that C code dropped (a weakref
    callback, a finalizer) is recorded again and delivered again (``_schedule_redelivery``) instead
    of being reported; anything else goes to the hook found at ``install``."""
    signum = _SIGNALS.get(unraisable.exc_type)
    if signum is None:
        hook = next((h for h in reversed(_hooks) if h is not _unraisable), sys.__unraisablehook__)
        hook(unraisable)
        return
    if not _pending:
        _pending.append(signum)
    _schedule_redelivery()


_hooks: list = []   # the unraisable hook each active install replaced (``restore`` puts it back)


def install():
    """Install the handlers for SIGINT and SIGTERM and the unraisable hook (main thread only);
    returns the previous handlers for ``restore``, or None off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        return None
    _pending.clear()
    _redelivery.clear()   # a redelivery of an earlier install that landed after its restore: stale
    _generation[0] += 1
    _hooks.append(sys.unraisablehook)
    sys.unraisablehook = _unraisable
    return {s: signal.signal(s, _handler) for s in (signal.SIGINT, signal.SIGTERM)}


def restore(previous) -> None:
    """Put back what ``install`` replaced; nothing is left deferred or marked as redelivered."""
    if previous:
        for s, h in previous.items():
            signal.signal(s, h)
        if _hooks:
            sys.unraisablehook = _hooks.pop()
        _pending.clear()
        _redelivery.clear()
        _generation[0] += 1
