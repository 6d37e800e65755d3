#!/usr/bin/env python3
"""hdz plot: PNG figures of the in-situ HDZ analysis from a run's HDF5 file.

    hdz_plot.py RUN.h5 [--out DIR] [--figures maps,profile,...]

Works on a complete file and on one that is still being written (RUN.h5.partial): the file is
opened read-only without HDF5 file locking, and copied first if that fails. Whatever a file does
not hold yet (no maps, no fits, no tracers) is skipped with a note.
"""
import argparse
import os
import shutil
import sys
import tempfile

os.environ.setdefault("HDF5_USE_FILE_LOCKING", "FALSE")  # read while the run writes

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import h5py  # noqa: E402
import numpy as np  # noqa: E402


def _lookup3(data):
    """Bob Jenkins' lookup3 hashlittle (initval 0), the checksum of HDF5 superblocks v2/v3."""
    M = 0xFFFFFFFF

    def rot(x, k):
        return ((x << k) | (x >> (32 - k))) & M

    n = len(data)
    a = b = c = (0xDEADBEEF + n) & M
    k = 0
    while n > 12:
        a = (a + int.from_bytes(data[k:k + 4], "little")) & M
        b = (b + int.from_bytes(data[k + 4:k + 8], "little")) & M
        c = (c + int.from_bytes(data[k + 8:k + 12], "little")) & M
        a = (a - c) & M; a ^= rot(c, 4); c = (c + b) & M
        b = (b - a) & M; b ^= rot(a, 6); a = (a + c) & M
        c = (c - b) & M; c ^= rot(b, 8); b = (b + a) & M
        a = (a - c) & M; a ^= rot(c, 16); c = (c + b) & M
        b = (b - a) & M; b ^= rot(a, 19); a = (a + c) & M
        c = (c - b) & M; c ^= rot(b, 4); b = (b + a) & M
        n -= 12
        k += 12
    if n == 0:
        return c
    tail = data[k:k + n] + bytes(12 - n)
    a = (a + int.from_bytes(tail[0:4], "little")) & M
    b = (b + int.from_bytes(tail[4:8], "little")) & M
    c = (c + int.from_bytes(tail[8:12], "little")) & M
    c ^= b; c = (c - rot(b, 14)) & M
    a ^= c; a = (a - rot(c, 11)) & M
    b ^= a; b = (b - rot(a, 25)) & M
    c ^= b; c = (c - rot(b, 16)) & M
    a ^= c; a = (a - rot(c, 4)) & M
    b ^= a; b = (b - rot(a, 14)) & M
    c ^= b; c = (c - rot(b, 24)) & M
    return c


def _clear_write_flag(path):
    """A copy of a file that a writer holds open still says "open for write" in its superblock
    (v2/v3: byte 11), which makes HDF5 refuse it; clear the flag and fix the checksum, as
    h5clear -s does. Returns False if the superblock is not the expected kind."""
    with open(path, "r+b") as fh:
        sb = bytearray(fh.read(64))
        if sb[:8] != b"\x89HDF\r\n\x1a\n" or sb[8] not in (2, 3):
            return False
        size = 12 + 4 * sb[9]
        if _lookup3(bytes(sb[:size])) != int.from_bytes(sb[size:size + 4], "little"):
            return False
        sb[11] = 0
        sb[size:size + 4] = _lookup3(bytes(sb[:size])).to_bytes(4, "little")
        fh.seek(0)
        fh.write(sb[:size + 4])
    return True


def open_run(path):
    """Open read-only. A file that the run still holds open for writing (RUN.h5.partial,
    flushed after every frame) is copied, its write flag cleared, and the copy opened."""
    if not os.path.exists(path) and os.path.exists(path + ".partial"):
        path = path + ".partial"
    try:
        return h5py.File(path, "r"), None
    except OSError:
        tmp = tempfile.NamedTemporaryFile(suffix=".h5", delete=False)
        tmp.close()
        shutil.copyfile(path, tmp.name)
        if not _clear_write_flag(tmp.name):
            note("could not clear the write flag of the copy of " + path)
        try:
            return h5py.File(tmp.name, "r"), tmp.name
        except OSError:
            os.unlink(tmp.name)
            raise


def get(f, name):
    return np.asarray(f[name]) if name in f else None


def note(msg):
    print("hdz plot: " + msg, file=sys.stderr)


def savefig(fig, out, name):
    path = os.path.join(out, name)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    print(path)


def _map_panels(g, thr, x_B, H_B, title):
    """The T_s^N, T_t^N, T_r^N (log10, HDZ in red, T^N = thr in white) and solid-fraction maps of a
    field group, or None if it holds none."""
    if "x" not in g or "z" not in g:
        return None
    x, z = np.asarray(g["x"]), np.asarray(g["z"])
    panels = [("T_sN", "hdz_s", r"$T_s^N$"), ("T_tN", "hdz_t", r"$T_t^N$"), ("T_rN", "hdz_r", r"$T_r^N$"),
              ("phi", None, "solid fraction")]
    panels = [p for p in panels if p[0] in g]
    if not panels:
        return None
    fig, axes = plt.subplots(len(panels), 1, figsize=(10, 2.2 * len(panels)), sharex=True, squeeze=False)
    for ax, (name, mask, label) in zip(axes[:, 0], panels):
        data = np.asarray(g[name], dtype=float)
        if name.endswith("N"):
            with np.errstate(divide="ignore", invalid="ignore"):
                img = np.log10(np.where(data > 0, data, 1e-12))
            img = np.where(np.isfinite(data), img, np.nan)
            im = ax.pcolormesh(x, z, img, shading="nearest", cmap="viridis", vmin=-6, vmax=0)
            fig.colorbar(im, ax=ax, label="log10 " + label)
            ax.contour(x, z, np.nan_to_num(data, nan=1.0), levels=[thr], colors="w", linewidths=0.6)
            if mask and mask in g and np.any(np.asarray(g[mask]) > 0):
                ax.contour(x, z, np.asarray(g[mask], dtype=float), levels=[0.5], colors="r", linewidths=1.2)
        else:
            im = ax.pcolormesh(x, z, data, shading="nearest", cmap="cividis")
            fig.colorbar(im, ax=ax, label=label)
        if np.isfinite(x_B) and np.isfinite(H_B):
            ax.axvline(x_B, color="k", lw=0.8)
            ax.plot([x_B, x_B], [0, H_B], color="k", lw=3)
        ax.set_ylabel("z [m]")
        ax.set_aspect("equal", adjustable="box")
    axes[0, 0].set_title(title)
    axes[-1, 0].set_xlabel("x [m]")
    return fig, axes


def _analysis_attrs(f):
    a = f["analysis"].attrs if "analysis" in f else {}
    return a.get("hdz_threshold", 1e-3), a.get("x_B", np.nan), a.get("H_B", np.nan)


def fig_maps(f, out):
    if "fields" not in f:
        note("no /fields: no maps")
        return
    thr, x_B, H_B = _analysis_attrs(f)
    for step in sorted(f["fields"].keys(), key=lambda s: int(s) if s.isdigit() else 0):
        g = f["fields"][step]
        t = g.attrs.get("time", np.nan)
        made = _map_panels(g, thr, x_B, H_B, "step %s, t = %.4g s (red: HDZ, white: T^N = %g)" % (step, t, thr))
        if made is None:
            continue
        made[0].tight_layout()
        savefig(made[0], out, "maps_%s.png" % step)


def fig_headline(f, out):
    """The headline's mean maps (the block the summary reports, docs/analysis.md "Headline") with the
    zone's boundary points and alpha's line, and its bottom-layer profile with the sigmoid fit."""
    if "headline" not in f:
        note("no /headline: no headline figure (no 0.1 s block completed while the flow moved)")
        return
    g = f["headline"]
    thr, x_B, H_B = _analysis_attrs(f)
    t0, t1, n = g.attrs.get("t_first", np.nan), g.attrs.get("t_last", np.nan), g.attrs.get("frames", 0)
    L_d, alpha = (list(g["L_d_alpha"]) + [np.nan, np.nan])[:2] if "L_d_alpha" in g else (np.nan, np.nan)
    made = _map_panels(g, thr, x_B, H_B, "headline: mean maps of %d frames, t = %.3f to %.3f s: L_d = %.3f m, "
                       "alpha = %.1f deg" % (n, t0, t1, L_d, alpha))
    if made is None:
        return
    fig, axes = made
    bx, bz = get(f, "headline/boundary_x"), get(f, "headline/boundary_z")
    if bx is not None and len(bx) > 0:
        axes[0, 0].plot(bx, bz, "o", color="orange", ms=3)
        if len(bx) >= 2:
            b, a = np.polyfit(bz, bx, 1)
            zz = np.array([0.0, max(bz)])
            axes[0, 0].plot(a + b * zz, zz, "-", color="orange", lw=1)
    fig.tight_layout()
    savefig(fig, out, "headline_maps.png")
    if "profile_x" not in g:
        return
    x, y = np.asarray(g["profile_x"]), np.asarray(g["profile_Ts"])
    fig, ax = plt.subplots(figsize=(8, 4))
    ax.plot(x, y, ".", ms=4, label=r"$T_s$ (bottom layer, block mean)")
    p = get(f, "headline/fit_params")
    R2 = get(f, "headline/fit_R2")
    if p is not None and np.all(np.isfinite(p)) and p[3] != 0 and len(x) > 1:
        xx = np.linspace(x.min(), x.max(), 2000)
        with np.errstate(over="ignore"):
            s = 1 / (1 + np.exp(-(xx - p[2]) / p[3]))
        ax.plot(xx, p[0] + (p[1] - p[0]) * s, "-",
                label="Boltzmann fit: x_i = %.3f m, d = %.3g m, R2 = %.3f" % (p[2], p[3], R2[0] if R2 is not None else np.nan))
    if np.isfinite(L_d) and L_d > 0:
        ax.axvline(x_B - L_d, color="r", lw=0.8, ls=":", label="dead zone's toe (x_B - L_d)")
    resolved = g.attrs.get("transition_resolved", 0)
    ax.set_title("headline profile, t = %.3f to %.3f s (transition %s)" % (t0, t1, "resolved" if resolved else "not resolved"))
    ax.set_xlabel("x [m]")
    ax.set_ylabel(r"$T_s$")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    savefig(fig, out, "headline_profile.png")


def _space_fit_at(f, t):
    """The /fits/space parameters (T_HDZ, T_DGI, x_i, d) of the frame at time t, or None."""
    ft, fp = get(f, "fits/space/time"), get(f, "fits/space/params")
    if ft is None or fp is None or len(ft) == 0:
        return None
    k = int(np.argmin(np.abs(ft[:len(fp)] - t)))
    p = fp[k]
    return p if abs(ft[k] - t) < 1e-12 + 1e-9 * abs(t) and np.all(np.isfinite(p)) and p[3] != 0 else None


def fig_profile(f, out):
    if "fields" not in f:
        return
    for step in f["fields"].keys():
        g = f["fields"][step]
        if "profile_x" not in g:
            continue
        x, y = np.asarray(g["profile_x"]), np.asarray(g["profile_Ts"])
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.plot(x, y, ".", ms=3, label=r"$T_s$ (bottom layer)")
        ax.set_xlabel("x [m]")
        ax.set_ylabel(r"$T_s$")
        p = _space_fit_at(f, g.attrs.get("time", np.nan))
        if p is not None and len(x) > 1:
            # The fit and its slope on a fine grid: a sharp transition falls between windows.
            xx = np.linspace(x.min(), x.max(), 2000)
            with np.errstate(over="ignore"):
                s = 1 / (1 + np.exp(-(xx - p[2]) / p[3]))
            ax.plot(xx, p[0] + (p[1] - p[0]) * s, "-", label="Boltzmann fit")
            ax2 = ax.twinx()
            ax2.plot(xx, np.abs((p[1] - p[0]) * s * (1 - s) / p[3]), "r--")
            ax2.set_ylabel(r"$|\partial T_s/\partial x|$ of the fit", color="r")
            lim = get(f, "fits/space/limits")
            if lim is not None:
                ft = get(f, "fits/space/time")
                k = int(np.argmin(np.abs(ft[:len(lim)] - g.attrs.get("time", np.nan))))
                for xv, lab in zip(lim[k], ("x_DGI", "x*", "x_HDZ")):
                    if np.isfinite(xv):
                        ax.axvline(xv, color="gray", lw=0.7, ls=":")
                        ax.text(xv, ax.get_ylim()[1], lab, fontsize=7, ha="center", va="bottom")
        ax.legend(loc="upper left")
        ax.set_title("transition profile, step %s" % step, pad=14)
        fig.tight_layout()
        savefig(fig, out, "profile_%s.png" % step)


def fig_timeseries(f, out):
    t = get(f, "timeseries/time")
    if t is None or len(t) == 0:
        note("no /timeseries: no time series")
        return
    fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
    for ax, (name, label) in zip(axes.flat, [("L_d", r"$L_d$ [m]"), ("alpha", r"$\alpha$ [deg]"),
                                             ("N_Fr", r"$N_{Fr}$"), ("h", "h [m]")]):
        y = get(f, "timeseries/" + name)
        if y is not None:
            n = min(len(t), len(y))
            ax.plot(t[:n], y[:n], label="depth-averaged v" if name == "N_Fr" else None)
        if name == "N_Fr":
            # The front velocity's N_Fr beside it (SPEC section 5), where the file has it.
            yf = get(f, "timeseries/N_Fr_front")
            if yf is not None:
                n = min(len(t), len(yf))
                ax.plot(t[:n], yf[:n], label="front velocity")
                ax.legend(loc="upper right", fontsize=8)
        ax.set_ylabel(label)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.tight_layout()
    savefig(fig, out, "timeseries_Ld_alpha.png")


def fig_front(f, out):
    """The incoming surge: leading grain and body front against time, and their velocities beside the
    depth-averaged velocity at the gauge (docs/analysis.md, "Incoming flow")."""
    t = get(f, "timeseries/time")
    xb = get(f, "timeseries/x_front_body")
    if t is None or xb is None or len(xb) == 0:
        note("no /timeseries/x_front_body (a run before the front velocity existed): no front figure")
        return
    an = f["analysis"].attrs
    x_B = float(an["x_B"]) if "x_B" in an else np.nan
    t_imp = float(an["t_impact"]) if "t_impact" in an else np.nan
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    n = min(len(t), len(xb))
    lead = get(f, "timeseries/x_front")
    if lead is not None:
        axes[0].plot(t[:n], lead[:n], lw=0.8, label="leading grain max(x + r)")
    axes[0].plot(t[:n], xb[:n], label="body front (%.3g m$^2$ of solid ahead per unit width)" % float(an.get("front_solid_area", np.nan)))
    if np.isfinite(x_B):
        axes[0].axhline(x_B, color="k", lw=0.8, label="barrier face")
    axes[0].set_ylabel("x [m]")
    axes[0].legend(fontsize=8)
    for name, lab in (("v_front_lead", "leading grain"), ("v_front", "body front"), ("v", "depth-averaged at the gauge")):
        y = get(f, "timeseries/" + name)
        if y is not None:
            m = min(n, len(y))
            axes[1].plot(t[:m], y[:m], lw=0.8 if name == "v_front_lead" else 1.2, label=lab)
    axes[1].set_ylabel("v [m/s] (slopes over %.3g s)" % float(an.get("front_window", np.nan)))
    axes[1].set_xlabel("t [s]")
    for ax in axes:
        if np.isfinite(t_imp):
            ax.axvline(t_imp, color="gray", lw=0.7, ls=":")
    axes[1].legend(fontsize=8)
    fig.tight_layout()
    savefig(fig, out, "front.png")


def fig_roses(f, out):
    xi = get(f, "timeseries/xi_c")
    t = get(f, "timeseries/time")
    if xi is None or xi.ndim != 2 or xi.shape[0] == 0:
        note("no /timeseries/xi_c: no roses")
        return
    rows = [k for k in range(xi.shape[0]) if np.nansum(xi[k]) > 0]
    if not rows:
        note("xi_c is empty (no contacts in the zone yet): no roses")
        return
    stages = sorted(set(rows[int(round(q * (len(rows) - 1)))] for q in (0, 1 / 3, 2 / 3, 1)))
    fig, axes = plt.subplots(1, len(stages), subplot_kw={"projection": "polar"}, figsize=(3.2 * len(stages), 3.4))
    axes = np.atleast_1d(axes)
    width = np.pi / xi.shape[1]
    for ax, k in zip(axes, stages):
        theta = (np.arange(xi.shape[1]) + 0.5) * width
        counts = xi[k] / max(np.nansum(xi[k]), 1)
        ax.bar(np.concatenate([theta, theta + np.pi]), np.concatenate([counts, counts]), width=width, alpha=0.8)
        ax.set_title("t = %.3g s" % (t[k] if t is not None and k < len(t) else k), fontsize=9)
        ax.set_yticklabels([])
    fig.suptitle(r"contact fabric $\xi_c$ in the statistical zone")
    fig.tight_layout()
    savefig(fig, out, "xi_c_roses.png")


def fig_monitored(f, out):
    t = get(f, "timeseries/time")
    ts = get(f, "timeseries/Ts_monitored")
    if t is None or ts is None or ts.ndim != 2:
        note("no monitored windows")
        return
    mon = get(f, "analysis/monitored")
    fig, ax = plt.subplots(figsize=(8, 4))
    n = min(len(t), ts.shape[0])
    for k in range(ts.shape[1]):
        lab = "window %d" % k if mon is None else "(x-x_B)/H_B=%.3g, z/H_B=%.3g" % tuple(mon[k])
        line, = ax.plot(t[:n], ts[:n, k], ".", ms=3, label=lab)
        p = get(f, "fits/time/%d/params" % k)
        if p is not None and np.all(np.isfinite(p)):
            tt = np.linspace(t[0], t[n - 1], 400)
            ax.plot(tt, p[0] + (p[1] - p[0]) / (1 + np.exp(-(tt - p[2]) / p[3])), "-", color=line.get_color())
    ax.set_yscale("log")
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$T_s$")
    ax.legend(fontsize=8)
    fig.tight_layout()
    savefig(fig, out, "Ts_monitored.png")


def fig_tracers(f, out):
    if "tracers" not in f or len(f["tracers"].keys()) == 0:
        note("no /tracers")
        return
    names = list(f["tracers"].keys())
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 3 * len(names)), squeeze=False)
    for ax, name in zip(axes[:, 0], names):
        g = f["tracers"][name]
        t = np.asarray(g["time"]) if "time" in g else None
        if t is None:
            continue
        for key, label in [("E_kt", r"$E_k^t$"), ("E_kr", r"$E_k^r$"), ("dE_p", r"$\Delta E_p$"),
                           ("E_d_accumulated", r"$E_d$")]:
            if key in g:
                y = np.asarray(g[key])
                n = min(len(t), len(y))
                ax.plot(t[:n], y[:n], label=label)
        ax.set_title("tracked group '%s' (equivalent grain)" % name)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("J")
        ax.legend(fontsize=8)
    fig.tight_layout()
    savefig(fig, out, "tracers.png")


def fig_energy(f, out):
    t = get(f, "timeseries/time")
    if t is None or "timeseries/E_kt" not in f:
        note("no energy budget")
        return
    fig, (ax, ax2) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
    n = len(t)
    for key, label in [("E_kt", r"$E_k^t$"), ("E_kr", r"$E_k^r$"), ("E_p", r"$E_p - E_p(0)$"),
                       ("E_dissipated", "dissipated"), ("W_fluid", "work of fluid forces")]:
        y = get(f, "timeseries/" + key)
        if y is None:
            continue
        m = min(n, len(y))
        y = y[:m] - (y[0] if key == "E_p" and m else 0)
        ax.plot(t[:m], y, label=label)
    ax.set_ylabel("J")
    ax.legend(fontsize=8)
    c = get(f, "timeseries/energy_closure_rel")
    if c is not None:
        m = min(n, len(c))
        ax2.plot(t[:m], c[:m])
    ax2.set_ylabel("closure error (relative)")
    ax2.set_xlabel("t [s]")
    fig.tight_layout()
    savefig(fig, out, "energy_budget.png")


def _resolved_scene(f):
    """The run's resolved scene (TOML echo) as a dict, or {}."""
    try:
        import tomllib
        text = f["scene/resolved"][()]
        return tomllib.loads(text.decode() if isinstance(text, bytes) else str(text))
    except Exception:
        return {}


def fig_fluid(f, out):
    """Slurry fraction and speed on the mid-width plane at each /fluid/fields time, and the
    per-exchange series (volume, sub-steps, front, virtual-mass limit)."""
    if "fluid/fields" not in f and "fluid/series" not in f:
        note("no /fluid: a dry run")
        return
    sc = _resolved_scene(f)
    h = sc.get("fluid", {}).get("cell_size", np.nan)
    geo = sc.get("geometry", {})
    x_B, H_B, W_B = geo.get("barrier_x", np.nan), geo.get("barrier_height", np.nan), geo.get("barrier_thickness", 0.0)
    if "fluid/fields" in f and np.isfinite(h):
        for step in sorted(f["fluid/fields"].keys()):
            g = f["fluid/fields"][step]
            a = np.asarray(g["alpha"], dtype=float)  # (z, y, x)
            nz, ny, nx = a.shape
            j = ny // 2
            x = (np.arange(nx) + 0.5) * h
            z = (np.arange(nz) + 0.5) * h
            sp = np.sqrt(sum(np.asarray(g[c], dtype=float)[:, j, :] ** 2 for c in ("u_x", "u_y", "u_z")))
            solid = np.asarray(g["solid"], dtype=float)[:, j, :] if "solid" in g else np.zeros((nz, nx))
            fig, axes = plt.subplots(2, 1, figsize=(10, 4.6), sharex=True)
            im = axes[0].pcolormesh(x, z, np.ma.masked_where(solid > 0, a[:, j, :]), shading="nearest",
                                    cmap="YlOrBr", vmin=0, vmax=1)
            fig.colorbar(im, ax=axes[0], label=r"slurry fraction $\alpha$")
            im = axes[1].pcolormesh(x, z, np.ma.masked_where(solid > 0, sp), shading="nearest", cmap="magma")
            fig.colorbar(im, ax=axes[1], label="|u| [m/s]")
            axes[1].contour(x, z, a[:, j, :], levels=[0.5], colors="c", linewidths=0.8)
            for ax in axes:
                if np.isfinite(x_B) and np.isfinite(H_B):
                    ax.add_patch(plt.Rectangle((x_B, 0), W_B, H_B, color="0.3"))
                ax.set_ylabel("z [m]")
                ax.set_aspect("equal", adjustable="box")
            axes[0].set_title("fluid at t = %.3g s (mid-width plane; cyan: alpha = 1/2)" % g.attrs.get("time", np.nan))
            axes[1].set_xlabel("x [m] (along the bed)")
            fig.tight_layout()
            savefig(fig, out, "fluid_%s.png" % step)
    if "fluid/series" in f:
        s = f["fluid/series"]
        t = np.asarray(s["time"])
        fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
        v = np.asarray(s["slurry_volume"])
        axes[0].plot(t, (v - v[0]) / v[0], label="slurry volume (relative change)")
        if "vof_clipped" in s:
            axes[0].plot(t, -np.cumsum(np.asarray(s["vof_clipped"])) / v[0], "--", label="- cumulative VOF clip")
        axes[0].legend(fontsize=8)
        axes[1].plot(t, np.asarray(s["front"]), label="slurry front x [m]")
        if np.isfinite(x_B):
            axes[1].axhline(x_B, color="k", lw=0.8, label="barrier face")
        axes[1].legend(fontsize=8)
        axes[2].plot(t, np.asarray(s["substeps"]), label="fluid sub-steps per exchange")
        axes[2].plot(t, np.asarray(s["viscous_iterations"]) / 10.0, label="viscous CG iterations / 10")
        axes[2].plot(t, np.asarray(s["poisson_iterations"]) / 10.0, label="pressure PCG iterations / 10")
        axes[2].legend(fontsize=8)
        axes[2].set_xlabel("t [s]")
        fig.tight_layout()
        savefig(fig, out, "fluid_series.png")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run", help="run file (RUN.h5 or RUN.h5.partial)")
    ap.add_argument("--out", default=None, help="output folder (default: RUN_plots next to the file)")
    ap.add_argument("--figures", default="all",
                    help="comma-separated subset of: maps,headline,profile,timeseries,front,roses,monitored,tracers,energy,fluid")
    a = ap.parse_args(argv)
    out = a.out or os.path.splitext(a.run.replace(".partial", ""))[0] + "_plots"
    os.makedirs(out, exist_ok=True)
    f, tmp = open_run(a.run)
    try:
        figures = {"maps": fig_maps, "headline": fig_headline, "profile": fig_profile, "timeseries": fig_timeseries, "front": fig_front,
                   "roses": fig_roses,
                   "monitored": fig_monitored, "tracers": fig_tracers, "energy": fig_energy, "fluid": fig_fluid}
        wanted = list(figures) if a.figures == "all" else [w.strip() for w in a.figures.split(",")]
        for fn in (figures[w] for w in wanted if w in figures):
            try:
                fn(f, out)
            except Exception as e:  # one broken figure must not cost the others
                note("%s skipped: %s" % (fn.__name__, e))
    finally:
        f.close()
        if tmp:
            os.unlink(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
