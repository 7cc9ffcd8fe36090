"""``python -m adaptsamp``: the command line."""

import signal
import sys
from types import FrameType

# Ctrl-C stops adaptsamp from its first instant: also when started with SIGINT ignored or
# blocked (both inherited, e.g. from a script's `&`), and during the imports, which take
# seconds, as it does later (exit 130, one line). An interrupt that lands inside a
# library's import can leave it half-built and surface as another error (a RecursionError
# of its lazy loader): after a Ctrl-C, whatever ends the start-up is the interrupt.
_interrupted = False


def _interrupt(signum: int, frame: FrameType | None) -> None:
    global _interrupted
    _interrupted = True
    raise KeyboardInterrupt


signal.signal(signal.SIGINT, _interrupt)
if hasattr(signal, "pthread_sigmask"):
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
try:
    from adaptsamp.cli import main

    code = main()
except BaseException as err:
    if not _interrupted or isinstance(err, SystemExit):
        raise
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # stopping: a second Ctrl-C changes nothing
    print("adaptsamp: interrupted", file=sys.stderr)
    from adaptsamp.cli.command import EXIT_INTERRUPTED, forget_handled_interrupt

    forget_handled_interrupt()
    code = EXIT_INTERRUPTED
sys.exit(code)
