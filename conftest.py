"""Checked before any test is collected: the tests need the package installed, not just the
folder.  From a checkout that was never installed (or with the virtual environment not
activated) `ikaros_py` itself imports from the folder but `ikaros_py.modules` (mapped from
modules/ by pyproject.toml) does not: say what to do in one line instead of a traceback per file."""
import importlib.util
import sys

import pytest


def pytest_configure(config):
    try:
        found = importlib.util.find_spec("ikaros_py.modules") is not None
    except ImportError:                 # ikaros_py's own dependencies (numpy, ...) are missing too
        found = False
    if not found:
        pytest.exit(f"ikaros-py is not installed for {sys.executable}: activate its virtual environment "
                    "(. .venv/bin/activate) or install it (pip install -e '.[dev]')", returncode=4)
