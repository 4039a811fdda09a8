"""The tutorial (examples/tutorial.py) runs end to end and writes its figures."""

import importlib.util
import os
import pathlib
import subprocess
import sys

from conftest import EXAMPLES

FIGURES = ["lqr_tuning.png", "region_counts.png", "partition.png", "partition_r2.png", "closed_loop.png",
           "fj_step.png", "fj_partition.png"]


def test_tutorial_runs_and_writes_pngs(tmp_path):
    # As a user runs it: a separate interpreter with the same module path.
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, str(EXAMPLES / "tutorial.py"), str(tmp_path)], env=env,
                          capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-4000:]
    for name in FIGURES:
        data = (tmp_path / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 2000, name
    assert (tmp_path / "double_integrator.empc").stat().st_size > 0
    assert "max |u0 explicit - u0 online|" in proc.stdout


def test_tutorial_results(tmp_path):
    spec = importlib.util.spec_from_file_location("tutorial", EXAMPLES / "tutorial.py")
    tutorial = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tutorial)
    res = tutorial.main(str(tmp_path / "out"))
    # The MPC respects the speed limit that the saturated DLQR violates.
    assert res["lqr_violations"] > 0
    assert res["mpc_violations"] == 0
    assert res["max_error"] < 1e-6
    counts = res["region_counts"]
    assert counts[1] < counts[6] and all(c > 0 for c in counts.values())
    assert pathlib.Path(tmp_path / "out" / "closed_loop.png").exists()
    # The one-call design on the same plant finds the regions of the step-by-step solves.
    assert res["design_regions"][2] == counts[2] and res["design_regions"][3] == counts[3]
    assert res["design_figures_drawn"]
    assert pathlib.Path(tmp_path / "out" / "design" / "partition_slice.png").exists()
