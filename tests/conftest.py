"""Suite-wide set-up."""

from __future__ import annotations

import signal

# A runner may start the suite with SIGINT ignored (a background job of a non-interactive shell does). An ignored
# SIGINT survives exec into every child, so the Ctrl-C tests (interrupt a run, a sweep, a study, then resume) would
# send a signal nobody hears. Give this process Python's own handler back; children then start with the default.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
