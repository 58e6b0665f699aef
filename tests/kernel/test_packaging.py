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
        if not (ROOT / folder / "__init__.py").is_file():
            # a data-only package (graphs/, experiments/): its files are package-data, and the
            # code folders under it (experiments/paper) are packages of their own
            assert setuptools["package-data"].get(package), f"{package}: no __init__.py and no package-data"
            continue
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


def test_every_module_class_in_the_folder_is_in_the_catalog():
    """Both directions: a class added to modules/ but not to CATALOG is invisible to graphs."""
    import pkgutil

    from ikaros_py.plugins import classes_defined_in
    package = importlib.import_module("ikaros_py.modules")
    catalog = package.CATALOG
    listed = [getattr(importlib.import_module(t.partition(":")[0]), t.partition(":")[2]) for t in catalog.values()]
    bases = {b for cls in listed for b in cls.__mro__[1:]}
    found = {}
    for info in pkgutil.walk_packages(package.__path__, package.__name__ + "."):
        module = importlib.import_module(info.name)
        for cls in classes_defined_in(module):
            if cls not in bases:                     # a shared base class (TargetTracker) is not a module
                found[cls.__name__] = f"{info.name}:{cls.__qualname__}"   # the attribute (ikaros.Add is Add)
    assert len(found) >= 20
    assert found == catalog


def test_an_uninstalled_checkout_says_how_to_install(tmp_path):
    """The kernel copied alone (what `python -m ikaros_py.cli` sees in a checkout that was
    never installed) must not report every built-in class as unknown."""
    import shutil
    import subprocess
    import sys

    import numpy
    shutil.copytree(ROOT / "ikaros_py", tmp_path / "ikaros_py")
    site = str(Path(numpy.__file__).parents[1])     # the dependencies, without the editable install's finder
    proc = subprocess.run([sys.executable, "-S", "-m", "ikaros_py.cli", "validate",
                           str(ROOT / "graphs" / "car_color.yaml")], cwd=tmp_path, capture_output=True,
                          text=True, env={"PYTHONPATH": site, "PATH": ""})
    assert proc.returncode == 2, proc.stderr
    assert "built-in modules (ikaros_py.modules) are not installed" in proc.stderr
    assert "pip install -e ." in proc.stderr and "Traceback" not in proc.stderr
