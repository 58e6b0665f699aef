"""examples/quickstart.ipynb runs top to bottom and shows what it says it shows."""
import json
import os
import sys
from pathlib import Path

import nbclient
import nbformat
import numpy as np

from ikaros_py import load_recording

NOTEBOOK = Path(__file__).parents[2] / "examples" / "quickstart.ipynb"


def outputs(cell):
    text, kinds = [], set()
    for out in cell.get("outputs", []):
        kinds.update(out.get("data", {}))
        text.append(str(out.get("text", "")))
        text.append(str(out.get("data", {}).get("text/plain", "")))
    return "\n".join(text), kinds


def tagged(nb, tag):
    (cell,) = [c for c in nb.cells if tag in c.get("metadata", {}).get("tags", [])]
    return cell


def this_interpreters_kernel(root: Path, monkeypatch):
    """A 'python3' kernelspec running this interpreter, found first: a user-wide spec of another
    environment (`ipykernel install --user` elsewhere) must not run the notebook."""
    spec = root / "kernels" / "python3"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "Python 3", "language": "python"}))
    monkeypatch.setenv("JUPYTER_PATH", str(root))


def test_the_quickstart_notebook_runs_in_a_fresh_kernel(tmp_path, monkeypatch):
    this_interpreters_kernel(tmp_path / "jupyter", monkeypatch)
    monkeypatch.delenv("MPLBACKEND", raising=False)       # the kernel's own inline backend, as in Jupyter
    work_root = tmp_path / "tmp"
    work_root.mkdir()
    monkeypatch.setenv("TMPDIR", str(work_root))         # the notebook's temporary directory lands here
    nb = nbformat.read(NOTEBOOK, as_version=4)
    assert not any(c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit it without outputs"
    # the kernel of this interpreter (ipykernel's native 'python3'), started in examples/ as Jupyter would
    client = nbclient.NotebookClient(nb, timeout=180, kernel_name="python3",
                                     resources={"metadata": {"path": str(NOTEBOOK.parent)}})
    client.execute()                                      # raises CellExecutionError on any failing cell
    # every cell that draws shows its image: a figure of the paper layer drawn earlier must not
    # have switched the kernel's inline backend off (later plots came out blank)
    drawing = [c for c in nb.cells if c.cell_type == "code" and any(
        call in c.source for call in (".plot(", "display(Image", "plt.", "imshow("))]
    assert len(drawing) >= 2 and ".plot(" in drawing[-1].source       # a plain plot after the paper figure
    for cell in drawing:
        assert "image/png" in outputs(cell)[1], f"no image from the cell:\n{cell.source[:200]}"
    (work,) = [p for p in work_root.iterdir() if p.name.startswith("ikaros-quickstart-")]
    assert (work / "car" / "meta.json").is_file() and (work / "fig3.png").stat().st_size > 10_000
    text, kinds = outputs(tagged(nb, "fig3"))
    assert "image/png" in kinds                            # Fig. 3 inline
    assert "error_mean_px" in text and "certainty_min" in text
    all_text = "\n".join(outputs(c)[0] for c in nb.cells if c.cell_type == "code")
    assert "SpeedMeter: ok" in all_text                    # the plugin written in a cell passes check
    assert "the copied graph ran" in all_text
    text, _ = outputs(tagged(nb, "pandas"))
    assert "speed.speed" in text and "scene.true_position[0]" in text
    assert os.path.isfile(work / "car_speed.yaml") and (work / "car_speed" / "meta.json").is_file()
    # the module written in the notebook measured the car's speed: |step| / tick_duration, smoothed
    rec = load_recording(work / "car_speed")
    step = np.hypot(*np.diff(rec["scene.true_position"], axis=0).T) / rec.meta["tick_duration"]
    speed = rec["speed.speed"][1:, 0]
    assert 20 < np.median(speed) < 1000 and abs(np.median(speed) / np.median(step) - 1) < 0.05
