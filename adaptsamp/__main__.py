"""``python -m adaptsamp``: the command line."""

import signal
import sys

# Ctrl-C stops adaptsamp from its first instant: also when started with SIGINT ignored or
# blocked (both inherited, e.g. from a script's `&`), and during the imports, which take
# seconds, as it does later (exit 130, one line).
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
if hasattr(signal, "pthread_sigmask"):
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
try:
    from adaptsamp.cli import main
except KeyboardInterrupt:
    print("adaptsamp: interrupted", file=sys.stderr)
    sys.exit(130)

sys.exit(main())
