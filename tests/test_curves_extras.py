"""The curves notebook and benchmark script run end to end (small)."""

import json
import os
import pathlib
import subprocess
import sys


ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_bench_curves_small(tmp_path):
    cmd = [sys.executable, str(ROOT / "experiments" / "bench_curves.py"), "--batch", "8",
           "--steps", "5", "--repeats", "1", "--variants", "scan", "--out", str(tmp_path)]
    path = os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])
    env = dict(os.environ, PYTHONPATH=path)
    subprocess.run(cmd, check=True, cwd=ROOT, timeout=900, env=env)
    report = json.loads((tmp_path / "bench_curves.json").read_text())
    assert {r["dtype"] for r in report["results"]} == {"float32", "float64"}
    f32 = next(r for r in report["results"] if r["dtype"] == "float32")
    assert f32["max_translation_diff_vs_float64"] < 1e-4
    assert "ns / curve·step" in (tmp_path / "bench_curves.md").read_text()
