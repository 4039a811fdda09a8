"""MPC stage through Python: FJ-N condensing sizes, names, and the QP against a direct rollout."""

import numpy as np
import pytest

import empc


def test_fj5_condensed_sizes_and_names():
    cm = empc.condense(empc.flexible_joint_benchmark(5))
    qp = cm.qp
    assert (qp.n, qp.m, qp.p) == (5, 40, 6)
    assert qp.H.shape == (5, 5) and qp.F.shape == (5, 6) and qp.A.shape == (40, 5) and qp.B.shape == (40, 6)
    assert list(qp.parameter_names) == ["theta", "alpha", "dtheta", "dalpha", "u_prev", "r"]
    lay = cm.layout
    assert (lay.x_offset, lay.nx, lay.u_prev_offset, lay.nu_prev, lay.r_offset, lay.nr) == (0, 4, 4, 1, 5, 1)
    assert lay.size == 6 and cm.nu == 1 and cm.n_blocks == 5 and not cm.has_slack
    lb = np.array([-0.87, -0.61, -np.inf, -np.inf, -1.65, -0.87])
    np.testing.assert_array_equal(qp.theta_lb, lb)
    np.testing.assert_array_equal(qp.theta_ub, -lb)
    np.testing.assert_allclose(cm.Mx[:, 0], [1, 0, 0, 0], atol=1e-9)
    np.testing.assert_allclose(qp.H, qp.H.T, atol=1e-12)
    assert np.min(np.linalg.eigvalsh(qp.H)) > 0


def rollout_cost(p, P, x0, r, U):
    """Cost and constraint values of FJ-N by direct simulation (independent of condensing)."""
    A, B, C = p.model.A, p.model.B, p.model.C
    Q, R = p.Q, p.R
    xref = np.array([r, 0, 0, 0])
    x, cost, y = x0.copy(), 0.0, []
    for u in U:
        cost += (x - xref) @ Q @ (x - xref) + R[0, 0] * u * u
        x = A @ x + B[:, 0] * u
        y.append(C @ x)
    cost += (x - xref) @ P @ (x - xref)
    return cost, np.array(y)


def test_condensed_qp_matches_direct_rollout():
    N = 5
    p = empc.flexible_joint_benchmark(N)
    cm = empc.condense(p)
    qp = cm.qp
    rng = np.random.default_rng(55)
    for _ in range(20):
        x0 = np.array([rng.uniform(-0.87, 0.87), rng.uniform(-0.61, 0.61), rng.uniform(-20, 20), rng.uniform(-20, 20)])
        up, r = rng.uniform(-1.65, 1.65), rng.uniform(-0.87, 0.87)
        theta = cm.parameter(x0, [up], [r])
        np.testing.assert_array_equal(theta, np.r_[x0, up, r])
        z = rng.uniform(-2, 2, N)
        c1, y1 = rollout_cost(p, cm.P, x0, r, z)
        c0, _ = rollout_cost(p, cm.P, x0, r, np.zeros(N))
        obj = 0.5 * z @ qp.H @ z + (qp.f + qp.F @ theta) @ z
        # The condensed objective is the cost up to the theta-only constant (the cost at z = 0).
        assert obj == pytest.approx(c1 - c0, rel=1e-9, abs=1e-9)
        # Every hard constraint of Eq. 8 is a row of A z <= b + B theta.
        slack = qp.b + qp.B @ theta - qp.A @ z
        du = np.diff(np.r_[up, z])
        feasible = (np.all(np.abs(z) <= 1.65) and np.all(np.abs(du) <= 1.2) and np.all(np.abs(y1[:, 0]) <= 0.87)
                    and np.all(np.abs(y1[:, 1]) <= 0.61))
        assert feasible == bool(np.all(slack >= -1e-12))


def test_mpc_problem_fields_roundtrip():
    p = empc.flexible_joint_benchmark(4)
    assert p.horizon == 4 and p.nx == 4 and p.nu == 1 and p.ny == 2
    p.horizon = 2
    p.move_blocks = [1, 1]
    cm = empc.condense(p)
    assert cm.qp.n == 2 and cm.qp.m == 16
    p.move_blocks = [1, 2]
    with pytest.raises(empc.Error, match="move_blocks|block"):
        empc.condense(p)


def test_terminal_set_keeps_the_two_mass_spring_feasible(source_dir):
    # The LQR's admissible set as terminal constraint: its rows are reported, and from a state where the
    # MPC without it runs into infeasibility, the MPC with it (when it starts feasible) never does.
    rng = np.random.default_rng(5)
    spec = empc.load_spec(str(source_dir / "examples" / "two_mass.toml"))
    results = {}
    for kind in ("none", "lqr"):
        spec.mpc.terminal_set = kind
        cm = empc.condense(spec.mpc)
        assert (cm.terminal_set_rows > 0) == (kind == "lqr")
        q = cm.qp
        A, B = spec.mpc.model.A, spec.mpc.model.B
        started = lost = 0
        for _ in range(400):
            x2 = rng.uniform(-0.5, 0.5)
            x = np.array([x2 + 0.25 * rng.uniform(-1, 1), x2, 0.5 * rng.uniform(-1, 1), 0.55 * rng.uniform(-1, 1)])
            u = np.array([2.0 * rng.uniform(-1, 1)])
            r = np.array([1.5 * rng.uniform(-1, 1)])
            for k in range(60):
                th = np.concatenate([x, u, r])
                res = empc.solve_qp(q.H, q.f + q.F @ th, q.A, q.b + q.B @ th)
                if not res.optimal:
                    lost += k > 0
                    break
                started += k == 0
                u = res.z[:1]
                x = A @ x + B @ u
        results[kind] = (started, lost)
    assert results["none"][1] > 0
    assert results["lqr"][0] > 20 and results["lqr"][1] == 0
    with pytest.raises(empc.Error, match="terminal_set"):
        spec.mpc.terminal_set = "box"
        empc.condense(spec.mpc)
