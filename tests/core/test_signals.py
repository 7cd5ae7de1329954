"""Interrupts held back over code that would drop them (:func:`walkassist.core.signals.interrupts_deferred`)."""

import os
import signal
import threading

import pytest

from walkassist.core.signals import Terminated, interrupts_deferred, terminate_as_exception


@pytest.fixture(autouse=True)
def python_ctrl_c():
    """Python's own Ctrl-C handler during each test (a test runner's worker may have another)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def test_ctrl_c_in_the_block_is_raised_when_it_ends_not_inside():
    ran = []
    with pytest.raises(KeyboardInterrupt):
        with interrupts_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            ran.append("after the signal")  # a handler that raised would have stopped the block here
    assert ran == ["after the signal"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored


def test_sigterm_as_an_exception_is_deferred_too_and_replaces_the_blocks_own_exception():
    with terminate_as_exception():
        with pytest.raises(Terminated):
            with interrupts_deferred():
                os.kill(os.getpid(), signal.SIGTERM)
                raise ValueError("the block's own error")


def test_without_a_signal_the_block_runs_and_ends_as_usual():
    with interrupts_deferred():
        value = 1
    assert value == 1
    with pytest.raises(ValueError):
        with interrupts_deferred():
            raise ValueError("passes through")


def test_an_ignored_signal_stays_ignored_and_other_threads_are_left_alone():
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        with interrupts_deferred():
            os.kill(os.getpid(), signal.SIGINT)
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, previous)
    seen = []

    def in_a_thread():
        with interrupts_deferred():  # signal.signal is main-thread only: nothing is installed
            seen.append(signal.getsignal(signal.SIGINT))

    thread = threading.Thread(target=in_a_thread)
    thread.start()
    thread.join()
    assert seen == [signal.default_int_handler]
