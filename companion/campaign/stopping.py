"""Stopping a campaign cleanly: SIGTERM (``kill``, a batch system, ``timeout``) and SIGINT (Ctrl-C) become a
``CampaignStopped`` exception in the campaign process, so its executor terminates the runs in flight and the
store keeps every finished run (one committed row each: the campaign resumes with the same command).

Two safety nets around it: a worker watches the campaign process and ends when it has ended, so even a
SIGKILLed campaign leaves no worker running; and the store's write of a result is never cut by a signal (the
signals are held for the length of one write).
"""

from __future__ import annotations

import contextlib
import os
import select
import signal
import threading
import time
from collections.abc import Iterator

#: the signals that stop a campaign
STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT)


class CampaignStopped(BaseException):  # noqa: N818 - like KeyboardInterrupt: not an error of a run
    """A stop signal reached the campaign process (BaseException: no ``except Exception`` swallows it)."""

    def __init__(self, signum: int):
        super().__init__(f"stopped by {signal.Signals(signum).name}")
        self.signum = signum

    @property
    def exit_status(self) -> int:
        return 128 + self.signum  # the shell's convention for a process ended by a signal


@contextlib.contextmanager
def stop_on_signals() -> Iterator[None]:
    """Within the block, SIGTERM and SIGINT raise ``CampaignStopped`` (once: a second signal during the
    clean-up is ignored, so the clean-up completes). A SIGINT that was ignored when the process started (a
    background job of a non-interactive shell) stays ignored, as the shell asked. No-op off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {s: signal.getsignal(s) for s in STOP_SIGNALS}

    def handler(signum, _frame):
        for s in STOP_SIGNALS:
            if saved[s] is not signal.SIG_IGN:
                signal.signal(s, signal.SIG_IGN)
        raise CampaignStopped(signum)

    try:
        for s in STOP_SIGNALS:
            if saved[s] is not signal.SIG_IGN:
                signal.signal(s, handler)
        yield
    finally:
        for s, h in saved.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)


@contextlib.contextmanager
def signals_held() -> Iterator[None]:
    """Hold the stop signals for the block (delivered at its end): one store write is never cut in two."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, STOP_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def exit_with(pid: int) -> None:
    """In a worker process: end this process (SIGTERM to itself) as soon as process ``pid`` (the campaign)
    has ended, however it ended (SIGKILL included). A daemon thread waits on a pidfd (Linux), or polls the pid
    every second elsewhere. A pool worker's parent is the fork server, which itself stays up while a worker
    holds its pipe, so the worker has to watch the campaign process itself."""

    def watch() -> None:
        try:
            fd = os.pidfd_open(pid)
        except (AttributeError, OSError):
            fd = None
        if fd is not None:
            select.select([fd], [], [])  # readable once the process has exited
        else:
            while True:
                try:
                    os.kill(pid, 0)
                except ProcessLookupError:
                    break
                except PermissionError:
                    pass
                time.sleep(1.0)
        os.kill(os.getpid(), signal.SIGTERM)

    threading.Thread(target=watch, name="campaign-watch", daemon=True).start()
