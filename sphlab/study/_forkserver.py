"""Imported only as the local executor's forkserver preload, never anywhere else.

Makes the forkserver die with the study that started it (PR_SET_PDEATHSIG), so that its
children, the workers, which die with the forkserver (see executors._init_worker), never outlive
a killed study: the workers hold the forkserver's liveness pipe, so it would not exit by itself.
Ignores SIGTERM, which the study handles (see below).
Also imports what every run needs, once, before the workers are forked from it.
"""

import ctypes
import signal
import sys

if sys.platform.startswith("linux"):
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass
# A SIGTERM sent to every process (a batch system's stop) is the study's to handle: the
# forkserver's death would kill the workers under it and pass for their runs crashing (it
# ignores SIGINT already, as multiprocessing sets it up).
signal.signal(signal.SIGTERM, signal.SIG_IGN)

import sphlab.run  # noqa: E402,F401
import sphlab.study.executors  # noqa: E402,F401
