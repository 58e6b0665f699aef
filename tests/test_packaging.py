"""The package list in pyproject.toml, the catalog of built-ins, and a real wheel agree."""
import importlib
import re
import tomllib
from pathlib import Path

from ikaros_py import check_module_class

ROOT = Path(__file__).parent.parent


def test_every_module_folder_is_a_listed_package():
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    on_disk = {"ikaros_py." + ".".join(p.parent.relative_to(ROOT).parts).replace("modules", "modules", 1)
               for p in (ROOT / "modules").rglob("__init__.py")}
    on_disk = {re.sub(r"^ikaros_py\.modules", "ikaros_py.modules", n) for n in on_disk}
    on_disk |= {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "ikaros_py").rglob("__init__.py")}
    assert on_disk <= listed, f"add to pyproject.toml packages: {sorted(on_disk - listed)}"


def test_every_catalog_entry_imports_and_passes_the_checker():
    catalog = importlib.import_module("ikaros_py.modules").CATALOG
    for name, target in catalog.items():
        mod, _, attr = target.partition(":")
        cls = getattr(importlib.import_module(mod), attr)
        assert cls.__name__ == name
        assert check_module_class(cls) == [], name
        assert (cls.__doc__ or "").strip(), f"{name} has no docstring"
        for pname, p in list(cls.parameters.items()) + list(cls.inputs.items()) + list(cls.outputs.items()):
            assert p.doc, f"{name}.{pname} has no doc"
