"""Dask preload of the local cluster's workers (``nfa study`` without ``--scheduler``).

A Ctrl-C reaches the whole process group: the ``nfa study`` process handles it (one line
``nfa: interrupted``, the cluster closed, exit 130), so its worker processes ignore SIGINT
instead of each printing a traceback. Workers of an existing cluster are left as they are.
"""
import signal


def dask_setup(worker) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
