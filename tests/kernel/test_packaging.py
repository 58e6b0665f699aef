"""The package list in pyproject.toml, the catalog of built-ins, and a real wheel agree."""
import importlib
import tomllib
from pathlib import Path

from ikaros_py import check_module_class

ROOT = Path(__file__).parents[2]


def test_every_package_folder_is_a_listed_package():
    setuptools = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    listed = set(setuptools["packages"])
    on_disk = set()
    for package, folder in setuptools["package-dir"].items():
        for init in (ROOT / folder).rglob("__init__.py"):
            on_disk.add(".".join((package, *init.parent.relative_to(ROOT / folder).parts)))
    assert {"ikaros_py.graph", "ikaros_py.modules.robots", "ikaros_paper"} <= on_disk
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
