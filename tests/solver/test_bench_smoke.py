"""The benchmark script runs end to end (a few scenes; its figures are not asserted — it is not a timed test)."""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def test_bench_runs():
    r = subprocess.run([sys.executable, "-m", "solver.bench", "--scenes", "3", "--only",
                        "accuracy,coplanar,outliers,focal"], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    for heading in ("## Accuracy", "## Coplanar", "wrong pairs", "estimate_focal"):
        assert heading in r.stdout


def test_bench_lens_and_real_rows_run():
    r = subprocess.run([sys.executable, "-m", "solver.bench", "--scenes", "3", "--only", "lens,real"], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    for heading in ("## Lens distortion", "k1 known, focal estimated", "k1 k2 estimated with the focal",
                    "k1 ignored (pinhole chords)", "## Real photos", "k1 and focal estimated"):
        assert heading in r.stdout
