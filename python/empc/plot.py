"""Plots of empc results (matplotlib; safe with the Agg backend).

* :func:`time_response` -- traces -> tracked output and reference, deflection (or second output),
  input; with the constraint lines.
* :func:`partition` -- a 2-D slice through the critical regions of an explicit solution, over any two
  parameters (by name or index) with the others fixed.
* :func:`law` and :func:`cost` -- the explicit law u(theta) and the QP's optimal cost over such a slice,
  as a colour map or a 3-D surface.
* :func:`region_counts` -- number of regions against the horizon.

Every function returns the matplotlib ``Figure`` and writes a PNG when ``path`` is given. Figures
are made with ``matplotlib.figure.Figure`` directly (no pyplot state), so they work headless and
need no closing.
"""

import math

import numpy as np
from matplotlib.figure import Figure

from . import _empc

__all__ = [
    "time_response",
    "partition",
    "law",
    "cost",
    "slice_polygons",
    "clip_polygon",
    "polygon_area",
    "region_counts",
]

# Units of the flexible joint's signals (the paper's: angles in rad, the motor voltage in V).
FLEXIBLE_JOINT_UNITS = {"theta": "rad", "alpha": "rad", "dtheta": "rad/s", "dalpha": "rad/s", "u": "V", "r": "rad"}


def _save(fig, path, dpi=110):
    if path is not None:
        fig.savefig(str(path), dpi=dpi)
    return fig


def _finite_limits(lo, hi, index):
    out = []
    for v in (lo, hi):
        v = np.asarray(v, dtype=float)
        if v.size > index and math.isfinite(v[index]):
            out.append(float(v[index]))
    return out


# ---- time responses -------------------------------------------------------------------------------


def _signal(trace, name):
    """The samples of one signal of a trace by name: an output, a state ("x:NAME" when an output has the
    same name), an input ("u", "u0", .. or its name) or the reference "r". Returns (t, values, is_input)."""
    outputs = list(trace.output_names) or [f"y{i}" for i in range(trace.y.shape[1])]
    states = list(trace.state_names) or [f"x{i}" for i in range(trace.x.shape[1])]
    inputs = list(trace.input_names) or [f"u{i}" for i in range(trace.u.shape[1] if trace.u.ndim == 2 else 1)]
    if name == "r":
        return trace.r, False
    if name.startswith("x:") and name[2:] in states:
        return trace.x[:, states.index(name[2:])], False
    if name.startswith("y:") and name[2:] in outputs:
        return trace.y[:, outputs.index(name[2:])], False
    if name in outputs:
        return trace.y[:, outputs.index(name)], False
    if name in states:
        return trace.x[:, states.index(name)], False
    for i, n in enumerate(inputs):
        if name in (n, f"u{i}") or (name == "u" and i == 0):
            return trace.u[:, i], True
    known = outputs + [s for s in states if s not in outputs] + inputs + ["r"]
    raise ValueError(f"time_response: no signal {name!r}; the trace has {', '.join(known)}")


def _label(name, units):
    base = name[2:] if name[:2] in ("x:", "y:") else name
    unit = units.get(base) or units.get(name)
    return f"{base} [{unit}]" if unit else base


def time_response(traces, labels=None, path=None, title=None, constraints=True, figsize=(7.5, 7.0), signals=None,
                  units=None):
    """Time responses of one or several traces (``empc.Trace``).

    ``signals``: the signals to draw, one subplot each, by name (see below); default: the tracked output
    with the reference, the deflection alpha (for the flexible joint; otherwise the next output) and the
    input. A name is an output, a state (``"x:NAME"`` where an output has the same name, e.g. a measured
    state), an input (``"u"``, ``"u0"``, .. or the input's name) or ``"r"``; the reference is drawn
    dashed on the tracked output's panel. ``units``: {name: unit} for the axis labels (default: the
    flexible joint's, rad, rad/s and V, for a flexible-joint trace). Dotted grey lines mark the limits
    of the first trace on the outputs and inputs when ``constraints``.
    """
    if not isinstance(traces, (list, tuple)):
        traces = [traces]
    if not traces:
        raise ValueError("time_response: no traces given")
    if labels is None:
        labels = [tr.controller for tr in traces]
    if len(labels) != len(traces):
        raise ValueError(f"time_response: {len(traces)} traces but {len(labels)} labels")
    first = traces[0]
    outputs = list(first.output_names) or [f"y{i}" for i in range(first.y.shape[1])]
    ny = first.y.shape[1]
    i_track = int(first.tracked_output)
    if units is None:
        units = dict(FLEXIBLE_JOINT_UNITS) if first.alpha_output >= 0 else {}
    if signals is None:
        i_second = (
            int(first.alpha_output) if first.alpha_output >= 0 else next((i for i in range(ny) if i != i_track), -1)
        )
        signals = [outputs[i_track]] + ([outputs[i_second]] if i_second >= 0 else []) + ["u"]
    signals = list(signals)
    if not signals:
        raise ValueError("time_response: no signals given")
    for name in signals:
        _signal(first, name)  # a clear error before drawing

    fig = Figure(figsize=figsize)
    axes = np.atleast_1d(fig.subplots(len(signals), 1, sharex=True))
    for ax, name in zip(axes, signals):
        for tr, label in zip(traces, labels):
            v, is_input = _signal(tr, name)
            if is_input:
                n = v.shape[0]
                if n:  # the input is held over [t_k, t_k+1): a step plot
                    ax.step(tr.t[: n + 1], np.concatenate([v, v[-1:]]), where="post", label=label)
            else:
                ax.plot(tr.t, v, label=label)
        plain = name[2:] if name.startswith("y:") else name
        if plain in outputs and outputs.index(plain) == i_track:
            ax.plot(first.t, first.r, "k--", linewidth=1.0, label="r")
        ax.set_ylabel(_label(name, units))
        if constraints:
            _, is_input = _signal(first, name)
            if is_input:
                inputs = list(first.input_names)
                k = inputs.index(name) if name in inputs else (int(name[1:]) if name[1:].isdigit() else 0)
                lims = _finite_limits(first.u_min, first.u_max, k)
            elif plain in outputs and not name.startswith("x:"):
                lims = _finite_limits(first.y_min, first.y_max, outputs.index(plain))
            else:
                lims = []
            for v in lims:
                ax.axhline(v, color="0.5", linestyle=":", linewidth=1.0)
        ax.grid(True, alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    axes[0].legend(loc="best", fontsize="small")
    fig.suptitle(title or (first.name or "closed loop") + f" ({first.reference})")
    fig.tight_layout()
    return _save(fig, path)


# ---- partitions -----------------------------------------------------------------------------------


def clip_polygon(vertices, a, b, tol=1e-12):
    """Clips a convex polygon (k x 2 vertices, in order) by the half-plane ``a . x <= b``
    (:func:`empc.clip_polygon`, the geometry of the C++ library)."""
    verts = np.asarray(vertices, dtype=float).reshape(-1, 2)
    return _empc.clip_polygon(verts, float(a[0]), float(a[1]), float(b), float(tol))


def polygon_area(vertices):
    """Area of a simple polygon (shoelace formula; :func:`empc.polygon_area`)."""
    return _empc.polygon_area(np.asarray(vertices, dtype=float).reshape(-1, 2))


def _slice_box(solution, dims, box):
    if box is not None:
        (x0, x1), (y0, y1) = box
        return float(x0), float(x1), float(y0), float(y1)
    lims = []
    for d in dims:
        lo, hi = float(solution.theta_lb[d]), float(solution.theta_ub[d])
        if not (math.isfinite(lo) and math.isfinite(hi)):
            # No explicit bound: the regions bound this parameter; take a box around all of them.
            ext = max((abs(float(r.center[d])) + 10.0 * float(r.radius) for r in solution.regions), default=1.0)
            big = 1e3 * max(ext, 1.0)
            lo = lo if math.isfinite(lo) else -big
            hi = hi if math.isfinite(hi) else big
        lims += [lo, hi]
    return tuple(lims)


def _param_index(solution, key, what="parameter"):
    """A parameter's index from its index or its name (solution.parameter_names)."""
    p = int(solution.p)
    if isinstance(key, str):
        names = list(solution.parameter_names)
        if key not in names:
            raise ValueError(f"{what} {key!r} is not a parameter of the solution ({', '.join(names)})")
        return names.index(key)
    k = int(key)
    if not 0 <= k < p:
        raise ValueError(f"{what} index {k} is out of range 0..{p - 1}")
    return k


def _dims(solution, dims, x, y):
    if x is None and y is None:
        return int(dims[0]), int(dims[1])
    if x is None or y is None:
        raise ValueError("give both x and y (parameter names or indices), or neither")
    return _param_index(solution, x, "x"), _param_index(solution, y, "y")


def _fixed_vector(solution, fixed):
    """The full parameter vector of a slice's fixed values: a dict {name or index: value}, a full-length
    vector, or None (zeros)."""
    p = int(solution.p)
    theta = np.zeros(p)
    if isinstance(fixed, dict):
        for k, v in fixed.items():
            theta[_param_index(solution, k, "fixed")] = float(v)
    elif fixed is not None:
        fixed = np.asarray(fixed, dtype=float)
        if fixed.shape != (p,):
            raise ValueError(f"slice_polygons: fixed must have {p} entries, got shape {fixed.shape}")
        theta[:] = fixed
    return theta


def slice_polygons(solution, dims=(0, 1), fixed=None, box=None, min_area=0.0):
    """The intersections of the regions with a 2-D slice of the parameter space.

    ``dims`` are the two parameter indices on the axes; the other parameters are held at ``fixed``
    (a full-length parameter vector whose entries at ``dims`` are ignored, or a dict
    {name or index: value}; default 0). Each region {E theta <= e} becomes the polygon
    {(a, b) : E[:, dims] (a, b) <= e - E[:, others] theta_others}, computed by clipping the box
    ``box = ((xmin, xmax), (ymin, ymax))`` (default: the region of interest) by each half-plane.
    Returns a list of (region index, k x 2 vertex array) for the non-empty polygons.

    A slice that lies in the hyperplane of a facet (a row with no component along ``dims`` that the
    fixed parameters meet with equality) touches the regions on both sides of it; the plane is then
    kept on one side only (:func:`empc.slice_polytope` perturbs it symbolically), so every point of the
    slice is drawn and counted once. The geometry is the C++ library's (``explicit_::slice_polytope``),
    the same that ``empc design`` draws its partition slice with.
    """
    p = int(solution.p)
    i, j = int(dims[0]), int(dims[1])
    if i == j or not (0 <= i < p and 0 <= j < p):
        raise ValueError(f"slice_polygons: dims must be two different parameter indices in 0..{p - 1}, got {dims}")
    theta = _fixed_vector(solution, fixed)
    theta[i] = theta[j] = 0.0
    x0, x1, y0, y1 = _slice_box(solution, (i, j), box)
    out = []
    for idx, reg in enumerate(solution.regions):
        poly = _empc.slice_polytope(np.asarray(reg.E, dtype=float), np.asarray(reg.e, dtype=float), i, j, theta,
                                    x0, x1, y0, y1)
        if len(poly) >= 3 and polygon_area(poly) > min_area:
            out.append((idx, poly))
    return out


def partition(solution, dims=(0, 1), fixed=None, box=None, path=None, title=None, ax=None, cmap="tab20",
              edgecolor="k", linewidth=0.3, figsize=(6.5, 5.5), x=None, y=None, units=None):
    """A 2-D slice through the partition of an explicit solution, each region in its own colour.

    ``x``, ``y``: the parameters on the axes by name or index (else ``dims``); the others are held at
    ``fixed`` ({name or index: value}, default 0), as MPT3's ``plot`` of a slice. See
    :func:`slice_polygons` for ``box``. ``units``: {parameter name: unit} for the axis labels. Draws into
    ``ax`` when given, else into a new figure.
    """
    dims = _dims(solution, dims, x, y)
    from matplotlib.collections import PolyCollection
    import matplotlib

    polys = slice_polygons(solution, dims, fixed, box)
    if ax is None:
        fig = Figure(figsize=figsize)
        ax = fig.add_subplot(1, 1, 1)
    else:
        fig = ax.figure
    colours = matplotlib.colormaps[cmap]
    ncol = getattr(colours, "N", 20)
    faces = [colours((idx * 7) % ncol) for idx, _ in polys]  # neighbours rarely share a colour
    coll = PolyCollection([v for _, v in polys], facecolors=faces, edgecolors=edgecolor, linewidths=linewidth)
    ax.add_collection(coll)
    if polys:
        allv = np.vstack([v for _, v in polys])
        lo, hi = allv.min(axis=0), allv.max(axis=0)
        pad = 0.03 * np.maximum(hi - lo, 1e-9)
        ax.set_xlim(lo[0] - pad[0], hi[0] + pad[0])
        ax.set_ylim(lo[1] - pad[1], hi[1] + pad[1])
    i, j = int(dims[0]), int(dims[1])
    ax.set_xlabel(_axis_name(solution, i, units))
    ax.set_ylabel(_axis_name(solution, j, units))
    ax.set_title(title or f"{len(polys)} of {len(solution.regions)} regions in the slice")
    fig.tight_layout()
    return _save(fig, path)


def _axis_name(solution, i, units):
    names = list(solution.parameter_names)
    name = names[i] if i < len(names) else f"theta{i}"
    unit = (units or {}).get(name)
    return f"{name} [{unit}]" if unit else name


def _slice_grid(solution, x, y, fixed, box, resolution):
    i, j = _dims(solution, (0, 1), x, y)
    theta = _fixed_vector(solution, fixed)
    if box is None:
        polys = slice_polygons(solution, (i, j), theta)
        if not polys:
            raise ValueError("the slice meets no region: choose other fixed values or a box")
        allv = np.vstack([v for _, v in polys])
        (x0, y0), (x1, y1) = allv.min(axis=0), allv.max(axis=0)
    else:
        (x0, x1), (y0, y1) = box
    n = int(resolution)
    if n < 2:
        raise ValueError(f"resolution must be at least 2, got {n}")
    xs, ys = np.linspace(x0, x1, n), np.linspace(y0, y1, n)
    X, Y = np.meshgrid(xs, ys)
    pts = np.tile(theta, (X.size, 1))
    pts[:, i], pts[:, j] = X.ravel(), Y.ravel()
    return i, j, X, Y, pts


def _draw_field(solution, i, j, X, Y, Z, label, surface, path, title, ax, cmap, figsize, units):
    if ax is None:
        fig = Figure(figsize=figsize)
        ax = fig.add_subplot(1, 1, 1, projection="3d" if surface else None)
    else:
        fig = ax.figure
    if surface:
        ax.plot_surface(X, Y, np.ma.masked_invalid(Z), cmap=cmap, linewidth=0, antialiased=False)
        ax.set_zlabel(label)
    else:
        mesh = ax.pcolormesh(X, Y, np.ma.masked_invalid(Z), cmap=cmap, shading="auto")
        fig.colorbar(mesh, ax=ax, label=label)
    ax.set_xlabel(_axis_name(solution, i, units))
    ax.set_ylabel(_axis_name(solution, j, units))
    if title is not None:
        ax.set_title(title)
    fig.tight_layout()
    return _save(fig, path)


def law(solution, x=None, y=None, fixed=None, output=0, box=None, resolution=200, surface=False, path=None,
        title=None, ax=None, cmap="viridis", figsize=(6.5, 5.0), units=None, label=None):
    """The explicit law's output ``output`` (z[output]: u0 for an MPC solution) over a 2-D slice, as
    MPT3's ``fplot``: a colour map (or with ``surface`` a 3-D surface) on a ``resolution`` x
    ``resolution`` grid of the box (default: the slice's extent), blank where no region holds the
    parameter. ``x``, ``y``, ``fixed`` and ``units`` as for :func:`partition`."""
    from . import _empc

    i, j, X, Y, pts = _slice_grid(solution, x, y, fixed, box, resolution)
    n_out = int(np.asarray(solution.regions[0].K).shape[0]) if len(solution.regions) else 1
    if not 0 <= int(output) < n_out:
        raise ValueError(f"output {output} is out of range 0..{n_out - 1}")
    ctl = _empc.ExplicitController(solution, int(output) + 1)
    _, values = ctl.evaluate_many(pts)
    Z = values[:, int(output)].reshape(X.shape)
    return _draw_field(solution, i, j, X, Y, Z, label or f"z[{int(output)}]", surface, path,
                       title if title is not None else "explicit law", ax, cmap, figsize, units)


def cost(solution, qp, x=None, y=None, fixed=None, box=None, resolution=200, surface=False, path=None, title=None,
         ax=None, cmap="viridis", figsize=(6.5, 5.0), units=None):
    """The optimal cost 1/2 z'Hz + (f + F theta)'z of the QP ``qp`` (an ``empc.ParametricQp`` or
    ``empc.CondensedMpc``) at the explicit solution z(theta) over a 2-D slice, as :func:`law` (the terms
    in theta alone, which the QP does not carry, are left out)."""
    from . import _empc

    qp = getattr(qp, "qp", qp)
    H, f, F = np.asarray(qp.H), np.asarray(qp.f), np.asarray(qp.F)
    i, j, X, Y, pts = _slice_grid(solution, x, y, fixed, box, resolution)
    ctl = _empc.ExplicitController(solution, int(qp.n))
    _, Zs = ctl.evaluate_many(pts)
    lin = f[None, :] + pts @ F.T
    J = 0.5 * np.einsum("ni,ij,nj->n", Zs, H, Zs) + np.einsum("ni,ni->n", lin, Zs)
    return _draw_field(solution, i, j, X, Y, J.reshape(X.shape), "QP cost 1/2 z'Hz + (f + F theta)'z", surface, path,
                       title if title is not None else "optimal cost", ax, cmap, figsize, units)


# ---- region counts --------------------------------------------------------------------------------


def region_counts(counts, path=None, reference=None, reference_label="paper", label="empc", kind="bar",
                  title="Critical regions against the horizon", logy=False, figsize=(6.0, 4.0)):
    """Number of regions against the horizon N.

    ``counts`` is a dict {N: regions} (or a list of (N, regions)); ``reference`` an optional second
    series of the same form (e.g. the paper's counts). ``kind`` is "bar" or "line".
    """
    data = dict(counts)
    if not data:
        raise ValueError("region_counts: no counts given")
    if kind not in ("bar", "line"):
        raise ValueError(f"region_counts: kind must be 'bar' or 'line', got {kind!r}")
    ns = sorted(data)
    ref = dict(reference) if reference else {}
    fig = Figure(figsize=figsize)
    ax = fig.add_subplot(1, 1, 1)
    x = np.arange(len(ns))
    if kind == "bar":
        width = 0.4 if ref else 0.6
        bars = ax.bar(x - (width / 2 if ref else 0), [data[n] for n in ns], width, label=label)
        ax.bar_label(bars, fontsize="small")
        if ref:
            rb = ax.bar(x + width / 2, [ref.get(n, 0) for n in ns], width, label=reference_label)
            ax.bar_label(rb, fontsize="small")
        ax.set_xticks(x, [str(n) for n in ns])
    else:
        ax.plot(ns, [data[n] for n in ns], "o-", label=label)
        if ref:
            rn = sorted(ref)
            ax.plot(rn, [ref[n] for n in rn], "s--", label=reference_label)
        ax.set_xticks(ns)
    if logy:
        ax.set_yscale("log")
    ax.set_xlabel("horizon N")
    ax.set_ylabel("regions")
    ax.set_title(title)
    ax.grid(True, axis="y", alpha=0.3)
    if ref:
        ax.legend()
    fig.tight_layout()
    return _save(fig, path)
