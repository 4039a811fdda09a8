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
