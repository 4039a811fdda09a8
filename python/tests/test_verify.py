"""empc.verify and empc.enumerate_regions: the independent checks of an explicit solution."""

import numpy as np

import empc


def test_verify_passes_on_fj3_and_agrees_with_the_enumeration(fj3):
    cm, sol = fj3
    rep = empc.verify(cm, sol, samples=2000, seed=3, centres=True)
    assert rep["passed"]
    assert rep["samples"]["checked"] == 2000
    assert rep["samples"]["feasible"] > 100 and rep["samples"]["infeasible"] > 100
    assert rep["centres"]["checked"] == len(sol.regions)
    assert rep["max_error"] < 1e-9
    assert rep["failures"] == []
    en = empc.enumerate_regions(cm, time_limit=60)
    assert en["complete"]
    assert sorted(tuple(r["active_set"]) for r in en["regions"]) == sorted(tuple(r.active_set) for r in sol.regions)
    again = empc.verify(cm, sol, samples=0, points=[r["center"] for r in en["regions"]])
    assert again["passed"] and again["points"]["checked"] == len(en["regions"])


def test_verify_reports_a_hole_with_its_parameter(fj3):
    cm, sol = fj3
    # A problem whose only change is a tighter input bound: the same sizes, but the solution of the
    # original problem now answers where the new QP is infeasible (or has another law).
    qp = cm.qp
    tight = empc.ParametricQp()
    for k in ("H", "f", "F", "A", "B", "theta_lb", "theta_ub", "theta_A", "theta_b"):
        setattr(tight, k, getattr(qp, k))
    tight.b = qp.b * 0.5
    rep = empc.verify(tight, sol, samples=2000, seed=1)
    assert not rep["passed"]
    assert rep["samples"]["extra"] + rep["samples"]["wrong"] > 0
    kinds = {f["kind"] for f in rep["failures"]}
    assert kinds <= {"hole", "extra", "wrong"} and kinds
    f = rep["failures"][0]
    assert np.asarray(f["theta"]).shape == (6,)
