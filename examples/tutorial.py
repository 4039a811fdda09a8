#!/usr/bin/env python3
"""The empc design procedure end to end, in Python (docs/tutorial.md walks through it).

The paper's procedure -- model, discretisation, DLQR tuning, horizon choice, constrained MPC,
explicit MPC, evaluation, closed-loop simulation -- applied to a plant of our own, the double
integrator (examples/double_integrator.toml), step by step with the library's calls, then, briefly,
to the paper's flexible joint, and finally as one call (empc.design, the library's design stage,
which `empc design` runs too).

Usage (from the repository, with the module built in build/):

    PYTHONPATH=build/python MPLBACKEND=Agg /usr/bin/python3 examples/tutorial.py OUTDIR

writes its figures (PNG), a solution file and a trace (CSV) into OUTDIR.
"""

import pathlib
import sys
import time

import numpy as np

import empc
from empc import plot

HERE = pathlib.Path(__file__).resolve().parent
DI_SPEC = str(HERE / "double_integrator.toml")
FJ_SPEC = str(HERE / "flexible_joint.toml")


def section(title):
    print(f"\n== {title} " + "=" * max(0, 70 - len(title)))


def main(outdir):
    out = pathlib.Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    results = {}

    # 1. Model ------------------------------------------------------------------------------------
    section("1. Model: the double integrator")
    spec = empc.load_spec(DI_SPEC)
    sys_c = spec.continuous
    # The same model by hand: position' = velocity, velocity' = u.
    by_hand = empc.LtiSystem(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]))
    assert np.array_equal(sys_c.A, by_hand.A) and np.array_equal(sys_c.B, by_hand.B)
    print("A =", sys_c.A.tolist(), " B =", sys_c.B.ravel().tolist(), " eigenvalues:", sys_c.eigenvalues())

    # 2. Discretisation ---------------------------------------------------------------------------
    section("2. Discretisation (zero-order hold)")
    dt = spec.discrete.dt
    d = empc.discretize_zoh(sys_c, dt)
    Ad, Bd = np.array([[1.0, dt], [0.0, 1.0]]), np.array([[dt * dt / 2], [dt]])  # closed form
    assert np.allclose(d.A, Ad, atol=1e-14) and np.allclose(d.B, Bd, atol=1e-14)
    assert np.allclose(spec.discrete.A, d.A)
    print(f"dt = {dt} s: Ad = {d.A.tolist()}, Bd = {d.B.ravel().tolist()} (matches the closed form)")

    # 3. DLQR tuning ------------------------------------------------------------------------------
    section("3. DLQR tuning: the weights shape the step response")
    tunings = {"Q = diag(1, 0.1)": "[1.0, 0.1]", "Q = diag(1, 1)": "[1.0, 1.0]", "Q = diag(10, 0.1)": "[10.0, 0.1]"}
    lqr_traces = []
    for label, q in tunings.items():
        s = empc.load_spec(DI_SPEC, [f"mpc.Q={q}"])
        g = empc.dlqr(s.discrete.A, s.discrete.B, s.mpc.Q, s.mpc.R)
        tr = empc.simulate(s, "lqr")
        m = tr.metrics
        lqr_traces.append(tr)
        print(f"{label:18s} K = {np.round(g.K, 3).tolist()}  |eig| = {np.round(np.abs(g.closed_loop_eigenvalues), 3)}"
              f"  rise {m.rise_time:.2f} s, overshoot {m.overshoot_percent:.1f} %, violations {m.constraint_violations}")
    plot.time_response(lqr_traces, labels=list(tunings), path=out / "lqr_tuning.png",
                       title="DLQR tuning of the double integrator")
    results["lqr_violations"] = lqr_traces[0].metrics.constraint_violations

    # 4. Horizon choice ---------------------------------------------------------------------------
    section("4. Horizon choice: complexity against performance")
    counts = {}
    probe = np.random.default_rng(4).uniform([-5, -0.8, -1, -4], [5, 0.8, 1, 4], size=(4000, 4))
    for n in range(1, 7):
        s = empc.load_spec(DI_SPEC, [f"mpc.horizon={n}"])
        sol = empc.solve_spec(s).solution
        counts[n] = len(sol.regions)
        m = empc.simulate(s, "mpc").metrics
        # The explicit law's domain is the feasible set: the share of the region of interest it covers.
        covered = np.mean(empc.ExplicitController(sol, 1).evaluate_many(probe)[0] >= 0)
        print(f"N = {n}: {counts[n]:4d} regions ({sol.diagnostics.seconds * 1e3:6.1f} ms), feasible share "
              f"{covered:.3f}; closed loop: overshoot {m.overshoot_percent:5.2f} %, settling {m.settling_time:.2f} s, "
              f"violations {m.constraint_violations}")
    plot.region_counts(counts, path=out / "region_counts.png", title="Double integrator: regions against N")
    results["region_counts"] = counts

    # 5. Constrained MPC (online) -----------------------------------------------------------------
    section("5. Constrained MPC, solved online")
    cm = empc.condense(spec.mpc)
    qp = cm.qp
    print(f"condensed QP: n = {qp.n} moves, m = {qp.m} constraints, p = {qp.p} parameters {list(qp.parameter_names)}")
    online = empc.simulate(spec, "mpc")
    m = online.metrics
    print(f"online MPC: max |velocity| {np.max(np.abs(online.y[:, 1])):.3f} (limit 0.8), violations "
          f"{m.constraint_violations}, settling {m.settling_time:.2f} s")
    results["mpc_violations"] = m.constraint_violations

    # 6. Explicit MPC -----------------------------------------------------------------------------
    section("6. Explicit MPC: the multi-parametric solution")
    f = empc.solve_spec(spec)
    sol = f.solution
    print(f"{sol.status}: {len(sol.regions)} regions in {sol.diagnostics.seconds * 1e3:.1f} ms;",
          {k: v for k, v in sol.diagnostics.as_dict().items() if k != "seconds"})
    r0 = sol.regions[sol.find_region(np.zeros(qp.p))]
    print(f"region at the origin: active set {list(r0.active_set)} (unconstrained: LQR-like), "
          f"u0 = {np.round(r0.K[0], 3).tolist()} theta + {r0.k[0]:.3g}")
    empc.save_solution(str(out / "double_integrator.empc"), f)
    for r, name in ((0.0, "partition.png"), (2.0, "partition_r2.png")):
        plot.partition(sol, dims=(0, 1), fixed={2: 0.0, 3: r}, path=out / name,
                       title=f"position-velocity slice at u_prev = 0, r = {r}")
    results["regions"] = len(sol.regions)

    # 7. Evaluation -------------------------------------------------------------------------------
    section("7. Evaluation: the explicit law against the online QP")
    law = empc.ExplicitController(sol, cm.nu)
    rng = np.random.default_rng(7)
    lo = np.r_[-5.0, -0.8, -1.0, -4.0]
    thetas = rng.uniform(lo, -lo, size=(2000, qp.p))
    t0 = time.perf_counter()
    regions, U = law.evaluate_many(thetas)
    t_explicit = (time.perf_counter() - t0) / len(thetas)
    err, feasible, t_qp = 0.0, 0, 0.0
    for theta, reg, u in zip(thetas, regions, U):
        t0 = time.perf_counter()
        res = empc.solve_qp(qp.H, qp.f + qp.F @ theta, qp.A, qp.b + qp.B @ theta)
        t_qp += time.perf_counter() - t0
        if res.status == "optimal":
            feasible += 1
            assert reg >= 0, "a feasible parameter outside the explicit law"
            err = max(err, abs(u[0] - res.z[0]))
        else:
            assert reg < 0, "an infeasible parameter inside the explicit law"
    print(f"{feasible} of {len(thetas)} random parameters feasible; max |u0 explicit - u0 online| = {err:.2e}")
    print(f"per evaluation: explicit {t_explicit * 1e6:.2f} us (batch, sequential search), online QP "
          f"{t_qp / len(thetas) * 1e6:.1f} us (incl. Python overhead)")
    assert err < 1e-6
    results["max_error"] = err
    # A binary search tree over the regions' hyperplanes replaces the sequential scan.
    law.build_tree()
    t0 = time.perf_counter()
    regions_tree, U_tree = law.evaluate_many(thetas, method="tree")
    t_tree = (time.perf_counter() - t0) / len(thetas)
    assert np.array_equal(regions_tree >= 0, regions >= 0)
    assert np.allclose(U_tree[regions >= 0], U[regions >= 0], atol=1e-9)
    seq, tree = law.cost("sequential"), law.cost("tree")
    print(f"search tree: depth {tree['depth']}, worst case {tree['max_halfspace_tests']} half-space tests "
          f"(sequential: {seq['max_halfspace_tests']}); {t_tree * 1e6:.2f} us per evaluation")

    # 8. Closed-loop simulation -------------------------------------------------------------------
    section("8. Closed loop: LQR, online MPC and explicit MPC")
    explicit = empc.simulate(spec, "explicit", solution=f)
    lqr = empc.simulate(spec, "lqr")
    diff = np.max(np.abs(explicit.u - online.u))
    print(f"explicit vs online MPC: max |du| = {diff:.2e}; explicit metrics:",
          {k: round(v, 4) for k, v in explicit.metrics.as_dict().items() if isinstance(v, (int, float))})
    assert diff < 1e-6
    plot.time_response([lqr, online, explicit], labels=["DLQR", "online MPC", "explicit MPC"],
                       path=out / "closed_loop.png", title="Double integrator: 2 m step")
    explicit.write_csv(str(out / "double_integrator_trace.csv"))

    # 9. Code generation (when this build has it) --------------------------------------------------
    if empc.has_codegen():
        section("9. C code for an embedded target")
        # From the sequential law: small tables (the tree trades table size for evaluation time).
        code = empc.generate_c(empc.ExplicitController(sol, cm.nu), prefix="di_controller",
                               parameter_names=list(sol.parameter_names), output_names=["force"])
        paths = empc.write_generated(str(out / "di_controller"), code)
        print("wrote", ", ".join(pathlib.Path(p).name for p in paths), "-", code.stats.as_dict())

    # 10. The paper's flexible joint, briefly -----------------------------------------------------
    section("10. The same procedure on the flexible joint (FJ-3)")
    fj = empc.load_spec(FJ_SPEC, ["mpc.horizon=3"])
    fj_file = empc.solve_spec(fj)
    print(f"FJ-3: {len(fj_file.solution.regions)} regions")
    fj_traces = [empc.simulate(fj, "lqr"), empc.simulate(fj, "explicit", solution=fj_file),
                 empc.simulate(fj, "explicit", solution=fj_file, plant="nonlinear", sensor="encoder")]
    for tr in fj_traces:
        m = tr.metrics
        print(f"{tr.controller:8s} {tr.plant:9s} {tr.sensor:7s}: rise {m.rise_time:.3f} s, overshoot "
              f"{m.overshoot_percent:.2f} %, peak |alpha| {m.peak_abs_alpha:.3f} rad, violations {m.constraint_violations}")
    plot.time_response(fj_traces, labels=["DLQR", "explicit MPC", "explicit MPC, nonlinear + encoder"],
                       path=out / "fj_step.png", title="Flexible joint, FJ-3: 0.5 rad step")
    plot.partition(fj_file.solution, dims=(0, 2), fixed={5: 0.0}, path=out / "fj_partition.png",
                   title="FJ-3: theta-dtheta slice at alpha = dalpha = u_prev = r = 0")
    results["fj3_regions"] = len(fj_file.solution.regions)

    # 11. The whole procedure in one call -----------------------------------------------------------
    section("11. The whole procedure in one call: empc.design (as `empc design`)")
    # Steps 1-8 above, and offset-free tracking, on the double integrator: summary.json with every
    # number, report.md, the traces, the solution files and the figures, in one folder.
    design = empc.design(DI_SPEC, str(out / "design"), horizons=[2, 3], timing_samples=1000)
    print(design.summary_text(), end="")
    if not design.figures.drawn:
        print("figures not drawn:", design.figures.note)
    summary = design.summary
    results["design_regions"] = {c["N"]: c["regions"] for c in summary["explicit"]["cases"]}
    results["design_figures_drawn"] = design.figures.drawn

    print(f"\nfigures and files in {out}/")
    return results


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "tutorial_out")
