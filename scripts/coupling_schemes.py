#!/usr/bin/env python3
"""The coupling schemes compared on one wet scene: table and figure from the runs' outputs.

    coupling_schemes.py --table OUT.md --figure OUT.png [--window T] LABEL=RUN_DIR ...
    coupling_schemes.py --table OUT.md --figure OUT.png --study inputs/studies/wet_schemes.toml

Each RUN_DIR holds NAME.h5 (or NAME.h5.partial: a run that stopped, diverged or still runs) and
the run's log beside it (RUN_DIR.log). Columns, over [0, T] (T: --window, default the longest run):
  - status: completed / diverged (the run's log names the diverging grains) / stopped;
  - t_end: simulated time the run reached;
  - E_kt at 0.1, 0.3 s and at min(t_end, T): the grains' translational kinetic energy [J];
  - x_front at t_end: the granular front [m] (the analysis' leading-grain front);
  - v_front: the granular front's speed [m/s], the slope of x_front(t) between x = 0.4 m and 1.6 m
    (or over the last 0.2 s of the window when the front did not pass 1.6 m);
  - slurry front at t_end [m] (the fluid's alpha = 0.5 crossing on the bed row);
  - K: the median over exchanges of K_max = max_i beta_i T / m_i, its largest value, and the
    largest share of grains above K = 2 in one exchange;
  - wall s per simulated s (the thermo log's wall/step, one thread per run unless stated).
"""
import argparse
import os
import re

import h5py
import numpy as np


def load(label, run_dir, window):
    names = [n for n in os.listdir(run_dir) if (n.endswith(".h5") or n.endswith(".h5.partial"))
             and not n.startswith("checkpoint")]
    if not names:
        raise SystemExit("no run file in " + run_dir)
    names.sort(key=lambda n: n.endswith(".partial"))  # a finished file first
    with h5py.File(os.path.join(run_dir, names[0]), "r") as f:
        ts = f["timeseries"] if "timeseries" in f else {}  # a run that diverged before its first row
        z = np.zeros(0)
        r = {"label": label, "t": np.asarray(ts["time"]) if ts else z, "E": np.asarray(ts["E_kt"]) if ts else z,
             "x": np.asarray(ts["x_front"]) if ts else z}
        s = f["fluid/series"] if "fluid/series" in f else {}  # a dry control has none
        r["ft"] = np.asarray(s["time"]) if "time" in s else z
        r["front"] = np.asarray(s["front"]) if "front" in s else z
        r["K"] = np.asarray(s["K_max"]) if "K_max" in s else z
        r["K2"] = np.asarray(s["K_over2"]) if "K_over2" in s else z
    log = run_dir.rstrip("/") + ".log"
    if not os.path.exists(log):  # hdz batch keeps the log in the run's folder
        log = os.path.join(run_dir, "run.log")
    text = open(log).read() if os.path.exists(log) else ""
    r["status"] = ("diverged" if "diverged" in text else
                   "completed" if not names[0].endswith(".partial") else "stopped")
    walls = re.findall(r"^\s+(\d+)\s+([0-9.]+)\s+\d+\s+\S+\s+\S+\s+\S+\s+(\S+)", text, re.M)
    r["wall_per_s"] = np.nan
    if walls:
        st, t, w = walls[-1]
        if float(t) > 0:
            r["wall_per_s"] = int(st) * float(w) / float(t)
    keep = r["t"] <= window + 1e-12
    for k in ("t", "E", "x"):
        r[k] = r[k][keep]
    fk = r["ft"] <= window + 1e-12
    r["ft"], r["front"] = r["ft"][fk], r["front"][fk]
    if r["K"].size:
        r["K"], r["K2"] = r["K"][fk[: r["K"].size]], r["K2"][fk[: r["K2"].size]]
    return r


def at(t, y, when):
    if t.size == 0 or when > t[-1] + 1e-9:
        return np.nan
    return float(np.interp(when, t, y))


def front_speed(r):
    t, x = r["t"], r["x"]
    if t.size < 3:
        return np.nan
    sel = (x >= 0.4) & (x <= 1.6)
    if sel.sum() >= 3 and x[sel].max() - x[sel].min() > 0.2:
        return float(np.polyfit(t[sel], x[sel], 1)[0])
    sel = t >= t[-1] - 0.2
    return float(np.polyfit(t[sel], x[sel], 1)[0]) if sel.sum() >= 3 else np.nan


def fmt(v, spec=".3g"):
    return "—" if v is None or not np.isfinite(v) else format(v, spec)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table")
    ap.add_argument("--figure")
    ap.add_argument("--window", type=float)
    ap.add_argument("runs", nargs="*")
    ap.add_argument("--study", help="a study file: its runs (hdz batch's folders), labelled by name")
    a = ap.parse_args()
    pairs = [s.rsplit("=", 1) for s in a.runs]  # labels may hold "="
    if a.study:
        import sys
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from hdzbatch.study import run_folders
        pairs = [(name, d) for name, d, _ in run_folders(a.study)] + pairs
    window = a.window or 1e300
    runs = [load(l, d, window) for l, d in pairs]
    if a.window is None:
        window = max(r["t"][-1] for r in runs if r["t"].size)
    rows = ["| run | status | t_end [s] | E_kt(0.1 s) [J] | E_kt(0.3 s) [J] | E_kt(end) [J] | granular front [m] "
            "| v_front [m/s] | slurry front [m] | K_max median | K_max largest | share K > 2 (largest) "
            "| wall s / simulated s |",
            "|" + "---|" * 13]
    for r in runs:
        te = r["t"][-1] if r["t"].size else np.nan
        K = r["K"]
        rows.append("| " + " | ".join([
            r["label"], r["status"], fmt(te), fmt(at(r["t"], r["E"], 0.1)), fmt(at(r["t"], r["E"], 0.3)),
            fmt(r["E"][-1] if r["E"].size else np.nan), fmt(r["x"][-1] if r["x"].size else np.nan),
            fmt(front_speed(r)), fmt(r["front"][-1] if r["front"].size else np.nan),
            fmt(float(np.median(K)) if K.size else np.nan), fmt(float(K.max()) if K.size else np.nan),
            fmt(float(r["K2"].max()) if r["K2"].size else np.nan), fmt(r["wall_per_s"], ".0f")]) + " |")
    table = "\n".join(rows) + "\n"
    if a.table:
        open(a.table, "w").write(table)
    print(table)
    if a.figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
        for r in runs:
            style = "--" if r["status"] == "diverged" else "-"
            ax[0].plot(r["t"], r["x"], style, label=r["label"])
            ax[1].semilogy(r["t"], np.maximum(r["E"], 1e-6), style, label=r["label"])
        ax[0].set_xlabel("t [s]")
        ax[0].set_ylabel("granular front x [m]")
        ax[1].set_xlabel("t [s]")
        ax[1].set_ylabel("E_kt [J]")
        ax[0].legend(fontsize=7)
        ax[0].set_title("front position (dashed: diverged)")
        ax[1].set_title("grains' translational kinetic energy")
        fig.tight_layout()
        fig.savefig(a.figure, dpi=110)


if __name__ == "__main__":
    main()
