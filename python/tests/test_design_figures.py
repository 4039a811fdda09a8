"""empc design: the figure script it embeds and writes (DIR/figures.py) draws valid PNGs from a design run.

Runs the built CLI (EMPC_CLI, set by ctest) on the flexible joint with --no-figures, then the written
figures.py by hand, as a user redrawing the figures would.
"""

import json
import os
import struct
import subprocess
import sys

import pytest

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def png_size(path):
    """(width, height, bytes) of a PNG file; asserts the signature and the IHDR chunk."""
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC, f"{path.name}: not a PNG file"
    assert data[12:16] == b"IHDR", f"{path.name}: no IHDR chunk"
    width, height = struct.unpack(">II", data[16:24])
    assert data[-8:-4] == b"IEND", f"{path.name}: truncated (no IEND chunk)"
    return width, height, len(data)


@pytest.fixture(scope="module")
def design_dir(tmp_path_factory, source_dir):
    cli = os.environ.get("EMPC_CLI")
    if not cli or not os.path.exists(cli):
        pytest.skip("EMPC_CLI (the built empc binary) is not set")
    out = tmp_path_factory.mktemp("design")
    spec = source_dir / "examples" / "flexible_joint.toml"
    r = subprocess.run([cli, "design", str(spec), "-o", str(out), "--no-figures", "--horizons", "4"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return out


def test_written_script_is_the_embedded_source(design_dir, source_dir):
    written = (design_dir / "figures.py").read_bytes()
    assert written == (source_dir / "python" / "empc" / "design_figures.py").read_bytes()


def test_figures_py_draws_every_figure_as_a_valid_png(design_dir):
    summary = json.loads((design_dir / "summary.json").read_text())
    names = summary["figures"]["files"]
    assert len(names) >= 10 and not summary["figures"]["drawn"]
    assert not [n for n in names if (design_dir / n).exists()]
    r = subprocess.run([sys.executable, str(design_dir / "figures.py"), str(design_dir)], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    for name in names:
        width, height, size = png_size(design_dir / name)
        assert width >= 500 and height >= 200, (name, width, height)
        assert size > 15000, (name, size)  # a drawn figure, not an empty canvas
    # Written atomically: no temporary file is left behind.
    assert not [p.name for p in design_dir.iterdir() if p.name.endswith(".tmp")]


def test_figures_py_exits_3_without_matplotlib(design_dir):
    # -S -I: no site packages, so numpy and matplotlib (Debian's dist-packages) cannot be imported.
    r = subprocess.run([sys.executable, "-S", "-I", str(design_dir / "figures.py"), str(design_dir)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 3, r.stderr
    assert "matplotlib" in r.stderr


def test_figures_py_reports_a_folder_without_summary(tmp_path, design_dir):
    r = subprocess.run([sys.executable, str(design_dir / "figures.py"), str(tmp_path)], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 1
    assert "summary.json" in r.stderr


def drawn_figures(design_dir):
    """Every figure of figures.py as a matplotlib Figure ({file name: figure}), nothing written."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("design_figures_under_test", design_dir / "figures.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    d = mod.Design(str(design_dir))
    figs = {}
    d.save = lambda fig, name: figs.__setitem__(name, fig)
    for name, draw in mod.FIGURES:
        draw(d)
    return figs, d.s


def test_figures_show_the_summary_numbers_with_units(design_dir):
    figs, s = drawn_figures(design_dir)
    # every time axis in seconds, the angles in rad and the input in V (the flexible joint)
    for name in ("dlqr_tuning.png", "closed_loop_step.png", "closed_loop_sine.png", "constraints.png"):
        labels = [ax.get_ylabel() for ax in figs[name].axes]
        assert "theta [rad]" in labels and "u [V]" in labels, (name, labels)
        assert any(ax.get_xlabel() == "t [s]" for ax in figs[name].axes), name
    # the timing bars are the summary's numbers, and the worst case is never below the measured ones
    ax_t = figs["explicit.png"].axes[1]
    heights = [round(p.get_height(), 6) for p in ax_t.patches]
    for c in s["explicit"]["cases"]:
        rt = c["real_time"]
        for key in ("sequential_median_ns", "sequential_costliest_ns", "sequential_worst_case_ns"):
            assert round(rt[key] * 1e-3, 6) in heights, (key, rt[key], heights)
        assert rt["sequential_worst_case_ns"] >= rt["sequential_costliest_ns"]
    # the closed-loop figures draw the explicit laws' differences from the DLQR and from the model, with
    # the largest value in the label equal to the traces'
    step = next(c for c in s["closed_loop"]["cases"] if c["name"] == "step")
    ax_diff = figs["closed_loop_step.png"].axes[1]
    assert ax_diff.get_ylabel() == "difference [rad]"
    labels = [line.get_label() for line in ax_diff.get_lines() if not line.get_label().startswith("_")]
    assert any("- DLQR" in x for x in labels) and any("the model" in x for x in labels), labels
    model_line = next(line for line in ax_diff.get_lines() if "the model" in line.get_label())
    largest = float(model_line.get_label().split("largest ")[1].rstrip(")"))
    assert abs(largest - max(abs(model_line.get_ydata()))) <= 0.01 * largest
    assert step["model_run"]["plant"] == "linear" and step["model_run"]["sensor"] == "ideal"
    # the paper's numbers beside this run's, from the summary
    title = figs["dlqr_tuning.png"]._suptitle.get_text()
    pm = s["dlqr"]["paper_dt"]["metrics"]
    assert "10 % overshoot, settling 1 s" in title and f"{pm['overshoot_percent']:.2g} %" in title, title
