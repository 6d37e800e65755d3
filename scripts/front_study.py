#!/usr/bin/env python3
"""How noisy each definition of the surge's front is: the numbers behind the body front of
docs/analysis.md ("Incoming flow").

usage: front_study.py RUN.h5 [--t-impact T] [--window 0.2]

From the grain snapshots (/particles/<step>, analysis.field_times), per snapshot: the leading grain
max(x + r); the body front (the analysis' definition: the point downstream of which the bins of
one window along the channel hold c window^2 of solid area per unit width) for c = 2, 4 (the
default), 8, 16; the first bin from downstream whose solid depth V / (dx W) reaches c windows
(c = 0.5, 1, 2; linear between bin centres: the level-crossing definition, not used); the 99th and
99.9th percentiles of x among moving grains (|v| > 0.1 m/s).
From the in-situ series (/timeseries, every analysis frame), where the run has them: the leading
grain x_front and the body front x_front_body. For each definition over the last `window` seconds
up to the impact: the least-squares slope, the RMS of the position about that line and about a
quadratic (the jitter), and the slopes over consecutive sub-windows (0.05 s for the snapshots,
0.05 s and 0.01 s for the series: mean and standard deviation, the noise of a velocity taken over
that time).
"""
import argparse
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from calibrate_xb import body_front, level_front  # noqa: E402
from hdz_plot import open_run  # noqa: E402


def fit_stats(t, x, t0, t1, subs):
    m = (t >= t0 - 1e-9) & (t <= t1 + 1e-9) & np.isfinite(x)
    if m.sum() < 4:
        return None
    tt, xx = t[m], x[m]
    p1 = np.polyfit(tt, xx, 1)
    p2 = np.polyfit(tt, xx, 2)
    out = {"slope": p1[0], "rms_lin": math.sqrt(np.mean((xx - np.polyval(p1, tt)) ** 2)),
           "rms_quad": math.sqrt(np.mean((xx - np.polyval(p2, tt)) ** 2))}
    for w in subs:
        sl = []
        k = 0
        while t0 + (k + 1) * w <= t1 + 1e-9:
            mm = (tt >= t0 + k * w - 1e-9) & (tt <= t0 + (k + 1) * w + 1e-9)
            if mm.sum() >= 2:
                sl.append(np.polyfit(tt[mm], xx[mm], 1)[0])
            k += 1
        out["sub%g" % w] = sl
    return out


def report(name, st, subs):
    if st is None:
        print("%-22s (too few points)" % name)
        return
    line = "%-22s %7.3f %9.2f %9.2f" % (name, st["slope"], 1e3 * st["rms_lin"], 1e3 * st["rms_quad"])
    for w in subs:
        s = np.array(st["sub%g" % w])
        line += "   %gs: %s mean %.2f sd %.2f" % (w, " ".join("%.2f" % v for v in s) if len(s) <= 4 else "(%d)" % len(s),
                                                  s.mean() if len(s) else np.nan, s.std(ddof=1) if len(s) > 1 else np.nan)
    print(line)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run")
    ap.add_argument("--t-impact", type=float, default=None, help="default: the run's /analysis t_impact")
    ap.add_argument("--window", type=float, default=0.2)
    ap.add_argument("--width", type=float, default=0.1)
    a = ap.parse_args()
    f, tmp = open_run(a.run)
    try:
        an = f["analysis"].attrs
        dx = float(an["window"])
        x_max = float(an["x_B"]) + float(an["W_B"]) + float(an["H_B"])
        ts = f["timeseries"]
        t_ser = np.asarray(ts["time"])
        lead_ser = np.asarray(ts["x_front"])[:len(t_ser)]
        t_imp = a.t_impact
        if t_imp is None:
            t_imp = float(an["t_impact"]) if "t_impact" in an else float(t_ser[np.argmax(lead_ser >= float(an["x_B"]))])
        t0 = t_imp - a.window
        print("# impact at t = %.4f s; fits over [%.4f, %.4f] s; window dx = %.4f m" % (t_imp, t0, t_imp, dx))
        print("# definition          slope[m/s] rms_lin[mm] rms_quad[mm]  sub-window slopes [m/s]")
        if "particles" in f:
            names = (["lead"] + ["body %g dx^2" % c for c in (2, 4, 8, 16)] + ["level %g dx" % c for c in (0.5, 1, 2)]
                     + ["q99 moving", "q99.9 moving"])
            defs = {k: [] for k in names}
            tsn = []
            for s in sorted(f["particles"].keys(), key=int):
                g = f["particles"][s]
                t = float(g.attrs["time"])
                if t < t0 - 1e-9 or t > t_imp + 1e-9:
                    continue
                x, v, r = g["x"][()], g["v"][()], g["radius"][()]
                tsn.append(t)
                defs["lead"].append(np.max(x[:, 0] + r))
                for c in (2, 4, 8, 16):
                    defs["body %g dx^2" % c].append(body_front(x, r, dx, a.width, x_max, c * dx * dx))
                for c in (0.5, 1, 2):
                    defs["level %g dx" % c].append(level_front(x, r, dx, a.width, x_max, c * dx))
                mov = np.linalg.norm(v, axis=1) > 0.1
                defs["q99 moving"].append(np.percentile(x[mov, 0], 99) if mov.any() else np.nan)
                defs["q99.9 moving"].append(np.percentile(x[mov, 0], 99.9) if mov.any() else np.nan)
            tsn = np.array(tsn)
            print("# snapshots: %d in the window" % len(tsn))
            for k, xs in defs.items():
                report("snap " + k, fit_stats(tsn, np.array(xs), t0, t_imp, [0.05]), [0.05])
        print("# series: %d frames in the window" % int(((t_ser >= t0) & (t_ser <= t_imp)).sum()))
        report("series lead", fit_stats(t_ser, lead_ser, t0, t_imp, [0.05, 0.01]), [0.05, 0.01])
        if "x_front_body" in ts:
            xb = np.asarray(ts["x_front_body"])[:len(t_ser)]
            report("series body", fit_stats(t_ser, xb, t0, t_imp, [0.05, 0.01]), [0.05, 0.01])
            for name in ("v_front", "v_front_lead", "v", "N_Fr_front", "N_Fr", "h"):
                if name in ts:
                    y = np.asarray(ts[name])[:len(t_ser)]
                    m = (t_ser >= t0) & (t_ser <= t_imp) & np.isfinite(y)
                    if m.any():
                        print("# series %-12s over the window: min %.3f max %.3f mean %.3f sd %.3f; at impact %.3f"
                              % (name, y[m].min(), y[m].max(), y[m].mean(), y[m].std(), y[m][-1]))
    finally:
        f.close()
        if tmp:
            os.unlink(tmp)
    return 0


if __name__ == "__main__":
    sys.exit(main())
