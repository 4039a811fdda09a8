"""Figures of an `empc design` run (written by `empc design` as DIR/figures.py).

Usage: python3 figures.py [DIR]      (DIR defaults to the folder of this script)

Reads DIR/summary.json and the CSV traces next to it and writes the PNG figures of docs/design.md into
DIR (each written to a temporary file first and then renamed). Needs numpy and matplotlib only (not the
empc module). Exit status: 0 when every figure was drawn, 3 when numpy or matplotlib is missing, 1 when
a figure failed.
"""

import json
import math
import os
import sys
import tempfile
import textwrap
import traceback

try:
    import numpy as np
    import matplotlib
    from matplotlib.figure import Figure
    from matplotlib.collections import PolyCollection
except ImportError as e:  # the caller (empc design) reports it and carries on without figures
    print(f"figures.py: {e}: numpy and matplotlib are needed to draw the figures", file=sys.stderr)
    sys.exit(3)

DPI = 110
UNIT = ""  # of the angles: " [rad]" for the flexible joint
U_UNIT = ""  # of the input: " [V]" (the motor voltage) for the flexible joint
RATE_UNIT = ""  # of the angular rates: " [rad/s]" for the flexible joint


# ---- input ---------------------------------------------------------------------------------------


class Trace:
    """Columns of a trace CSV (t, states, xhat_*, y_*, u0.., r, status, hard_excess, soft_excess,
    violated) as numpy arrays; the text column `violated` (the limits a row exceeds) is left out."""

    def __init__(self, path, columns):
        with open(path, encoding="utf-8") as f:
            header = f.readline().strip().split(",")
            rows = [line.rstrip("\n").split(",") for line in f if line.strip()]
        keep = [i for i, name in enumerate(header) if name != "violated"]
        data = np.array([[float(row[i]) if row[i] != "" else math.nan for i in keep] for row in rows])
        self.col = {header[i]: data[:, j] for j, i in enumerate(keep)}
        self.t = self.col["t"]
        prefix = columns.get("output_prefix", "y_")
        outputs = columns["outputs"]
        self.tracked = self.col[prefix + outputs[columns["tracked_output"]]]
        a = columns.get("alpha_output", -1)
        if a is None or a < 0:
            a = next((i for i in range(len(outputs)) if i != columns["tracked_output"]), -1)
        self.second = self.col[prefix + outputs[a]] if a >= 0 else None
        self.second_name = outputs[a] if a >= 0 else ""
        self.tracked_name = outputs[columns["tracked_output"]]
        self.u = self.col["u0"][:-1]  # the last row has no input
        self.r = self.col["r"]
        u_prev = np.concatenate([[0.0], self.u[:-1]])
        self.du = self.u - u_prev


class Design:
    def __init__(self, folder):
        self.dir = folder
        with open(os.path.join(folder, "summary.json"), encoding="utf-8") as f:
            self.s = json.load(f)
        global UNIT, U_UNIT, RATE_UNIT
        fj = bool(self.s["model"].get("flexible_joint"))
        UNIT, U_UNIT, RATE_UNIT = (" [rad]", " [V]", " [rad/s]") if fj else ("", "", "")
        self.flexible_joint = fj
        self.columns = self.s["trace_columns"]
        self._cache = {}

    def trace(self, name):
        if name not in self._cache:
            self._cache[name] = Trace(os.path.join(self.dir, name), self.columns)
        return self._cache[name]

    def save(self, fig, name):
        path = os.path.join(self.dir, name)
        fd, tmp = tempfile.mkstemp(prefix="." + name + ".", suffix=".tmp", dir=self.dir)
        os.close(fd)
        try:
            fig.savefig(tmp, format="png", dpi=DPI)
            os.replace(tmp, path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise


# ---- helpers -------------------------------------------------------------------------------------


def step_u(ax, tr, **kw):
    """The input is held over [t_k, t_k+1): a step plot."""
    u = tr.u
    ax.step(tr.t[: len(u) + 1], np.concatenate([u, u[-1:]]), where="post", **kw)


def limit_lines(ax, lo, hi):
    """Dotted lines at the limits that lie near the data; a note for those far off the scale."""
    data = [abs(v) for line in ax.get_lines() for v in np.asarray(line.get_ydata(), dtype=float) if math.isfinite(v)]
    top = max(data) if data else 1.0
    off = []
    for v in (lo, hi):
        if v is None or not math.isfinite(v):
            continue
        if abs(v) <= 1.6 * top:
            ax.axhline(v, color="0.45", linestyle=":", linewidth=1.0)
        else:
            off.append(f"{v:g}")
    if off:
        ax.set_title(f"limits {' / '.join(off)}: off scale", loc="right", fontsize="x-small", color="0.35", pad=2)


def limits(s, key, index):
    lim = s["constraints"]["limits"]
    lo, hi = lim.get(key + "_min") or [], lim.get(key + "_max") or []
    return (lo[index] if index < len(lo) else None, hi[index] if index < len(hi) else None)


def param_label(d, name):
    """A parameter's axis label with its unit (the flexible joint's: angles and r in rad, rates in rad/s,
    u_prev in V)."""
    if not d.flexible_joint:
        return name
    unit = {"theta": UNIT, "alpha": UNIT, "r": UNIT, "dtheta": RATE_UNIT, "dalpha": RATE_UNIT,
            "u_prev": U_UNIT}.get(name, "")
    return f"{name}{unit}"


def fmt_metric(x, unit="", digits=3):
    return "-" if x is None else f"{x:.{digits}g}{unit}"


def new_figure(rows, cols=1, figsize=(8.0, 7.0), sharex=True):
    fig = Figure(figsize=figsize)
    axes = fig.subplots(rows, cols, sharex=sharex, squeeze=False)
    return fig, axes


def wrap(title, width=105):
    """A figure title broken into lines of at most `width` characters."""
    return "\n".join(textwrap.fill(line, width) for line in title.split("\n"))


def finish(fig, axes, title):
    for ax in np.ravel(axes):
        ax.grid(True, alpha=0.3)
    fig.suptitle(wrap(title), fontsize="medium")
    fig.tight_layout()


def response_axes(d, traces, labels, title, styles=None, show_limits=True, show_du=False, differences=None):
    """Tracked output with the reference, the second output (alpha), the input (and its rate).

    ``differences``: curves (t, values, label, style) drawn in a panel of their own under the tracked
    output, for runs whose curves coincide at the scale of the output. The legend sits above the
    panels, off the data."""
    s = d.s
    first = traces[0]
    rows = 2 + (first.second is not None) + show_du + bool(differences)
    fig, axes = new_figure(rows, 1, figsize=(8.0, 2.2 * rows + 0.6 + 0.17 * (len(traces) + 1)))
    ax = [a[0] for a in axes]
    ax_diff = None
    if differences:
        ax_diff = ax.pop(1)
        for t, v, label, st in differences:
            ax_diff.plot(t, v, label=label, **st)
        ax_diff.axhline(0.0, color="0.6", linewidth=0.7)
        ax_diff.set_ylabel(f"difference{UNIT}")
        ax_diff.legend(loc="upper right", fontsize="x-small", framealpha=0.85)
    for k, (tr, label) in enumerate(zip(traces, labels)):
        st = dict(styles[k]) if styles else {}
        ax[0].plot(tr.t, tr.tracked, label=label, **st)
        i = 1
        if tr.second is not None:
            ax[i].plot(tr.t, tr.second, label=label, **st)
            i += 1
        step_u(ax[i], tr, label=label, **st)
        if show_du:
            ax[i + 1].step(tr.t[: len(tr.du)], tr.du, where="post", label=label, **st)
    ax[0].plot(first.t, first.r, color="k", linestyle="--", linewidth=0.9, label="r")
    ax[0].set_ylabel(f"{first.tracked_name}{UNIT}")
    i = 1
    if first.second is not None:
        ax[i].set_ylabel(f"{first.second_name}{UNIT}")
        i += 1
    ax[i].set_ylabel(f"u{U_UNIT}")
    if show_du:
        ax[i + 1].set_ylabel(f"du = u_k - u_(k-1){U_UNIT}")
    ax[-1].set_xlabel("t [s]")
    if ax_diff is not None:
        ax.insert(1, ax_diff)
        i += 1
    if show_limits:
        t_out = s["trace_columns"]["tracked_output"]
        limit_lines(ax[0], *limits(s, "y", t_out))
        if first.second is not None:
            a = s["trace_columns"].get("alpha_output", 1)
            limit_lines(ax[1 + (ax_diff is not None)], *limits(s, "y", a if a is not None and a >= 0 else 1))
        limit_lines(ax[i], *limits(s, "u", 0))
        if show_du:
            limit_lines(ax[i + 1], *limits(s, "du", 0))
    ax[0].legend(loc="lower left", bbox_to_anchor=(0.0, 1.08), ncol=1, fontsize="x-small", frameon=False)
    finish(fig, axes, title)
    return fig, ax


# ---- the figures ---------------------------------------------------------------------------------


def model_poles(d):
    m = d.s["model"]
    fig, axes = new_figure(1, 2, figsize=(9.0, 4.0), sharex=False)
    ax_s, ax_z = axes[0]
    if m.get("continuous"):
        ev = np.array(m["continuous"]["eigenvalues"])
        ax_s.plot(ev[:, 0], ev[:, 1], "x", markersize=9, mew=2)
        ax_s.text(0.03, 0.97, "\n".join(f"{re:.4g} {im:+.4g} j" for re, im in ev), transform=ax_s.transAxes,
                  va="top", fontsize="x-small", family="monospace")
        ax_s.axvline(0, color="0.5", linewidth=0.8)
        ax_s.set_xlim(-6, 3)
        modes = m["continuous"].get("oscillatory_modes") or []
        sub = ", ".join(f"{x['frequency_hz']:.2f} Hz, zeta {x['damping']:.3g}" for x in modes)
        ax_s.set_title("continuous poles" + (f" ({sub})" if sub else ""), fontsize="small")
    else:
        ax_s.text(0.5, 0.5, "no continuous model", ha="center", transform=ax_s.transAxes)
    ax_s.set_xlabel("Re s [rad/s]")
    ax_s.set_ylabel("Im s [rad/s]")
    ev = np.array(m["discrete"]["eigenvalues"])
    w = np.linspace(0, 2 * np.pi, 400)
    ax_z.plot(np.cos(w), np.sin(w), color="0.5", linewidth=0.8)
    ax_z.plot(ev[:, 0], ev[:, 1], "x", markersize=9, mew=2)
    ax_z.text(0.03, 0.97, "\n".join(f"{re:.4g} {im:+.4g} j" for re, im in ev), transform=ax_z.transAxes, va="top",
              fontsize="x-small", family="monospace")
    ax_z.set_aspect("equal")
    ax_z.set_xlabel("Re z")
    ax_z.set_ylabel("Im z")
    ax_z.set_title(f"discrete poles, zero-order hold at dt = {m['discrete']['dt']} s", fontsize="small")
    finish(fig, axes, "Step 1: the model and its discretisation" +
           (" (paper Eq. 5-7; the paper has no figure of its poles)" if d.flexible_joint else ""))
    d.save(fig, "model_poles.png")


def dlqr_tuning(d):
    j = d.s["dlqr"]
    traces, labels, styles = [], [], []
    for c in j["cases"]:
        m = c["metrics"]
        traces.append(d.trace(c["trace"]))
        labels.append(f"{c['label']}: overshoot {m['overshoot_percent']:.1f} %, rise {fmt_metric(m['rise_time'], ' s')}")
        styles.append({"linewidth": 2.0 if c["role"] == "spec" else 1.3})
    note = ""
    if j.get("paper_dt"):
        p = j["paper_dt"]
        fine = d.trace(p["trace"])
        same = next((d.trace(c["trace"]) for c in j["cases"] if c["role"] == "CtC"), None)
        gap = ""
        if same is not None:
            dv = np.interp(same.t, fine.t, fine.tracked) - same.tracked
            gap = f", within {np.nanmax(np.abs(dv)):.2g} {UNIT.strip(' []')} of the 20 ms curve".replace("  ", " ")
        traces.append(fine)
        pm = p["metrics"]
        labels.append(f"{p['label']}: overshoot {pm['overshoot_percent']:.1f} %{gap}")
        styles.append({"linestyle": (0, (2, 2)), "linewidth": 1.6, "color": "k"})
        if d.flexible_joint:
            note = (f"\npaper Fig. 3 (Q = C'C, dt = 2 ms): 10 % overshoot, settling 1 s; here "
                    f"{pm['overshoot_percent']:.2g} %, settling {fmt_metric(pm.get('settling_time'), ' s')}")
    fig, _ = response_axes(d, traces, labels, f"Step 2: DLQR tuning, R = 1, {j['reference']} at dt = {j['dt']} s "
                           f"(paper Fig. 3 and 4){note}", styles)
    d.save(fig, "dlqr_tuning.png")


def horizon(d):
    h = d.s["horizon"]
    fig = Figure(figsize=(11.0, 5.6))
    gs = fig.add_gridspec(2, 2, width_ratios=[1.7, 1.0])
    ax_y = fig.add_subplot(gs[0, 0])
    ax_u = fig.add_subplot(gs[1, 0], sharex=ax_y)
    ax_g = fig.add_subplot(gs[0, 1])
    ax_d = fig.add_subplot(gs[1, 1], sharex=ax_g)
    cmap = matplotlib.colormaps["viridis"]
    cases = h["cases"]
    for k, c in enumerate(cases):
        tr = d.trace(c["trace"])
        col = cmap(k / max(1, len(cases) - 1))
        ax_y.plot(tr.t, tr.tracked, color=col, linewidth=1.1, label=f"N = {c['N']}")
        step_u(ax_u, tr, color=col, linewidth=1.0)
    base = d.trace(h["dlqr_trace"])
    ax_y.plot(base.t, base.tracked, color="k", linewidth=2.0, linestyle="--", label="DLQR")
    step_u(ax_u, base, color="k", linewidth=1.6, linestyle="--")
    ax_y.plot(base.t, base.r, color="0.5", linewidth=0.8)
    ax_y.set_ylabel(f"{base.tracked_name}{UNIT}")
    ax_u.set_ylabel(f"u{U_UNIT}")
    ax_u.set_xlabel("t [s]")
    ax_y.legend(fontsize="x-small", ncol=2, loc="lower right")
    ns = [c["N"] for c in cases]
    ax_g.plot(ns, [c["gain_distance"] for c in cases], "o-", color="C0")
    ax_g.set_ylabel("|K_N - K_LQR| / |K_LQR|")
    dare = h["dare_terminal_max_gain_distance"]
    ax_g.set_title(f"distance to the DLQR (with P = DARE, Eq. 14,\nthe MPC is the DLQR for every N: "
                   f"gain distance <= {dare:.1g})", fontsize="small")
    ax_d.plot(ns, [c["response_distance_max"] for c in cases], "s-", color="C1")
    ax_d.set_ylabel(f"max |{base.tracked_name}_N - {base.tracked_name}_LQR|{UNIT}")
    ax_d.set_xlabel("horizon N")
    ax_d.set_xticks(ns)
    for ax in (ax_y, ax_u, ax_g, ax_d):
        ax.grid(True, alpha=0.3)
    fig.suptitle(wrap(f"Step 3: unconstrained MPC, terminal weight P = Q, N = 1..10, against the DLQR, {h['reference']}, "
                      f"dt = {h['dt']} s (paper Fig. 5)", 150), fontsize="medium")
    fig.tight_layout()
    d.save(fig, "horizon.png")


def sampling_time(d):
    j = d.s["sampling_time"]
    if "cases" not in j:
        fig = Figure(figsize=(6, 2))
        fig.text(0.5, 0.5, "Step 4 skipped: " + j.get("skipped", ""), ha="center")
        d.save(fig, "sampling_time.png")
        return
    by_time = {}
    for c in j["cases"]:
        by_time.setdefault(round(c["prediction_time"], 9), []).append(c)
    fig, axes = new_figure(2, len(by_time), figsize=(5.0 * len(by_time) + 1.0, 6.0))
    for col, (tp, cases) in enumerate(sorted(by_time.items())):
        ax_y, ax_u = axes[0][col], axes[1][col]
        for k, c in enumerate(cases):
            tr = d.trace(c["trace"])
            coarse = c["N"] * c["dt"] == tp and c["dt"] == max(x["dt"] for x in cases)
            label = f"dt = {c['dt']} s, N = {c['N']}: t50 {fmt_metric(c['t50'], ' s')}"
            kw = {"marker": ".", "markersize": 4} if coarse else {}
            ax_y.plot(tr.t, tr.tracked, color=f"C{k}", label=label, linewidth=1.2, **kw)
            step_u(ax_u, tr, color=f"C{k}", linewidth=1.0)
        for k, c in enumerate(j["dlqr"]):
            tr = d.trace(c["trace"])
            ax_y.plot(tr.t, tr.tracked, color=f"C{k}", linestyle="--", linewidth=0.9, label=f"DLQR, dt = {c['dt']} s")
        ax_y.plot(tr.t, tr.r, color="0.5", linewidth=0.8)
        ax_y.set_title(f"prediction time N dt = {tp:g} s", fontsize="small")
        ax_y.set_ylabel(f"{tr.tracked_name}{UNIT}")
        ax_u.set_ylabel(f"u{U_UNIT}")
        ax_u.set_xlabel("t [s]")
        ax_y.legend(fontsize="x-small", loc="lower right")
        # The first input of each run is a spike (the whole step error at once); the scale follows the
        # rest, and the spike's value is written where it leaves the axes.
        spikes, rest = [], []
        for c in cases:
            u = d.trace(c["trace"]).u
            if len(u) > 2:
                spikes.append(float(u[0]))
                rest.append(float(np.nanmax(np.abs(u[2:]))))
        if rest and max(rest) > 0 and max(abs(v) for v in spikes) > 1.5 * max(rest):
            top = 1.25 * max(rest)
            ax_u.set_ylim(-top, top)
            ax_u.set_title(f"first inputs {', '.join(f'{v:.3g}' for v in spikes)}{U_UNIT}: off scale", loc="right",
                           fontsize="x-small", color="0.35", pad=2)
    finish(fig, axes, f"Step 4: the same prediction time at two sampling times, unconstrained, P = Q, "
           f"{j['reference']} (paper Fig. 6)")
    d.save(fig, "sampling_time.png")


def constraints(d):
    j = d.s["constraints"]
    sel = j["selected"]
    c = j["cases"][sel if sel is not None else 0]
    tl, tm = d.trace(c["dlqr"]["trace"]), d.trace(c["mpc"]["trace"])
    ml, mm = c["dlqr"]["metrics"], c["mpc"]["metrics"]
    vl = ", ".join(f"{k} {v}" for k, v in c["dlqr"]["violations"].items() if v)
    labels = [f"DLQR: {ml['constraint_violations']} violating samples ({vl or 'none'}), "
              f"overshoot {ml['overshoot_percent']:.1f} %",
              f"MPC, N = {c['horizon']} (online QP): {mm['constraint_violations']} violations, "
              f"overshoot {mm['overshoot_percent']:.1f} %"]
    s = d.s
    t_out = s["trace_columns"]["tracked_output"]
    y_lo, y_hi = limits(s, "y", t_out)
    fig = Figure(figsize=(13.0, 9.0))
    gs = fig.add_gridspec(4, 2, width_ratios=[1.6, 1.0])
    ax = [fig.add_subplot(gs[0, 0])]
    for k in range(1, 4):
        ax.append(fig.add_subplot(gs[k, 0], sharex=ax[0]))
    ax_zoom = fig.add_subplot(gs[0:2, 1])
    ax_sweep = fig.add_subplot(gs[2:4, 1])
    for tr, label, st in ((tl, labels[0], {"linewidth": 2.0}), (tm, labels[1], {"linestyle": "--"})):
        ax[0].plot(tr.t, tr.tracked, label=label, **st)
        ax_zoom.plot(tr.t, tr.tracked, marker=".", label=label.split(":")[0], **st)
        if tr.second is not None:
            ax[1].plot(tr.t, tr.second, **st)
        step_u(ax[2], tr, **st)
        ax[3].step(tr.t[: len(tr.du)], tr.du, where="post", **st)
    for a_ in (ax[0], ax_zoom):
        a_.plot(tl.t, tl.r, color="k", linestyle="--", linewidth=0.9, label="r")
    ax[0].set_ylabel(f"{tl.tracked_name}{UNIT}")
    ax[1].set_ylabel(f"{tl.second_name}{UNIT}")
    ax[2].set_ylabel(f"u{U_UNIT}")
    ax[3].set_ylabel(f"du = u_k - u_(k-1){U_UNIT}")
    ax[3].set_xlabel("t [s]")
    limit_lines(ax[0], y_lo, y_hi)
    a_out = s["trace_columns"].get("alpha_output", 1)
    limit_lines(ax[1], *limits(s, "y", a_out if a_out is not None and a_out >= 0 else 1))
    limit_lines(ax[2], *limits(s, "u", 0))
    limit_lines(ax[3], *limits(s, "du", 0))
    ax[0].legend(loc="lower right", fontsize="x-small")
    peak = float(np.nanmax(tl.tracked))
    r_end = float(tl.r[-1])
    lo_z, hi_z = r_end - 0.6 * (peak - r_end) - 0.01, peak + 0.3 * (peak - r_end) + 0.005
    if y_hi is not None and y_hi < hi_z + 0.5 * (hi_z - lo_z):
        bad = tl.tracked > y_hi + 1e-6
        ax_zoom.plot(tl.t[bad], tl.tracked[bad], "rx", markersize=9, label="DLQR beyond the limit")
        ax_zoom.axhline(y_hi, color="C3", linestyle=":", label=f"limit {y_hi:g}")
    ax_zoom.set_ylim(lo_z, hi_z)
    k_peak = int(np.nanargmax(tl.tracked))
    span = tl.t[-1] - tl.t[0]
    ax_zoom.set_xlim(max(0.0, tl.t[k_peak] - 0.08 * span), tl.t[k_peak] + 0.15 * span)
    ax_zoom.set_title(f"zoom on the peak of {tl.tracked_name}", fontsize="small")
    ax_zoom.legend(fontsize="x-small", loc="lower right")
    sweep = j.get("horizon_sweep") or []
    if sweep:
        ns = [x["N"] for x in sweep]
        ax_sweep.plot(ns, [x["metrics"]["settling_time"] or math.nan for x in sweep], "o-",
                      label="constrained MPC (online QP)")
        if ml.get("settling_time") is not None:
            ax_sweep.axhline(ml["settling_time"], color="C0", linestyle="--", linewidth=0.9, label="DLQR")
        ax_sweep.set_xticks(ns)
        ax_sweep.set_xlabel("horizon N")
        ax_sweep.set_ylabel("settling time (2 %) [s]")
        viol = sum(x["metrics"]["constraint_violations"] for x in sweep)
        infeas = sum(x["metrics"]["controller_failures"] for x in sweep)
        peak = max(x["peak_tracked_output"] for x in sweep)
        for x in sweep:
            v, f = x["metrics"]["constraint_violations"], x["metrics"]["controller_failures"]
            if v or f:
                ax_sweep.annotate(f"{v} viol., {f} infeas.", (x["N"], x["metrics"]["settling_time"] or 0),
                                  textcoords="offset points", xytext=(0, 6), ha="center", fontsize="xx-small")
        ax_sweep.legend(fontsize="x-small", loc="upper right")
        ax_sweep.set_title(f"the horizon with the constraints imposed (N = 1..10):\n{viol} violations, {infeas} "
                           f"infeasible steps, peak {tl.tracked_name} {peak:.4g}", fontsize="small")
    for a_ in ax + [ax_zoom, ax_sweep]:
        a_.grid(True, alpha=0.3)
    note = ""
    if d.flexible_joint and y_hi is not None and r_end > 0 and mm.get("overshoot_percent") is not None:
        note = (f"\npaper Fig. 7: the MPC without overshoot; here the limit {y_hi:g} {UNIT.strip(' []')} lies "
                f"{100 * (y_hi - r_end) / r_end:.2g} % above r = {r_end:g}, and the MPC overshoots "
                f"{mm['overshoot_percent']:.2g} %, within it")
    fig.suptitle(wrap(f"Step 5: constraints, {c['label']}, {j['reference']}, linear plant with input saturation "
                      f"(paper Fig. 7); dotted: the spec's limits{note}", 150), fontsize="medium")
    fig.tight_layout()
    d.save(fig, "constraints.png")


def explicit(d):
    cases = d.s["explicit"]["cases"]
    fig, axes = new_figure(1, 2, figsize=(11.0, 4.4), sharex=False)
    ax_r, ax_t = axes[0]
    x = np.arange(len(cases))
    w = 0.27
    ours = [c["regions"] for c in cases]
    merged = [c["merge"]["regions_after"] for c in cases]
    paper = [c["paper_regions"] or 0 for c in cases]
    for off, vals, label in ((-w, ours, "empc (this formulation)"), (0, merged, "empc, merged"),
                             (w, paper, "paper (YALMIP + MPT3)")):
        bars = ax_r.bar(x + off, vals, w, label=label)
        ax_r.bar_label(bars, fontsize="x-small")
    ax_r.set_xticks(x, [f"N = {c['N']}" for c in cases])
    ax_r.set_ylabel("regions")
    ax_r.legend(fontsize="x-small")
    ax_r.set_title("critical regions", fontsize="small")
    dt = cases[0]["real_time"]["dt"] if cases else 0.02
    rt = [c["real_time"] for c in cases]
    series = [("median, random parameters", [r["sequential_median_ns"] for r in rt],
               [r.get("sequential_p99_ns") for r in rt]),
              ("the 64 costliest paths found",
               [r["sequential_costliest_ns"] or 0 for r in rt], [r.get("sequential_costliest_p99_ns") for r in rt]),
              ("bound: every row of every region tested", [r["sequential_worst_case_ns"] for r in rt],
               [None for _ in rt])]
    for k, (label, vals, p99) in enumerate(series):
        bars = ax_t.bar(x + (k - 1) * w, [v * 1e-3 for v in vals], w, label=label)
        ax_t.bar_label(bars, labels=[f"{v * 1e-3:.0f}" for v in vals], fontsize="x-small")
        for xi, v, hi in zip(x + (k - 1) * w, vals, p99):
            if hi is not None and hi > v:
                ax_t.plot([xi, xi], [v * 1e-3, hi * 1e-3], color="k", linewidth=1.0)
    ax_t.axhline(dt * 1e6, color="C3", linestyle="--", label=f"sampling time {dt * 1e3:g} ms")
    ax_t.set_yscale("log")
    ax_t.set_ylim(1, dt * 1e6 * 20)
    ax_t.set_xticks(x, [f"N = {c['N']}" for c in cases])
    ax_t.set_ylabel("sequential search per evaluation [us]")
    ax_t.legend(fontsize="x-small", loc="upper left")
    outside = [1.0 - c["samples"]["inside"] / max(1, c["samples"]["total"]) for c in cases]
    ax_t.set_title("evaluation time on this machine against dt (whiskers: p99, one call per parameter)\n"
                   f"{', '.join(f'{100 * v:.0f}' for v in outside)} % of the random parameters lie outside the feasible "
                   "set and scan every region", fontsize="small")
    finish(fig, axes, "Step 6: explicit MPC (paper Section 4: 1283 / 4766 regions, sequential search too slow "
           "for 20 ms)")
    d.save(fig, "explicit.png")


def closed_loop(d, name, out):
    cl = d.s["closed_loop"]
    case = next((c for c in cl["cases"] if c["name"] == name), None)
    if name == "constrained_step":
        case = cl.get("constrained")
    if case is None:
        fig = Figure(figsize=(6, 2))
        fig.text(0.5, 0.5, f"no {name} case in this design", ha="center")
        d.save(fig, out)
        return
    traces, labels, styles = [], [], []
    for k, r in enumerate(case["runs"]):
        m = r["metrics"]
        traces.append(d.trace(r["trace"]))
        extra = (f"overshoot {m['overshoot_percent']:.2f} %, rise {fmt_metric(m['rise_time'], ' s')}"
                 if m.get("overshoot_percent") is not None else f"RMS error {m['tracking_rms']:.3g}")
        labels.append(f"{r['label']}: {extra}, {m['constraint_violations']} violations")
        styles.append({"linestyle": "-" if k == 0 else "--", "linewidth": 2.2 if k == 0 else 1.3,
                       "color": f"C{k}"})
    # Where the curves coincide at the output's scale, their differences say what differs: each
    # explicit law against the DLQR, and the plant and sensor against the model the law was made for.
    differences = []
    base = traces[0]
    for k, r in enumerate(case["runs"][1:], start=1):
        tr = traces[k]
        n = min(len(tr.t), len(base.t))
        dv = tr.tracked[:n] - base.tracked[:n]
        differences.append((tr.t[:n], dv, f"{r['label']} - DLQR (largest {np.nanmax(np.abs(dv)):.2g})",
                            {"color": f"C{k}", "linewidth": 1.1}))
    model = case.get("model_run")
    if model is not None:
        tm = d.trace(model["trace"])
        same = next((traces[k] for k, r in enumerate(case["runs"]) if r.get("N") == model["N"]), None)
        traces.append(tm)
        labels.append(f"{model['label']} (the model)")
        styles.append({"linestyle": ":", "linewidth": 1.4, "color": "0.2"})
        if same is not None:
            n = min(len(tm.t), len(same.t))
            dv = same.tracked[:n] - tm.tracked[:n]
            differences.append((tm.t[:n], dv, f"N = {model['N']}: {cl['plant']} plant, {cl['sensor']} sensor - the "
                                f"model (largest {np.nanmax(np.abs(dv)):.2g})", {"color": "0.2", "linestyle": ":"}))
    title = {"step": "paper Fig. 9, step", "ramp": "paper Fig. 10, ramp", "sine": "paper Fig. 11, sine",
             "constrained_step": "a step where the limits matter"}[name]
    weight = f", {case['weight']}" if case.get("weight") else ""
    note = ""
    if d.flexible_joint and name == "step":
        m1 = case["runs"][1]["metrics"] if len(case["runs"]) > 1 else None
        if m1 and m1.get("overshoot_percent") is not None:
            note = (f"\npaper: the explicit MPC without overshoot, the DLQR faster; here no limit is reached on "
                    f"this step, so the explicit MPC gives the DLQR's inputs (overshoot {m1['overshoot_percent']:.2g} %)")
    fig, ax = response_axes(d, traces, labels, f"Step 7: {cl['plant']} plant, {cl['sensor']} sensor, "
                            f"{case['reference']}{weight} ({title}){note}", styles,
                            show_du=(name == "constrained_step"), differences=differences or None)
    if name == "constrained_step":
        y_hi = limits(d.s, "y", d.s["trace_columns"]["tracked_output"])[1]
        if y_hi is not None:
            ax[0].set_ylim(0.0, max(float(np.nanmax(traces[0].tracked)), y_hi) * 1.08)
    d.save(fig, out)


def partition_slice(d):
    cases = d.s["slice"]["cases"]
    if not cases:
        fig = Figure(figsize=(6, 2))
        fig.text(0.5, 0.5, "no slice", ha="center")
        d.save(fig, "partition_slice.png")
        return
    ns = sorted({c["N"] for c in cases})
    kinds = []
    for c in cases:
        if (c["x"], c["y"]) not in kinds:
            kinds.append((c["x"], c["y"]))
    fig, axes = new_figure(len(ns), len(kinds), figsize=(max(5.6 * len(kinds), 8.5), 4.3 * len(ns)), sharex=False)
    cmap = matplotlib.colormaps["tab20"]
    for c in cases:
        ax = axes[ns.index(c["N"])][kinds.index((c["x"], c["y"]))]
        polys, regions, active = {}, [], {}
        with open(os.path.join(d.dir, c["file"]), encoding="utf-8") as f:
            f.readline()
            for line in f:
                reg, act, _v, x, y = line.strip().split(",")
                if reg not in polys:
                    polys[reg] = []
                    regions.append(int(reg))
                    active[int(reg)] = int(act)
                polys[reg].append((float(x), float(y)))
        verts = [np.array(polys[str(r)]) for r in regions]
        # Neighbours rarely share a colour; the region without active constraints (the DLQR law) is grey.
        palette = [cmap(k) for k in range(20) if k not in (14, 15)]  # tab20's greys are kept for it
        faces = [(0.85, 0.85, 0.85, 1.0) if active[r] == 0 else palette[(r * 7) % len(palette)] for r in regions]
        ax.add_collection(PolyCollection(verts, facecolors=faces, edgecolors="k", linewidths=0.4))
        x0, x1, y0, y1 = c["box"]
        ax.set_xlim(x0, x1)
        ax.set_ylim(y0, y1)
        ax.set_xlabel(param_label(d, c["x"]))
        ax.set_ylabel(param_label(d, c["y"]))
        fixed = ", ".join(f"{k} = {v:g}" for k, v in c["fixed"].items())
        ax.set_title(f"N = {c['N']}: {c['polygons']} of {c['regions']} regions cut the slice, "
                     f"{100 * c['area_fraction']:.1f} % feasible\n({fixed}; white: infeasible)", fontsize="small")
    finish(fig, axes, "Step 8: slices of the explicit partition, each region in its own colour\n"
           "(grey: no active constraint, the DLQR law)")
    d.save(fig, "partition_slice.png")


def offset_free(d):
    j = d.s.get("offset_free")
    if j is None:
        fig = Figure(figsize=(6, 2))
        fig.text(0.5, 0.5, "no offset-free step in this design", ha="center")
        d.save(fig, "offset_free.png")
        return
    cases = j["cases"]
    fig, axes = new_figure(len(cases), 2, figsize=(13.0, 3.1 * len(cases) + 1.2), sharex=False)
    col = d.s["trace_columns"]
    y_lo, y_hi = limits(d.s, "y", col["tracked_output"])
    u_lo, u_hi = limits(d.s, "u", 0)
    load = j["plant"]["input_disturbance"][0]
    fc = j["plant"]["friction"]["coulomb"]
    coulomb = f"; the hub's Coulomb friction, {fc:.3g} N m, opposes it while the hub moves" if fc else ""
    for row, case in enumerate(cases):
        ax_y, ax_u = axes[row][0], axes[row][1]
        for k, r in enumerate(case["runs"]):
            tr = d.trace(r["trace"])
            style = {"color": f"C{k}", "linewidth": 2.0 if r["controller"] == "offset_free" else 1.3,
                     "linestyle": "-" if r["controller"] == "offset_free" else "--"}
            m = r["metrics"]
            ax_y.plot(tr.t, tr.tracked, label=f"{r['label']}: mean |error| over the last second "
                      f"{r['final_error']:.2g}{' rad' if d.flexible_joint else ''}, "
                      f"{m['constraint_violations']} violations", **style)
            step_u(ax_u, tr, **style)
            if "dhat0" in tr.col:
                dh = tr.col["dhat0"][:-1]
                ax_u.plot(tr.t[:len(dh)], dh, color="0.35", linewidth=1.0, linestyle="-.",
                          label=f"offset-free MPC: its estimate d_hat of the input disturbance, ends at "
                                f"{dh[-1]:.3g}{U_UNIT}\n(the load is {load:.3g}{U_UNIT}{coulomb})")
            if k == 0:
                ax_y.plot(tr.t, tr.r, color="k", linewidth=0.8, label="reference r")
        limit_lines(ax_y, y_lo, y_hi)
        limit_lines(ax_u, u_lo, u_hi)
        ax_y.set_ylabel(f"{tr.tracked_name}{UNIT}")
        ax_u.set_ylabel(f"u{U_UNIT}")
        ax_y.set_title(f"{case['name']}: {case['reference']}", fontsize=9)
        ax_y.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.3), ncol=1, frameon=False)
        if ax_u.get_legend_handles_labels()[0]:
            ax_u.legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.3), frameon=False)
        for ax in (ax_y, ax_u):
            ax.set_xlabel("t [s]")
            ax.grid(True, alpha=0.3)
    p = j["plant"]
    what = []
    if p["friction"]["coulomb"] or p["friction"]["viscous"]:
        what.append(f"hub friction {p['friction']['coulomb']:g} N m Coulomb (tanh, {p['friction']['velocity']:g} "
                    f"rad/s) + {p['friction']['viscous']:g} N m s/rad")
    for key, v in p["mismatch"].items():
        if v != 1.0:
            what.append(f"{key} x {v:g}")
    dist = p["input_disturbance"]
    if any(x != 0 for x in dist):
        what.append(f"input disturbance {', '.join(f'{x:.3g}' for x in dist)}{U_UNIT}")
    step = next((c for c in cases if c["name"] == "step"), None)
    summary = ""
    if step is not None:
        err = {r["controller"]: r["final_error"] for r in step["runs"]}
        summary = (f"; step: explicit MPC error {err.get('explicit', float('nan')):.3g}, offset-free "
                   f"{err.get('offset_free', float('nan')):.2g}")
    fig.suptitle(wrap(f"Step 9: offset-free tracking, {p['kind']} plant with {'; '.join(what) or 'no disturbance'}, "
                      f"{j['sensor']} sensor; offset-free law N = {j['N']}: {j['regions']} regions "
                      f"(standard {j['regions_standard']}), {j['parameters']} parameters{summary}"), fontsize=9)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    d.save(fig, "offset_free.png")


FIGURES = [
    ("model_poles.png", model_poles),
    ("dlqr_tuning.png", dlqr_tuning),
    ("horizon.png", horizon),
    ("sampling_time.png", sampling_time),
    ("constraints.png", constraints),
    ("explicit.png", explicit),
    ("closed_loop_step.png", lambda d: closed_loop(d, "step", "closed_loop_step.png")),
    ("closed_loop_ramp.png", lambda d: closed_loop(d, "ramp", "closed_loop_ramp.png")),
    ("closed_loop_sine.png", lambda d: closed_loop(d, "sine", "closed_loop_sine.png")),
    ("closed_loop_constrained_step.png",
     lambda d: closed_loop(d, "constrained_step", "closed_loop_constrained_step.png")),
    ("partition_slice.png", partition_slice),
    ("offset_free.png", offset_free),
]


def main(argv):
    folder = argv[1] if len(argv) > 1 else os.path.dirname(os.path.abspath(__file__))
    try:
        d = Design(folder)
    except (OSError, ValueError, KeyError) as e:
        print(f"figures.py: {folder}: cannot read summary.json: {e}", file=sys.stderr)
        return 1
    failed = []
    for name, draw in FIGURES:
        try:
            draw(d)
        except Exception:  # draw the others, report this one
            failed.append(name)
            print(f"figures.py: {name} failed:", file=sys.stderr)
            traceback.print_exc()
    if failed:
        print(f"figures.py: {len(failed)} of {len(FIGURES)} figures failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
