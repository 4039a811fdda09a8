"""Offset-free MPC from Python: the rank condition, the observer, and zero steady-state error against
a load on the plant for the online and the explicit law, where the standard MPC keeps an offset."""

import numpy as np
import pytest

import empc


def test_rank_condition_and_observer():
    sys = empc.flexible_joint_benchmark(3).model
    ok = empc.check_disturbance_model(sys, empc.disturbance_model(sys, "input"))
    assert ok.detectable and ok.rank == 5
    bad = empc.check_disturbance_model(sys, empc.disturbance_model(sys, "output"))
    assert not bad.detectable and bad.required == 6 and "rank" in bad.message
    obs = empc.design_observer(sys, empc.disturbance_model(sys, "input"))
    assert obs.nx == 4 and obs.nd == 1 and obs.error_radius() < 1.0
    with pytest.raises(Exception, match="not detectable"):
        empc.load_spec(str(empc_examples() / "flexible_joint.toml"), ['mpc.disturbance="output"'])


def empc_examples():
    from pathlib import Path

    return Path(__file__).resolve().parents[2] / "examples"


@pytest.mark.parametrize("controller", ["mpc", "explicit"])
def test_load_leaves_no_offset(fj_spec_path, controller):
    base = ["simulation.input_disturbance=0.1", "simulation.duration=6.0", 'simulation.reference="step:0.4"']
    plain = empc.simulate(empc.load_spec(fj_spec_path, base), controller="mpc")
    assert abs(plain.y[-1, 0] - 0.4) > 0.05
    spec = empc.load_spec(fj_spec_path, base + ['mpc.disturbance="input"'])
    tr = empc.simulate(spec, controller=controller)
    assert abs(tr.y[-1, 0] - 0.4) < 1e-6
    assert abs(tr.d_hat[-1, 0] - 0.1) < 1e-6
    assert tr.metrics.constraint_violations == 0
    assert tr.metrics.controller_failures == 0


def test_controller_objects_with_an_observer():
    problem = empc.flexible_joint_benchmark(3)
    problem.disturbance = "input"
    cm = empc.condense(problem)
    obs = empc.design_observer(problem.model, empc.disturbance_model(problem.model, "input"))
    mpc = empc.OnlineMpcController(cm, problem.u_min, problem.u_max)
    mpc.set_observer(obs)
    plant_sys = problem.model
    x = np.zeros(4)
    u = np.zeros(1)
    for _ in range(300):
        status, u = mpc.compute(x, u, np.array([0.3]))
        assert status == "ok"
        x = plant_sys.A @ x + plant_sys.B @ (u + 0.1)  # a load of 0.1 the law does not know of
    assert abs(mpc.d_hat[0] - 0.1) < 1e-6
    assert abs(x[0] - 0.3) < 1e-6
    f = empc.HubFriction()
    f.coulomb = 0.05
    assert f.torque(1.0) == pytest.approx(0.05 * np.tanh(1.0 / f.velocity))
