"""`python -m pytest` with an interpreter that has not got ikaros-py installed: one line saying
to install or activate, not a ModuleNotFoundError per test file."""
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]


def test_pytest_without_the_install_says_install_or_activate(tmp_path):
    # a checkout copy whose interpreter sees pytest and numpy but not the editable install
    for name in ("conftest.py", "pyproject.toml"):
        shutil.copy(ROOT / name, tmp_path / name)
    shutil.copytree(ROOT / "ikaros_py", tmp_path / "ikaros_py")
    (tmp_path / "tests").mkdir()
    (tmp_path / "tests" / "test_x.py").write_text("import ikaros_py.modules\n\ndef test_x():\n    pass\n")
    site = str(Path(pytest.__file__).parents[1])
    proc = subprocess.run([sys.executable, "-S", "-m", "pytest", "-p", "no:cacheprovider", "tests"], cwd=tmp_path,
                          capture_output=True, text=True, env={"PYTHONPATH": site, "PATH": ""})
    assert proc.returncode == 4, proc.stdout + proc.stderr
    said = [line for line in (proc.stdout + proc.stderr).splitlines() if "not installed" in line]
    assert len(said) == 1 and "activate" in said[0] and "pip install -e" in said[0]
    assert "ModuleNotFoundError" not in proc.stdout + proc.stderr
