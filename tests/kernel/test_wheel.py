"""The built wheel, installed in a fresh virtual environment, runs the README's main job, a
figure and a short sweep by name from an empty folder (no checkout in sight).

The wheel is built without build isolation when the current environment has setuptools and
wheel (offline), else through pip's isolated build (pip's cache or index).  The fresh venv gets
the runtime dependencies by a .pth line naming the current environment's site-packages: the
wheel's own files come first on sys.path, and a .pth file in a folder named that way is never
run, so the editable install's finder stays out.
"""
import importlib.util
import os
import shutil
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[2]


def _run(cmd, cwd, env=None, timeout=300):
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, env=env, timeout=timeout)
    assert proc.returncode == 0, f"{' '.join(map(str, cmd))}\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return proc


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    base = tmp_path_factory.mktemp("wheel")
    # built from a copy of what the wheel is made of: an in-tree build leaves build/ and
    # *.egg-info in the checkout
    source = base / "source"
    for name in ("pyproject.toml", "README.md"):
        (source / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / name, source / name)
    for folder in ("ikaros_py", "modules", "experiments", "graphs"):
        shutil.copytree(ROOT / folder, source / folder, ignore=shutil.ignore_patterns("__pycache__"))
    flags = ["--no-build-isolation"] if importlib.util.find_spec("wheel") else []   # offline when it can
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", *flags, "-q", "-w", str(base / "dist"), str(source)],
         cwd=base)
    wheel, = (base / "dist").glob("ikaros_py-*.whl")
    env_dir = base / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "--no-index", "-q",
          str(wheel)], cwd=base)
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                     cwd=base).stdout.strip())
    (site / "zz_runtime_deps.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    empty = base / "empty"
    empty.mkdir()
    env = {"PATH": f"{env_dir / 'bin'}:{os.environ.get('PATH', '')}", "HOME": str(base), "MPLBACKEND": "Agg",
           "MPLCONFIGDIR": str(base / "mpl")}
    return env_dir, empty, env


def test_the_wheel_ships_the_graphs_and_runs_from_an_empty_folder(installed):
    env_dir, empty, env = installed
    where = _run(["python", "-c", "import ikaros_py, ikaros_py.builtins as b; print(ikaros_py.__file__); "
                  "print(b.builtin_dir('graphs')); print(b.builtin_dir('experiments'))"], cwd=empty, env=env)
    kernel, graphs, experiments = where.stdout.split()
    assert kernel.startswith(str(env_dir)), kernel                     # the wheel's copy, not the checkout's
    assert graphs.startswith(str(env_dir)) and experiments.startswith(str(env_dir))
    listing = _run(["ikaros-py", "graphs"], cwd=empty, env=env).stdout
    assert "multi_agent" in listing and "fig6" in listing and "car_color" in listing

    # the README's first screen: the main job and its figure, by name
    _run(["ikaros-py", "run", "multi_agent", "--ticks", "500", "--record", "runs/multi", "-q"], cwd=empty, env=env)
    _run(["ikaros-py", "plot", "fig6", "runs/multi", "-o", "fig6.png"], cwd=empty, env=env)
    assert (empty / "fig6.png").stat().st_size > 10_000 and (empty / "fig6.json").is_file()
    # the checkout form of the same command works too, without a checkout
    _run(["ikaros-py", "validate", "graphs/car_color.yaml"], cwd=empty, env=env)

    # a short sweep by name: the spec's graph (../graphs/multi_agent.yaml) inside the package
    _run(["ikaros-py", "sweep", "fig6", "--set", "seeds=1", "--ticks", "500", "--workers", "1", "-q",
          "--plot", "sweep6.png"], cwd=empty, env=env)
    assert (empty / "runs" / "fig6" / "results.csv").read_text().count("\n") > 4
    assert (empty / "sweep6.png").is_file()

    # a copy runs from another folder
    _run(["ikaros-py", "copy", "multi_agent", "mine"], cwd=empty, env=env)
    other = empty / "other"
    other.mkdir()
    _run(["ikaros-py", "run", "../mine/multi_agent.yaml", "--ticks", "5", "-q"], cwd=other, env=env)
    assert sorted(p.name for p in empty.iterdir()) == ["fig6.json", "fig6.png", "mine", "other", "runs",
                                                       "sweep6.json", "sweep6.png"]


def test_the_claims_run_from_the_wheel_with_the_shipped_graphs_and_sweep_specs(installed):
    """ikaros_paper.claims finds its graphs and the fig7 sweep spec through the package, and
    runs its conditions as sweeps, from a folder with no checkout in sight."""
    env_dir, empty, env = installed
    folder = empty.parent / "claims"
    folder.mkdir()
    (folder / "tiny.yaml").write_text("seeds: 1\nticks: 500\ncar_ticks: 300\nworkers: 1\n"
                                      "conditions: [default, fov30, car_color]\n")
    proc = subprocess.run(["python", "-m", "ikaros_paper.claims", "tiny.yaml", "--out", "runs", "-o", "tiny.md"],
                          cwd=folder, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode in (0, 1), proc.stderr[-3000:]              # 1: a claim fails on 500 ticks
    assert "claims hold" in (folder / "tiny.md").read_text()
    assert {p.name for p in (folder / "runs").iterdir()} == {"specs", "multi_agent", "fig7", "car_color"}
    assert (folder / "runs" / "fig7" / "results.csv").read_text().count("\n") > 4
    spec = (folder / "runs" / "specs" / "car_color.yaml").read_text()
    assert str(env_dir) in spec                                       # the wheel's own car_color.yaml
    # a claims spec by its built-in name: checked, then run (here refused before any run: --seeds 0)
    proc = subprocess.run(["python", "-m", "ikaros_paper.claims", "claims", "--seeds", "0", "--out", "r2"],
                          cwd=folder, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 2 and proc.stderr.strip() == "--seeds: must be at least 1, got 0"
