"""Closed-loop truth through Python: every limit by name, failures counted, the policy on failure."""

import math

import empc


def test_two_mass_limits_and_failures(source_dir):
    spec = empc.load_spec(str(source_dir / "examples" / "two_mass.toml"))
    tr = empc.simulate(spec, "mpc")
    m = tr.metrics
    names = [l["name"] for l in m.limits]
    assert names == ["u[force]", "du[force]", "x[v2]", "y[deflection]"]
    assert m.controller_failures > 0 and math.isclose(m.first_failure_time, 0.4, abs_tol=1e-9)
    d = m.as_dict()
    assert d["failed"] == m.failed and isinstance(d["limits"], list)
    held = empc.simulate(empc.load_spec(str(source_dir / "examples" / "two_mass.toml"),
                                        ['mpc.on_failure="hold"']), "mpc").metrics
    assert held.controller_failures > m.controller_failures
    v2 = next(l for l in held.limits if l["name"] == "x[v2]")
    assert v2["kind"] == "state" and v2["count"] > 10 and v2["max_excess"] > 1.0 and held.failed


def test_certify_from_python_says_what_the_cli_says(source_dir):
    # The two-mass spring at N = 2: without a terminal set the next step can leave the feasible set;
    # with the LQR's terminal set and room for the mass's velocity in the region of interest, certified.
    path = str(source_dir / "examples" / "two_mass.toml")
    plain = empc.load_spec(path, ["mpc.horizon=2"])
    cm = empc.condense(plain.mpc)
    rep = empc.certify(empc.solution_file_for(plain, cm, empc.solve_mpqp(cm)), plain.discrete, cm)
    assert not rep["certified"] and not rep["feasible_set_invariant"]
    assert rep["leaving_regions"] > rep["leaving_region_of_interest_only"]
    w = rep["listed"][0]
    assert len(w["witness"]) == 6 and len(w["successor"]) == 6 and w["excess"] > 0
    sets = ["mpc.horizon=2", 'mpc.terminal_set="lqr"', "mpc.region.x_min=[-3.0, -3.0, -3.0, -1.0]",
            "mpc.region.x_max=[3.0, 3.0, 3.0, 1.0]"]
    spec = empc.load_spec(path, sets)
    cm = empc.condense(spec.mpc)
    rep = empc.certify(empc.solution_file_for(spec, cm, empc.solve_mpqp(cm)), spec.discrete, cm)
    assert rep["certified"] and rep["leaving_regions"] == 0
