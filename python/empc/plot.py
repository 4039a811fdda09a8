"""Plots of empc results (matplotlib; safe with the Agg backend).

* :func:`time_response` -- traces -> tracked output and reference, deflection (or second output),
  input; with the constraint lines.
* :func:`partition` -- a 2-D slice through the critical regions of an explicit solution.
* :func:`region_counts` -- number of regions against the horizon.

Every function returns the matplotlib ``Figure`` and writes a PNG when ``path`` is given. Figures
are made with ``matplotlib.figure.Figure`` directly (no pyplot state), so they work headless and
need no closing.
"""

import math

import numpy as np
from matplotlib.figure import Figure

__all__ = ["time_response", "partition", "slice_polygons", "clip_polygon", "polygon_area", "region_counts"]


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


def time_response(traces, labels=None, path=None, title=None, constraints=True, figsize=(7.5, 7.0)):
    """Time responses of one or several traces (``empc.Trace``).

    Subplots: the tracked output with the reference, the deflection alpha (for the flexible joint;
    otherwise the next output), and the input u. Dashed grey lines mark the output and input limits
    of the first trace when ``constraints``.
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
    names = list(first.output_names) or [f"y{i + 1}" for i in range(first.y.shape[1])]
    ny = first.y.shape[1]
    i_track = int(first.tracked_output)
    i_second = int(first.alpha_output) if first.alpha_output >= 0 else next((i for i in range(ny) if i != i_track), -1)
    rows = 3 if i_second >= 0 else 2

    fig = Figure(figsize=figsize)
    axes = fig.subplots(rows, 1, sharex=True)
    ax_track, ax_u = axes[0], axes[-1]
    for tr, label in zip(traces, labels):
        t, y = tr.t, tr.y
        ax_track.plot(t, y[:, i_track], label=label)
        if rows == 3:
            axes[1].plot(t, y[:, i_second], label=label)
        u = tr.u
        if u.shape[0]:
            # The input is held over [t_k, t_k+1): a step plot.
            ax_u.step(t[: u.shape[0] + 1], np.vstack([u, u[-1:]])[:, 0], where="post", label=label)
    ax_track.plot(first.t, first.r, "k--", linewidth=1.0, label="r")
    ax_track.set_ylabel(names[i_track] if i_track < len(names) else "y")
    if rows == 3:
        axes[1].set_ylabel(names[i_second] if i_second < len(names) else "y")
    ax_u.set_ylabel(first.input_names[0] if len(first.input_names) else "u")
    ax_u.set_xlabel("t [s]")
    if constraints:
        for ax, lo, hi, idx in ((ax_track, first.y_min, first.y_max, i_track), (ax_u, first.u_min, first.u_max, 0)):
            for v in _finite_limits(lo, hi, idx):
                ax.axhline(v, color="0.5", linestyle=":", linewidth=1.0)
        if rows == 3:
            for v in _finite_limits(first.y_min, first.y_max, i_second):
                axes[1].axhline(v, color="0.5", linestyle=":", linewidth=1.0)
    for ax in axes:
        ax.grid(True, alpha=0.3)
    ax_track.legend(loc="best", fontsize="small")
    fig.suptitle(title or (first.name or "closed loop") + f" ({first.reference})")
    fig.tight_layout()
    return _save(fig, path)


# ---- partitions -----------------------------------------------------------------------------------


def clip_polygon(vertices, a, b, tol=1e-12):
    """Clips a convex polygon (k x 2 vertices, in order) by the half-plane ``a . x <= b``."""
    verts = np.asarray(vertices, dtype=float)
    if len(verts) == 0:
        return verts.reshape(0, 2)
    a = np.asarray(a, dtype=float)
    s = verts @ a - b
    if np.all(s <= tol):
        return verts
    if np.all(s > tol):
        return verts[:0]
    out = []
    k = len(verts)
    for i in range(k):
        j = (i + 1) % k
        si, sj = s[i], s[j]
        if si <= tol:
            out.append(verts[i])
        if (si <= tol) != (sj <= tol):
            w = si / (si - sj)
            out.append(verts[i] + w * (verts[j] - verts[i]))
    return np.array(out).reshape(-1, 2)


def polygon_area(vertices):
    """Area of a simple polygon (shoelace formula)."""
    v = np.asarray(vertices, dtype=float)
    if len(v) < 3:
        return 0.0
    x, y = v[:, 0], v[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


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


def slice_polygons(solution, dims=(0, 1), fixed=None, box=None, min_area=0.0):
    """The intersections of the regions with a 2-D slice of the parameter space.

    ``dims`` are the two parameter indices on the axes; the other parameters are held at ``fixed``
    (a full-length parameter vector whose entries at ``dims`` are ignored, or a dict
    {index: value}; default 0). Each region {E theta <= e} becomes the polygon
    {(a, b) : E[:, dims] (a, b) <= e - E[:, others] theta_others}, computed by clipping the box
    ``box = ((xmin, xmax), (ymin, ymax))`` (default: the region of interest) by each half-plane.
    Returns a list of (region index, k x 2 vertex array) for the non-empty polygons.

    A slice that lies in the hyperplane of a facet (a row with no component along ``dims`` that the
    fixed parameters meet with equality) touches the regions on both sides of it; the region is then
    kept only on one side (the side the first non-zero coefficient of the row points away from), so
    every point of the slice is drawn and counted once.
    """
    p = int(solution.p)
    i, j = int(dims[0]), int(dims[1])
    if i == j or not (0 <= i < p and 0 <= j < p):
        raise ValueError(f"slice_polygons: dims must be two different parameter indices in 0..{p - 1}, got {dims}")
    theta = np.zeros(p)
    if isinstance(fixed, dict):
        for k, v in fixed.items():
            theta[int(k)] = float(v)
    elif fixed is not None:
        fixed = np.asarray(fixed, dtype=float)
        if fixed.shape != (p,):
            raise ValueError(f"slice_polygons: fixed must have {p} entries, got shape {fixed.shape}")
        theta[:] = fixed
    theta[i] = theta[j] = 0.0
    x0, x1, y0, y1 = _slice_box(solution, (i, j), box)
    start = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    out = []
    for idx, reg in enumerate(solution.regions):
        E, e = np.asarray(reg.E), np.asarray(reg.e)
        rhs = e - E @ theta
        A2 = E[:, [i, j]]
        poly = start
        ok = True
        for row in range(len(rhs)):
            a = A2[row]
            if abs(a[0]) + abs(a[1]) < 1e-14:
                if rhs[row] < -1e-9:
                    ok = False
                    break
                if rhs[row] <= 1e-9:  # the slice lies on this row's hyperplane: keep one side
                    nz = np.flatnonzero(np.abs(E[row]) > 1e-14)
                    if len(nz) and E[row, nz[0]] > 0:
                        ok = False
                        break
                continue
            poly = clip_polygon(poly, a, rhs[row])
            if len(poly) < 3:
                ok = False
                break
        if ok and polygon_area(poly) > min_area:
            out.append((idx, poly))
    return out


def partition(solution, dims=(0, 1), fixed=None, box=None, path=None, title=None, ax=None, cmap="tab20",
              edgecolor="k", linewidth=0.3, figsize=(6.5, 5.5)):
    """A 2-D slice through the partition of an explicit solution, each region in its own colour.

    See :func:`slice_polygons` for ``dims``, ``fixed`` and ``box``. Draws into ``ax`` when given,
    else into a new figure.
    """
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
    names = list(solution.parameter_names)
    i, j = int(dims[0]), int(dims[1])
    ax.set_xlabel(names[i] if i < len(names) else f"theta{i}")
    ax.set_ylabel(names[j] if j < len(names) else f"theta{j}")
    ax.set_title(title or f"{len(polys)} of {len(solution.regions)} regions in the slice")
    fig.tight_layout()
    return _save(fig, path)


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
