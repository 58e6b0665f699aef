"""docs/numbers.py (the README's numbers, regenerated) runs, in its trimmed --quick mode."""
import importlib.util
import re
from pathlib import Path

SCRIPT = Path(__file__).parents[2] / "docs" / "numbers.py"


def test_the_numbers_script_prints_every_section(capsys, tmp_path):
    spec = importlib.util.spec_from_file_location("readme_numbers", SCRIPT)   # not as `numbers`
    script = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(script)
    assert script.main(["--quick", "--workers", "1", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"measured at commit [0-9a-f]{7}", out)
    assert "## Fig. 3: car_color.yaml" in out and "## Fig. 3: car_motion.yaml" in out
    lap1 = re.search(r"lap 1: certainty minimum ([0-9.]+), mean error ([0-9.]+) px", out)
    assert lap1 and float(lap1.group(1)) < 0.05 and float(lap1.group(2)) > 40      # nothing learned yet
    later = re.search(r"lap 2 on \(\d+ passages\): .* mean error ([0-9.]+) px", out)
    assert later and float(later.group(1)) < 15                                     # learned: through the tunnel
    assert "## trackers: car_uturn.yaml" in out and "kalman_tracker" in out
    rows = re.findall(r"^\| fig6 \| (scout\d) \| ([0-9.]+) ± ", out, re.M)
    assert [r[0] for r in rows] == ["scout1", "scout2", "scout3", "scout4"]
