"""``working_directory(path)``: run a block with ``path`` as the process's working directory.

Where a file named by a relative path lands: Ikaros's command line runs a model inside its
user-data folder (``-u``), and ``ikaros-py check`` runs each module it tries in a scratch
folder of its own, so that files a module writes under default names do not land in the
user's directory.  The working directory is the process's: not for use from threads.
"""
from __future__ import annotations

import contextlib
import os

__all__ = ["working_directory"]


@contextlib.contextmanager
def working_directory(path):
    old = os.getcwd()
    os.chdir(path)
    try:
        yield
    finally:
        os.chdir(old)
