#!/usr/bin/env python3
"""Calibration of the barrier position x_B (SPEC §1) from one run without a barrier.

Before the front reaches the barrier, the flow upstream of it does not know the barrier is
there, so one run with the barrier switched off (geometry.barrier = false) and grain snapshots
every few hundredths of a second (analysis.field_times) gives the pre-impact incoming flow for
every candidate x_B at once. For each candidate this script applies the in-situ analysis'
definitions (src/analysis: gauge strip at x_B - 4 H_B, one window long, bins one window high,
the flowing body = the bins from the bed up with solid fraction >= 0.1, h = top of its highest
grain, v = its mass-weighted mean down-slope velocity; the impact = the first snapshot whose
front max(x + r) reaches x_B; the pre-impact values = the mean h and v over the snapshots of the
0.05 s before it, N_Fr = v / sqrt(g h cos(theta))), and the front velocity as the analysis
measures it (SPEC section 5; docs/analysis.md "Incoming flow": the body front, the point
downstream of which the channel holds 4 window^2 of solid area per unit width, from bins of one
window along the channel; v_front the least-squares slope of the body front over the
snapshots of the 0.2 s up to the impact; N_Fr_front = v_front / sqrt(g h_pre cos(theta))), and
prints the table; `in_range` is judged on N_Fr_front and H_B/h (SPEC section 1). Snapshots are
coarser in time than the in-situ analysis (every 10 DEM steps), so the chosen x_B is then checked
by the in-situ analysis of a run with the barrier in place. A run with the barrier in place serves
for the candidates up to its own x_B: upstream of the barrier the flow does not feel it before
its front arrives.

usage: calibrate_xb.py RUN.h5 [--xb 1.0:4.0:0.1] [--window 0.008] [--HB 0.12] [--slope 18]
"""
import argparse
import math
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hdz_plot import open_run  # noqa: E402  (reads a file a run still writes, too)


def snapshots(path):
    f, tmp = open_run(path)
    try:
        if "particles" not in f:
            sys.exit(f"{path}: no /particles snapshots (set analysis.field_times)")
        steps = sorted(f["particles"].keys(), key=int)
        for s in steps:
            g = f["particles"][s]
            yield float(g.attrs["time"]), g["x"][()], g["v"][()], g["radius"][()]
    finally:
        f.close()
        if tmp:
            os.unlink(tmp)


def gauge(x, v, r, xg, length, dz, nbins, width, rho, phi_min=0.1):
    sel = (np.abs(x[:, 0] - xg) <= 0.5 * length) & (x[:, 2] >= 0)
    b = (x[sel, 2] / dz).astype(int)
    ok = b < nbins
    b = b[ok]
    rs = r[sel][ok]
    vol = 4.0 / 3.0 * math.pi * rs**3
    m = rho * vol
    vx = v[sel, 0][ok]
    top = x[sel, 2][ok] + rs
    h, msum, mv = 0.0, 0.0, 0.0
    for k in range(nbins):
        inb = b == k
        phi = vol[inb].sum() / (length * dz * width)
        if not phi >= phi_min:
            break
        h = max(h, top[inb].max())
        msum += m[inb].sum()
        mv += (m[inb] * vx[inb]).sum()
    return h, (mv / msum if msum > 0 else float("nan"))


def solid_depth(x, r, dx, width, x_max):
    """Solid depth V / (dx W) per bin of dx along the channel from x = 0 (the analysis' front bins)."""
    nb = int(math.ceil(x_max / dx - 1e-9))
    b = np.floor(x[:, 0] / dx).astype(int)
    ok = (x[:, 0] >= 0) & (b < nb)
    vol = 4.0 / 3.0 * math.pi * r**3
    return np.bincount(b[ok], weights=vol[ok], minlength=nb) / (dx * width)


def body_front(x, r, dx, width, x_max, area):
    """The analysis' body front (src/analysis/statistics.cpp body_front) of one snapshot: the point
    downstream of which the bins hold the solid area `area` per unit width."""
    A = solid_depth(x, r, dx, width, x_max)
    ahead = 0.0
    for k in range(len(A) - 1, -1, -1):
        a = A[k] * dx
        if a > 0 and ahead + a >= area:
            return (k + 1) * dx - (area - ahead) / A[k]
        ahead += a
    return float("nan")


def level_front(x, r, dx, width, x_max, level):
    """The first bin from downstream whose solid depth reaches `level`, linear between bin centres
    (the definition the analysis does not use: compared in scripts/front_study.py)."""
    A = solid_depth(x, r, dx, width, x_max)
    idx = np.nonzero(A >= level)[0]
    if len(idx) == 0:
        return float("nan")
    k = idx[-1]
    if k == len(A) - 1:
        return len(A) * dx
    return (k + 0.5) * dx + dx * (A[k] - level) / (A[k] - A[k + 1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--xb", default="1.0:4.0:0.1", help="candidates start:stop:step [m]")
    ap.add_argument("--window", type=float, default=0.008, help="analysis window = 2 r_max [m]")
    ap.add_argument("--HB", type=float, default=0.12)
    ap.add_argument("--slope", type=float, default=18.0)
    ap.add_argument("--width", type=float, default=0.1)
    ap.add_argument("--rho", type=float, default=2650.0)
    ap.add_argument("--pre", type=float, default=0.05, help="pre-impact averaging window [s]")
    ap.add_argument("--front-pre", type=float, default=0.2, help="pre-impact front-velocity fit window [s]")
    ap.add_argument("--front-area", type=float, default=None,
                    help="solid area per unit width ahead of the body front [m^2] (default: 4 window^2)")
    a = ap.parse_args()
    thr = a.front_area if a.front_area else 4.0 * a.window**2
    lo, hi, st = (float(s) for s in a.xb.split(":"))
    cands = np.arange(lo, hi + 0.5 * st, st)
    snaps = list(snapshots(a.run))
    g, cos_t = 9.81, math.cos(math.radians(a.slope))
    nbins = int(math.ceil(4 * a.HB / a.window - 1e-9))
    print(f"# {len(snaps)} snapshots, t = {snaps[0][0]:.3f} .. {snaps[-1][0]:.3f} s")
    # The body front of each snapshot (the channel from x = 0 to past the last candidate).
    x_max = cands[-1] + 0.2
    fronts = [(t, body_front(x, r, a.window, a.width, x_max, thr)) for t, x, v, r in snaps]
    print("# x_B[m]  x_gauge[m]  t_impact[s]  h_pre[m]  v_pre[m/s]  N_Fr_pre  H_B/h  frames  "
          "v_front[m/s]  N_Fr_front  fit_frames  in_range")
    for xb in cands:
        xg = xb - 4 * a.HB
        recent, t_imp = [], None
        for t, x, v, r in snaps:
            h, vv = gauge(x, v, r, xg, a.window, a.window, nbins, a.width, a.rho)
            if h > 0 and math.isfinite(vv):
                recent.append((t, h, vv))
            recent = [s for s in recent if s[0] >= t - a.pre]
            if (x[:, 0] + r).max() >= xb:
                t_imp = t
                break
        if t_imp is None or not recent:
            print(f"{xb:7.2f}  {xg:7.2f}  {'-':>10}  (front did not reach x_B, or no flow at the gauge)")
            continue
        hp = sum(s[1] for s in recent) / len(recent)
        vp = sum(s[2] for s in recent) / len(recent)
        fr = vp / math.sqrt(g * hp * cos_t)
        fit = [(t, xf) for t, xf in fronts if t_imp - a.front_pre - 1e-9 <= t <= t_imp + 1e-9 and math.isfinite(xf)]
        # A fit needs its whole window inside the snapshots.
        if len(fit) >= 3 and snaps[0][0] <= t_imp - a.front_pre + 1e-9:
            vf = float(np.polyfit([p[0] for p in fit], [p[1] for p in fit], 1)[0])
            frf = vf / math.sqrt(g * hp * cos_t)
        else:
            vf = frf = float("nan")
        ok = 3.0 <= frf <= 4.0 and 2.0 <= a.HB / hp <= 3.0
        print(f"{xb:7.2f}  {xg:7.2f}  {t_imp:10.3f}  {hp:8.4f}  {vp:9.3f}  {fr:8.2f}  {a.HB / hp:5.2f}  "
              f"{len(recent):6d}  {vf:11.3f}  {frf:10.2f}  {len(fit):10d}  {'yes' if ok else 'no'}")


if __name__ == "__main__":
    main()
