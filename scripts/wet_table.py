#!/usr/bin/env python3
"""The "what happened" figures of a wet run, as Markdown, for docs/results/<case>/README.md.

usage: wet_table.py RUN.h5 [--times 0.3,0.5,1,2,4,10] [--toe 0.02]

Prints, from the run's output alone (RUN.h5, or RUN.h5.partial of a run still going):
  * a table over the given times: the slurry front (alpha = 1/2 on the bed row, /fluid/series),
    the granular front and E_kt of the grains (/timeseries) and, at the particle snapshots (the field times), the grains
    beyond the gate, how many of them lie beyond the slurry's toe (front + TOE), and beyond 1 m;
  * the grains' energy budget at the last frame (potential energy released, the fluid's work on
    the grains, the contacts' dissipation, the largest relative closure);
  * the exchange's series: the mass held to the fluid, the grains under the virtual-mass limit,
    the CG and MG-PCG iterations, the sub-steps, the clipped cells.
Times that the run has not reached are left out.
"""
import argparse
import os
import re
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hdz_plot import get, open_run  # noqa: E402


def at(t_series, values, t):
    """The value of the frame nearest to t (None when t is more than 1 ms past the series' end:
    the last exchange and analysis frame fall just short of the end time)."""
    if t_series is None or len(t_series) == 0 or t > t_series[-1] + 1e-3:
        return None
    return values[int(np.argmin(np.abs(t_series - t)))]


def scene_value(resolved, section, key):
    """A number of the resolved scene's TOML text (the run's /scene/resolved)."""
    sec = re.search(r"^\[" + section + r"\]\n(.*?)(?=^\[|\Z)", resolved, re.S | re.M)
    if not sec:
        return None
    m = re.search(r"^" + key + r"\s*=\s*([-+0-9.eE]+)", sec.group(1), re.M)
    return float(m.group(1)) if m else None


def fmt(x, spec):
    return "—" if x is None else format(x, spec)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("run")
    ap.add_argument("--times", default="0.3,0.5,1,2,3,4,6,8,10")
    ap.add_argument("--toe", type=float, default=0.02, help="m past the slurry front still 'in the toe'")
    a = ap.parse_args()
    f, tmp = open_run(a.run)
    try:
        resolved = f["scene/resolved"][()].decode()
        dt = scene_value(resolved, "dem", "timestep")
        gate = scene_value(resolved, "geometry", "sample_length")
        ts = get(f, "timeseries/time")
        fs_t = get(f, "fluid/series/time")
        front = get(f, "fluid/series/front")
        ekt = get(f, "timeseries/E_kt")
        gfront = get(f, "timeseries/x_front")
        snaps = {}
        if "particles" in f:
            for k in f["particles"]:
                snaps[int(k) * dt] = f["particles/" + k]
        times = [float(t) for t in a.times.split(",")]

        print("| t [s] | slurry front [m] | granular front [m] | grains beyond the gate | of them beyond the toe "
              "| beyond 1 m | E_kt [J] |")
        print("|---|---|---|---|---|---|---|")
        for t in times:
            fr = at(fs_t, front, t)
            if fr is None and at(ts, ekt, t) is None:
                continue
            snap = next((g for ts_, g in snaps.items() if abs(ts_ - t) < 2 * dt * 20), None)
            n_gate = n_toe = n_1m = None
            if snap is not None and fr is not None:
                x = np.asarray(snap["x"])[:, 0]
                n_gate = int(np.sum(x > gate))
                n_toe = int(np.sum(x > fr + a.toe))
                n_1m = int(np.sum(x > 1.0))
            print("| %g | %s | %s | %s | %s | %s | %s |" % (
                t, fmt(fr, ".3f"), fmt(at(ts, gfront, t), ".3f"), fmt(n_gate, "d"), fmt(n_toe, "d"),
                fmt(n_1m, "d"), fmt(at(ts, ekt, t), ".3g")))
        if ekt is not None and len(ekt):
            i = int(np.argmax(ekt))
            print("\nE_kt peaks at %.3g J at t = %.3f s." % (ekt[i], ts[i]))

        ep = get(f, "timeseries/E_p")
        wf = get(f, "timeseries/W_fluid")
        ed = get(f, "timeseries/E_dissipated")
        cl = get(f, "timeseries/energy_closure_rel")
        if ep is not None and len(ep):
            print("\nEnergy at t = %.4g s: E_p %.4g -> %.4g J (released %.4g J); fluid's work on the "
                  "grains %.4g J; dissipated by the contacts %.4g J; largest |closure| %.3g" % (
                      ts[-1], ep[0], ep[-1], ep[0] - ep[-1],
                      wf[-1] if wf is not None else float("nan"),
                      ed[-1] if ed is not None else float("nan"),
                      np.nanmax(np.abs(cl)) if cl is not None else float("nan")))

        def series(name):
            return get(f, "fluid/series/" + name)
        held, vm = series("held_mass"), series("vm_limited")
        vi, pi = series("viscous_iterations"), series("poisson_iterations")
        sub, clip = series("substeps"), series("clipped_cells")
        if held is not None and len(held):
            n = len(held)
            print("\nExchange (%d exchanges): held mass mean %.4g kg; virtual-mass limit on %.0f grains "
                  "on average (%.0f at the first exchange, %.0f at the last); viscous CG %.1f "
                  "iterations per step (%.0f–%.0f), projection %.1f; sub-steps at most %.0f; "
                  "clipped cells at most %.0f" % (
                      n, held.mean(), vm.mean(), vm[0], vm[-1], vi.mean(), vi.min(), vi.max(),
                      pi.mean(), sub.max(), clip.max()))
    finally:
        f.close()
        if tmp:
            os.unlink(tmp)


if __name__ == "__main__":
    main()
