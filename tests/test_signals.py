"""SIGINT/SIGTERM handling (flutter.app.signals): raised at once in our code, deferred to a safe
point inside an import or a finalizer (where raising would break an extension module's
initialization or be dropped)."""
import importlib
import os
import signal
import sys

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
    (tmp_path / "signals_during_import.py").write_text(
        "import os, signal\nos.kill(os.getpid(), signal.SIGTERM)\nx = sum(range(10000))\nDONE = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    module = importlib.import_module("signals_during_import")
    assert module.DONE   # the module finished initializing
    with pytest.raises(signals.Terminated):
        signals.check()
    sys.modules.pop("signals_during_import", None)


def test_a_sigint_in_a_finalizer_is_raised_at_the_next_check(handlers):
    class Finalized:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGINT)
            sum(range(10000))

    obj = Finalized()
    del obj   # the KeyboardInterrupt would be printed and dropped if raised inside __del__
    with pytest.raises(KeyboardInterrupt):
        signals.check()
    signals.check()
