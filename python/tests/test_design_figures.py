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
    assert written == (source_dir / "apps" / "empc" / "design_figures.py").read_bytes()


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
