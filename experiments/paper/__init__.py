"""The paper layer: figures and their analysis, drawn offline from recordings and sweeps.

Installed as the top-level package ``ikaros_paper`` (``experiments/paper/`` by
``[tool.setuptools.package-dir]`` in ``pyproject.toml``), next to the sweep specs in
``experiments/`` that produce what it draws.  It depends on the kernel (``ikaros_py``)
and reads recordings by the instance names of the paper's graphs; neither the kernel
nor the module library imports it.  Each figure is a function
``plot(recording_or_sweep, out_path) -> dict`` of numbers, registered as an entry
point of the group ``ikaros_py.figures`` in ``pyproject.toml`` (a third party adds a
figure the same way).
"""
