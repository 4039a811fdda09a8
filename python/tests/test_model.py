"""Model stage through Python: Eq. 7, ZOH, DARE/DLQR, and the DLQR step metrics of the paper."""

import numpy as np
import pytest

import empc

EQ7_A = np.array([[0, 0, 1, 0], [0, 0, 0, 1], [0, 982.8149, -1.7517, 0], [0, -2163.85, 1.7518, 0]])
EQ7_B = np.array([[0], [0], [437.9316], [-437.9316]])
EQ7_C = np.array([[1, 0, 0, 0], [0, 1, 0, 0]])


def expm_taylor(M):
    """Independent matrix exponential: scaling and squaring with a long Taylor series."""
    s = max(0, int(np.ceil(np.log2(max(np.linalg.norm(M, 1), 1e-300) / 0.25))))
    X = M / 2.0**s
    E, term = np.eye(len(M)), np.eye(len(M))
    for k in range(1, 30):
        term = term @ X / k
        E = E + term
    for _ in range(s):
        E = E @ E
    return E


def test_paper_eq7_as_printed():
    sys = empc.flexible_joint_paper_eq7()
    np.testing.assert_array_equal(sys.A, EQ7_A)
    np.testing.assert_array_equal(sys.B, EQ7_B)
    np.testing.assert_array_equal(sys.C, EQ7_C)
    np.testing.assert_array_equal(sys.D, np.zeros((2, 1)))
    assert (sys.nx, sys.nu, sys.ny) == (4, 1, 2)


def test_physical_model_matches_eq7():
    # The default physical parameters reproduce Eq. 7 up to its printed rounding (A42: -2164.0 vs -2163.85).
    sys = empc.flexible_joint()
    np.testing.assert_allclose(sys.A, EQ7_A, rtol=2e-4, atol=1e-12)
    np.testing.assert_allclose(sys.B, EQ7_B, rtol=2e-4)
    np.testing.assert_array_equal(sys.C, EQ7_C)
    # Closed forms of benchmarks/flexible-joint.md.
    p = empc.FlexibleJointParameters()
    assert sys.A[2, 1] == pytest.approx(p.K_s / p.J_hub, rel=1e-12)
    assert sys.A[3, 1] == pytest.approx(-p.K_s * (1 / p.J_hub + 1 / p.J_arm), rel=1e-12)
    assert sys.B[2, 0] == pytest.approx(1 / p.J_hub, rel=1e-12)
    # The motor model changes the input gain (voltage input with back-EMF).
    p.motor_model = True
    assert abs(empc.flexible_joint(p).B[2, 0] - sys.B[2, 0]) > 1.0


def test_zoh_matches_independent_matrix_exponential():
    sys = empc.flexible_joint_paper_eq7()
    for dt in (0.02, 0.002):
        d = empc.discretize_zoh(sys, dt)
        M = np.zeros((5, 5))
        M[:4, :4], M[:4, 4:] = sys.A, sys.B
        E = expm_taylor(M * dt)
        np.testing.assert_allclose(d.A, E[:4, :4], rtol=1e-9, atol=1e-10)
        np.testing.assert_allclose(d.B, E[:4, 4:], rtol=1e-9, atol=1e-12)
        assert d.dt == dt
        np.testing.assert_array_equal(d.C, sys.C)


def test_dlqr_solves_the_riccati_equation():
    d = empc.discretize_zoh(empc.flexible_joint_paper_eq7(), 0.02)
    Q, R = np.diag([10.0, 1, 1, 1]), np.eye(1)
    g = empc.dlqr(d.A, d.B, Q, R)
    A, B, P = d.A, d.B, g.P
    S = B.T @ P @ B + R
    K = np.linalg.solve(S, B.T @ P @ A)
    np.testing.assert_allclose(g.K, K, rtol=1e-8, atol=1e-10)
    dare = A.T @ P @ A + Q - A.T @ P @ B @ K
    assert np.linalg.norm(dare - P) <= 1e-8 * np.linalg.norm(P)
    eig = np.linalg.eigvals(A - B @ g.K)
    assert np.max(np.abs(eig)) < 1.0
    np.testing.assert_allclose(np.sort(np.abs(g.closed_loop_eigenvalues)), np.sort(np.abs(eig)), rtol=1e-9)
    np.testing.assert_allclose(empc.solve_dare(A, B, Q, R), P, rtol=1e-10, atol=1e-10)


def test_dlqr_step_overshoot_ctc_exceeds_tuned(fj_spec_path):
    # The paper's Fig. 3: Q = C'C overshoots clearly more than Q = diag(10, 1, 1, 1).
    tuned = empc.simulate(empc.load_spec(fj_spec_path), "lqr")
    ctc = empc.simulate(empc.load_spec(fj_spec_path, ["mpc.Q=[1.0, 1.0, 0.0, 0.0]"]), "lqr")
    a, b = tuned.metrics, ctc.metrics
    assert tuned.steps == 150 and ctc.steps == 150
    assert a.overshoot_percent < 5.0
    assert b.overshoot_percent > a.overshoot_percent + 2.0
    assert 5.0 < b.overshoot_percent < 9.0  # measured 6.95 % in the C++ test at dt = 0.02
    assert a.rise_time > 2.0 * b.rise_time
    assert a.settling_time < 2.0
    assert a.controller_failures == 0 and b.controller_failures == 0
    assert tuned.y[-1, 0] == pytest.approx(0.5, abs=1e-3)


def test_lqr_trace_matches_a_numpy_rollout(fj_spec_path):
    spec = empc.load_spec(fj_spec_path)
    tr = empc.simulate(spec, "lqr", duration=1.0)
    d = spec.discrete
    K = empc.dlqr(d.A, d.B, spec.mpc.Q, spec.mpc.R).K
    x = np.zeros(4)
    xs, us = [x], []
    for k in range(tr.steps):
        r = 0.5
        u = -K @ (x - np.array([r, 0, 0, 0]))
        u = np.clip(u, -1.65, 1.65)  # the spec's actuator saturation
        us.append(u)
        x = d.A @ x + d.B @ u
        xs.append(x)
    np.testing.assert_allclose(tr.x, np.array(xs), rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(tr.u, np.array(us), rtol=1e-9, atol=1e-10)
    np.testing.assert_allclose(tr.t, np.arange(tr.steps + 1) * 0.02, atol=1e-12)
    assert tr.x.shape == (51, 4) and tr.y.shape == (51, 2) and tr.u.shape == (50, 1) and tr.r.shape == (51,)
    np.testing.assert_allclose(tr.y, tr.x[:, :2])


def test_scalar_weights_and_models_are_one_by_one_matrices():
    # as python-control: R = 1.0 for a single input, the same gain as [[1.0]]
    d = empc.discretize_zoh(empc.flexible_joint_paper_eq7(), 0.02)
    Q = np.diag([1.0, 1.0, 0.0, 0.0])
    K_scalar = empc.dlqr(d.A, d.B, Q, 1.0).K
    K_matrix = empc.dlqr(d.A, d.B, Q, np.array([[1.0]])).K
    np.testing.assert_allclose(K_scalar, K_matrix, rtol=0, atol=0)
    np.testing.assert_allclose(empc.solve_dare(d.A, d.B, Q, 2), empc.solve_dare(d.A, d.B, Q, [[2.0]]))
    # a scalar plant x+ = 0.9 x + u: P solves P = 0.81 P - 0.81 P^2 / (1 + P) + 1 (Q = R = 1)
    P = empc.solve_dare(0.9, 1.0, 1.0, 1.0)[0, 0]
    assert abs(P - (0.81 * P - 0.81 * P * P / (1 + P) + 1)) < 1e-12
    s = empc.DiscreteLti(0.9, 1, None, None, 0.1)
    assert s.A.shape == (1, 1) and s.C.shape == (1, 1)
    mp = empc.flexible_joint_benchmark(4)
    mp.R = 0.5
    assert mp.R.shape == (1, 1) and mp.R[0, 0] == 0.5
    mp.Q[0, 0] = 7.0  # still a view into the problem
    assert mp.Q[0, 0] == 7.0
    with pytest.raises(empc.Error, match="a matrix"):
        empc.dlqr(d.A, d.B, Q, "one")
