"""Every notebook in notebooks/ (jupytext percent-format .py) runs as a script, on its small
settings (`SMALL`), and asserts its own results (convergence, agreement with the peers)."""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "notebooks").glob("*.py"))
#: the environment variables that make each notebook small (read by the notebooks)
SMALL = {"CURVES_NOTEBOOK_SAMPLES": "21", "NOTEBOOK_STEPS": "100", "LIETORCH_NOTEBOOK_SMALL": "1"}


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs(path, tmp_path):
    env = dict(os.environ, MPLBACKEND="Agg", **SMALL,
               PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    result = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env,
                            capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, (f"{path.name} failed:\n{result.stdout[-3000:]}\n"
                                    f"{result.stderr[-6000:]}")
