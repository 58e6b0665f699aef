import textwrap
from pathlib import Path

import pytest

HERE = Path(__file__).parent


@pytest.fixture
def write(tmp_path):
    """write("name.yaml", text) -> Path; dedents the text."""

    def _write(name, text):
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text).lstrip("\n"))
        return path

    return _write


@pytest.fixture
def plugin_file():
    return HERE / "kernel" / "plugins" / "kernel_modules.py"
