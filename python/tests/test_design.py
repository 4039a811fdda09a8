"""empc.design: the library's design stage from Python, against the step-by-step calls."""

import json

import pytest

import empc


def test_design_writes_the_folder_and_returns_its_summary(tmp_path, source_dir):
    spec = str(source_dir / "examples" / "double_integrator.toml")
    steps = []
    r = empc.design(spec, str(tmp_path / "d"), horizons=[2], timing_samples=200, figures=False,
                    progress=lambda k, n, title: steps.append((k, n, title)))
    assert [k for k, _, _ in steps if k > 0] == list(range(1, 10))
    assert [t for k, _, t in steps if k == -1] and all(n == 9 for k, n, _ in steps if k > 0)
    assert r.summary == json.loads((tmp_path / "d" / "summary.json").read_text())
    assert not r.figures.drawn and not r.figures.failed
    assert all((tmp_path / "d" / f).is_file() for f in r.files)
    # Step 6's law is the one solve_spec gives at that horizon.
    sol = empc.solve_spec(empc.load_spec(spec, ["mpc.horizon=2"])).solution
    assert r.summary["explicit"]["cases"][0]["regions"] == len(sol.regions)
    assert f"explicit N = 2: {len(sol.regions)} regions" in r.summary_text()
    assert "partition_slice.png" in empc.design_figure_files()


def test_design_refuses_bad_settings_and_writes_nothing(tmp_path, source_dir):
    spec = str(source_dir / "examples" / "double_integrator.toml")
    with pytest.raises(empc.Error, match="horizons"):
        empc.design(spec, str(tmp_path / "bad"), horizons=[0], figures=False)
    with pytest.raises(empc.InputError):
        empc.design(str(tmp_path / "missing.toml"), str(tmp_path / "bad"), figures=False)
    assert not (tmp_path / "bad").exists()
