"""SIGINT/SIGTERM handling (flutter.app.signals): raised at once in our code, deferred to a safe
point inside an import or a finalizer (where raising would break an extension module's
initialization or be dropped), delivered again when C code dropped its exception."""
import importlib
import os
import signal
import sys
import threading
import types
import weakref

import pytest

from flutter.app import signals


@pytest.fixture
def handlers():
    previous = signals.install()
    yield
    signals.restore(previous)
    signals._pending.clear()


def test_sigterm_in_our_code_raises_terminated_at_once(handlers):
    with pytest.raises(signals.Terminated):
        os.kill(os.getpid(), signal.SIGTERM)
        for _ in range(10_000):   # the handler runs at the next bytecode boundary
            pass
    signals.check()   # nothing left pending


def test_a_signal_during_an_import_is_deferred_until_the_import_is_done(handlers, tmp_path, monkeypatch):
    """Deferred inside the import, raised right after it without any ``check()``: the timer thread
    delivers it again (``_redeliver``) until it lands outside the import (a long step reports its
    progress only after seconds). The module waits for two redeliveries inside the import; after it,
    a wait on an event that nothing sets is ended by the next redelivery."""
    redelivered = []
    twice = threading.Event()
    original = signals._redeliver

    def counted(*args):
        redelivered.append(True)
        if len(redelivered) == 2:
            twice.set()
        original(*args)

    monkeypatch.setattr(signals, "_redeliver", counted)
    import builtins

    monkeypatch.setattr(builtins, "SIGNALS_TEST_TWICE", twice, raising=False)
    (tmp_path / "signals_during_import.py").write_text(
        "import builtins, os, signal\nos.kill(os.getpid(), signal.SIGTERM)\n"
        "REDELIVERED_INSIDE = builtins.SIGNALS_TEST_TWICE.wait(60)\nDONE = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(signals.Terminated):
        importlib.import_module("signals_during_import")
        threading.Event().wait(60)   # only a signal ends this wait early: the next redelivery raises here
    module = sys.modules.pop("signals_during_import")
    assert module.DONE and module.REDELIVERED_INSIDE   # finished initializing, redelivered inside it
    assert len(redelivered) >= 3 and not signals._pending
    signals.check()   # nothing left pending


def test_a_sigint_in_a_finalizer_is_raised_at_the_next_check(handlers):
    class Finalized:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)
            sum(range(10000))

    obj = Finalized()
    with pytest.raises(KeyboardInterrupt):
        del obj   # the KeyboardInterrupt would be printed and dropped if raised inside __del__
        signals.check()   # raised here (or by the redelivery, if that comes first)
    signals.check()


def test_a_second_sigint_while_the_first_is_deferred_stops_the_import_at_once(handlers, tmp_path, monkeypatch):
    """Two SIGINTs inside an import (a font cache being built): the first is deferred, the second
    raises KeyboardInterrupt there, so the import stops before its next statement (the CLI then
    exits 130), as a second Ctrl-C does in pytest and IPython."""
    (tmp_path / "two_sigints_during_import.py").write_text(
        "import os, signal\nos.kill(os.getpid(), signal.SIGINT)\nx = sum(range(10000))\n"
        "os.kill(os.getpid(), signal.SIGINT)\nx = sum(range(10000))\nimport builtins\n"
        "builtins.REACHED_AFTER_SECOND_SIGINT = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import builtins

    with pytest.raises(KeyboardInterrupt):
        importlib.import_module("two_sigints_during_import")
    assert not hasattr(builtins, "REACHED_AFTER_SECOND_SIGINT")
    assert "two_sigints_during_import" not in sys.modules
    signals.check()   # nothing left pending: the interrupt was delivered, not deferred again


@pytest.mark.parametrize("second, code, line", [
    (signal.SIGINT, 130, "flutter-analysis: interrupted (SIGINT) twice; stopped at once"),
    (signal.SIGTERM, 143, "flutter-analysis: terminated (SIGTERM) twice; stopped at once")])
def test_a_second_signal_in_a_finalizer_ends_the_process_at_once(handlers, monkeypatch, capfd, second, code, line):
    """In a finalizer a raised exception would be printed and dropped, so a second signal while
    the first is deferred ends the process at once with the signal's status and one line. Two
    deliveries are simulated by calling the handler from a frame named ``__del__``; os._exit is
    replaced by one that raises, so that the test survives it."""
    exits = []

    def fake_exit(status):
        exits.append(status)
        raise SystemExit(status)

    monkeypatch.setattr(signals.os, "_exit", fake_exit)

    def __del__():   # the handler sees this frame as a finalizer
        signals._handler(signal.SIGINT, sys._getframe())
        assert signals._pending == [signal.SIGINT] and exits == []   # the first is deferred
        signals._handler(second, sys._getframe())
        exits.append("not reached")

    with pytest.raises(SystemExit):
        __del__()
    assert exits == [code]
    assert capfd.readouterr().err.strip() == line
    assert not signals._pending


def test_a_signal_whose_exception_a_weakref_callback_drops_is_delivered_again(handlers, capfd):
    """Python drops an exception raised inside a weakref callback (it reports it through
    ``sys.unraisablehook`` and goes on): the handler's KeyboardInterrupt raised there was lost,
    with a traceback on stderr, and the run went on to its end. The hook records it again; the
    next redelivery raises it where the program is, here in a wait that nothing else ends."""
    class Thing:
        pass

    def callback(ref):
        os.kill(os.getpid(), signal.SIGINT)
        for _ in range(10_000):   # the handler runs here, inside the callback
            pass

    thing = Thing()
    ref = weakref.ref(thing, callback)
    with pytest.raises(KeyboardInterrupt):
        del thing                      # the callback runs: its KeyboardInterrupt is dropped
        threading.Event().wait(60)     # only the redelivery ends this wait early
    assert ref() is None and not signals._pending
    assert "Exception ignored" not in capfd.readouterr().err
    signals.check()   # nothing left pending


def test_other_dropped_exceptions_still_reach_the_hook_found_at_install(handlers, monkeypatch):
    seen = []
    monkeypatch.setattr(signals, "_hooks", [seen.append])
    dropped = types.SimpleNamespace(exc_type=ValueError, exc_value=ValueError("x"), exc_traceback=None,
                                    err_msg=None, object=None)
    signals._unraisable(dropped)
    assert seen == [dropped] and not signals._pending


def test_a_redelivery_left_from_an_earlier_install_does_not_swallow_the_next_signal():
    """A redelivery that lands after ``restore`` leaves its mark set; the next ``install`` took its
    first signal for that redelivery and dropped it (a test of the dropped-exception rule failed so
    under load, after a test whose deferred signal was raised while its redelivery was on the way)."""
    signals._redelivery.set()   # an earlier install's redelivery, arrived after its restore
    previous = signals.install()
    try:
        with pytest.raises(signals.Terminated):
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(10_000):   # the handler runs at the next bytecode boundary
                pass
    finally:
        signals.restore(previous)
    assert not signals._redelivery.is_set() and not signals._pending


def test_a_late_redelivery_of_an_earlier_install_is_not_sent():
    """A timer scheduled under one install that fires under the next (late on a loaded machine)
    sent its signal into it: the dropped-exception test then lost its own signal to it."""
    previous = signals.install()
    stale = signals._generation[0]
    signals.restore(previous)
    previous = signals.install()
    try:
        signals._pending.append(signal.SIGTERM)   # this install's own deferred signal
        signals._redeliver(stale)                   # the earlier install's timer, late
        for _ in range(10_000):                     # a delivery would raise Terminated here
            pass
        assert not signals._redelivery.is_set() and signals._pending == [signal.SIGTERM]
    finally:
        signals._pending.clear()
        signals.restore(previous)
