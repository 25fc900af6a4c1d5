"""Imported only as the local executor's forkserver preload, never anywhere else.

Makes the forkserver die with the study that started it (PR_SET_PDEATHSIG), so that its
children, the workers, which die with the forkserver (see executors._init_worker), never outlive
a killed study: the workers hold the forkserver's liveness pipe, so it would not exit by itself.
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

import sphlab.run  # noqa: E402,F401
import sphlab.study.executors  # noqa: E402,F401
