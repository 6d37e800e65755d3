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
0.05 s before it, N_Fr = v / sqrt(g h cos(theta))) and prints the table. Snapshots are coarser
in time than the in-situ analysis (every 10 DEM steps), so the chosen x_B is then checked by the
in-situ analysis of a run with the barrier in place.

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
    a = ap.parse_args()
    lo, hi, st = (float(s) for s in a.xb.split(":"))
    cands = np.arange(lo, hi + 0.5 * st, st)
    snaps = list(snapshots(a.run))
    g, cos_t = 9.81, math.cos(math.radians(a.slope))
    nbins = int(math.ceil(4 * a.HB / a.window - 1e-9))
    print(f"# {len(snaps)} snapshots, t = {snaps[0][0]:.3f} .. {snaps[-1][0]:.3f} s")
    print("# x_B[m]  x_gauge[m]  t_impact[s]  h_pre[m]  v_pre[m/s]  N_Fr_pre  H_B/h  frames  in_range")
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
        ok = 3.0 <= fr <= 4.0 and 2.0 <= a.HB / hp <= 3.0
        print(f"{xb:7.2f}  {xg:7.2f}  {t_imp:10.3f}  {hp:8.4f}  {vp:9.3f}  {fr:8.2f}  {a.HB / hp:5.2f}  "
              f"{len(recent):6d}  {'yes' if ok else 'no'}")


if __name__ == "__main__":
    main()
