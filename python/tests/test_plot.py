"""empc.plot: polygon clipping against closed forms, partition slices against point location, PNGs."""

import numpy as np
import pytest

import empc
from empc import plot

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def assert_png(path):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC and len(data) > 2000


def test_clip_polygon_closed_forms():
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert plot.polygon_area(square) == pytest.approx(1.0)
    # x + y <= 1 cuts the unit square in half.
    half = plot.clip_polygon(square, [1, 1], 1)
    assert plot.polygon_area(half) == pytest.approx(0.5)
    # x <= 0.25: a quarter.
    assert plot.polygon_area(plot.clip_polygon(square, [1, 0], 0.25)) == pytest.approx(0.25)
    # Inactive and emptying half-planes.
    assert plot.polygon_area(plot.clip_polygon(square, [1, 0], 5)) == pytest.approx(1.0)
    assert len(plot.clip_polygon(square, [1, 0], -1)) == 0
    # Octagon-ish: clip by four diagonals at distance 0.6 from the centre of [-1, 1]^2.
    box = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], dtype=float)
    for a in ([1, 1], [1, -1], [-1, 1], [-1, -1]):
        a = np.array(a) / np.sqrt(2)
        box = plot.clip_polygon(box, a, 1.0)
    # Area: 4 - 4 corner triangles with legs (2 - sqrt(2)).
    leg = 2 - np.sqrt(2)
    assert plot.polygon_area(box) == pytest.approx(4 - 2 * leg * leg)


def test_slice_on_a_shared_facet_counts_each_point_once():
    # Two boxes in 3-D that share the facet theta3 = 0. A slice at theta3 = 0 meets both in the same
    # square; one of them is drawn. A slice at theta3 = 0.5 meets only the upper one.
    from types import SimpleNamespace

    def box(lo3, hi3):
        E = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], dtype=float)
        e = np.array([1, 1, 1, 1, hi3, -lo3], dtype=float)
        return SimpleNamespace(E=E, e=e, center=np.zeros(3), radius=0.5)

    sol = SimpleNamespace(p=3, regions=[box(-1, 0), box(0, 1)], theta_lb=-np.ones(3), theta_ub=np.ones(3))
    on = plot.slice_polygons(sol, dims=(0, 1), fixed={2: 0.0})
    assert len(on) == 1 and plot.polygon_area(on[0][1]) == pytest.approx(4.0)
    above = plot.slice_polygons(sol, dims=(0, 1), fixed={2: 0.5})
    assert [idx for idx, _ in above] == [1]
    below = plot.slice_polygons(sol, dims=(0, 1), fixed={2: -0.5})
    assert [idx for idx, _ in below] == [0]


def test_slice_polygons_agree_with_point_location(fj3):
    cm, sol = fj3
    fixed = np.array([0.0, 0.0, 0.0, 0.0, 0.3, 0.2])
    polys = plot.slice_polygons(sol, dims=(0, 2), fixed=fixed)
    assert len(polys) > 5
    rng = np.random.default_rng(1)
    law = empc.ExplicitController(sol, cm.nu)
    # Points inside a polygon lie in that region (polygon centroid, shrunk random points).
    for idx, verts in polys:
        c = verts.mean(axis=0)
        for w in rng.uniform(0, 0.9, size=(3, len(verts))):
            w = w / w.sum()
            pt = c + 0.9 * (w @ verts - c)
            theta = fixed.copy()
            theta[0], theta[2] = pt
            assert sol.regions[idx].contains(theta, 1e-7)
    # Conversely, random feasible points of the slice fall inside the polygon of their region.
    lookup = dict(polys)
    hits = 0
    for _ in range(400):
        theta = fixed.copy()
        theta[0], theta[2] = rng.uniform(-0.87, 0.87), rng.uniform(-30, 30)
        r = law.locate(theta)
        if r < 0:
            continue
        hits += 1
        assert r in lookup
        v = lookup[r]
        # Inside the convex polygon: every edge has the point on its left (counter-clockwise order).
        edges = np.roll(v, -1, axis=0) - v
        rel = np.array([theta[0], theta[2]]) - v
        cross = edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0]
        assert np.all(cross >= -1e-6 * np.abs(edges).max()) or np.all(cross <= 1e-6 * np.abs(edges).max())
    assert hits > 50
    # The slice's polygons do not overlap: a random point lies in at most one of them.
    def inside(v, pt):
        edges = np.roll(v, -1, axis=0) - v
        rel = pt - v
        return np.all(edges[:, 0] * rel[:, 1] - edges[:, 1] * rel[:, 0] > 0)
    for _ in range(100):
        pt = np.array([rng.uniform(-0.87, 0.87), rng.uniform(-30, 30)])
        assert sum(inside(v, pt) for _, v in polys) <= 1

def test_partition_time_response_and_counts_write_pngs(tmp_path, fj3, fj_spec_path):
    _, sol = fj3
    fig = plot.partition(sol, dims=(0, 1), fixed={4: 0.0, 5: 0.0}, path=tmp_path / "partition.png")
    assert fig.axes and fig.axes[0].collections
    assert_png(tmp_path / "partition.png")

    spec = empc.load_spec(fj_spec_path, ["mpc.horizon=3"])
    traces = [empc.simulate(spec, "lqr"), empc.simulate(spec, "mpc")]
    fig = plot.time_response(traces, path=tmp_path / "step.png")
    assert len(fig.axes) == 3
    assert_png(tmp_path / "step.png")

    fig = plot.region_counts({3: len(sol.regions), 4: 1183}, reference={4: 1283, 5: 4766},
                             path=tmp_path / "counts.png")
    assert fig.axes
    assert_png(tmp_path / "counts.png")
    plot.region_counts([(1, 3), (2, 10)], kind="line", path=tmp_path / "counts_line.png")
    assert_png(tmp_path / "counts_line.png")
    with pytest.raises(ValueError):
        plot.region_counts({})
    with pytest.raises(ValueError):
        plot.slice_polygons(sol, dims=(1, 1))


def test_time_response_draws_the_chosen_signals_with_units(tmp_path, fj_spec_path):
    spec = empc.load_spec(fj_spec_path)
    tr = empc.simulate(spec, "mpc")
    fig = plot.time_response(tr, signals=["theta", "x:dtheta", "u"], path=tmp_path / "signals.png")
    assert [ax.get_ylabel() for ax in fig.axes] == ["theta [rad]", "dtheta [rad/s]", "u [V]"]
    assert fig.axes[-1].get_xlabel() == "t [s]"
    # the state's samples, not the output's
    np.testing.assert_array_equal(fig.axes[1].lines[0].get_ydata(), tr.x[:, 2])
    assert_png(tmp_path / "signals.png")
    fig = plot.time_response(tr, signals=["alpha"], units={"alpha": "deg"})
    assert fig.axes[0].get_ylabel() == "alpha [deg]"
    with pytest.raises(ValueError, match="no signal 'omega'.*dtheta"):
        plot.time_response(tr, signals=["omega"])


def test_partition_law_and_cost_slices_over_named_parameters(tmp_path, fj3):
    cm, sol = fj3
    fixed = {"dtheta": 0.0, "dalpha": 0.0, "u_prev": 0.0, "r": 0.3}
    fig = plot.partition(sol, x="theta", y="alpha", fixed=fixed, units={"theta": "rad"},
                         path=tmp_path / "part.png")
    assert fig.axes[0].get_xlabel() == "theta [rad]"
    by_index = plot.slice_polygons(sol, (0, 1), {2: 0.0, 3: 0.0, 4: 0.0, 5: 0.3})
    assert len(fig.axes[0].collections[0].get_paths()) == len(by_index)
    assert_png(tmp_path / "part.png")

    # the law's map: every grid value is the controller's answer there (NaN outside)
    box = ((-1.0, 1.0), (-1.0, 1.0))
    fig = plot.law(sol, x="theta", y="r", fixed={"alpha": 0.01}, box=box, resolution=30, path=tmp_path / "law.png")
    mesh = fig.axes[0].collections[0]
    values = np.ma.filled(mesh.get_array(), np.nan).ravel()
    ctl = empc.ExplicitController(sol, 1)
    assert 100 < np.isfinite(values).sum() < 900  # feasible and infeasible parts of the box
    xs, ys = np.linspace(-1.0, 1.0, 30), np.linspace(-1.0, 1.0, 30)
    theta = np.zeros(6)
    theta[1] = 0.01
    for k in (0, 77, 450, 899):
        theta[0], theta[5] = xs[k % 30], ys[k // 30]
        status, u = ctl.evaluate(theta)
        if status == "found":
            assert abs(values[k] - u[0]) < 1e-12
        else:
            assert np.isnan(values[k])
    assert_png(tmp_path / "law.png")

    # the cost surface against the online QP's optimum at one point
    fig = plot.cost(sol, cm, x="theta", y="alpha", fixed={"r": 0.2}, resolution=3, surface=True,
                    box=((-0.1, 0.1), (-0.01, 0.01)), path=tmp_path / "cost.png")
    assert fig.axes[0].name == "3d"
    assert_png(tmp_path / "cost.png")
    qp = cm.qp
    theta = np.array([0.0, 0.0, 0.0, 0.0, 0.0, 0.2])  # the grid's centre point
    res = empc.solve_qp(qp.H, qp.f + qp.F @ theta, qp.A, qp.b + qp.B @ theta)
    z = res.z
    expected = 0.5 * z @ qp.H @ z + (qp.f + qp.F @ theta) @ z
    zs = fig.axes[0].collections[0]._vec[2]  # surface vertices' z values
    assert np.min(np.abs(zs - expected)) < 1e-8 * max(1.0, abs(expected))
    with pytest.raises(ValueError, match="not a parameter"):
        plot.partition(sol, x="omega", y="alpha")
    with pytest.raises(ValueError, match="both x and y"):
        plot.law(sol, x="theta")
