#!/usr/bin/env python3
"""Stiffness-and-step study of a case (e.g. DM): each run against the stiffest one, over the window
the shorter of the two covers, plus a chain of neighbouring stiffnesses.

Each RUN is a run directory (summary.json, NAME.h5 or NAME.h5.partial) of the same scene at a
different Young's modulus, with the step at the same fraction of its Rayleigh time. Compared,
at the analysis frames (interpolated onto the reference's times):
  - the front position x_front(t) (its advance from the start): largest difference relative to the
    reference's advance over the window;
  - the kinetic energies E_kt(t), E_kr(t): largest difference relative to the reference's
    largest value in the window;
  - the rotational share of the kinetic energy E_kr / (E_kt + E_kr), mean over the window;
  - the gauge flow h, v, N_Fr where the window covers the front's passage, and L_d, alpha where
    the dead zone exists in both;
  - the largest overlap (thermo) over the window, and the wall time per simulated second.

usage: stiffness_study.py --out DIR LABEL=RUN [LABEL=RUN ...]   (stiffest first)
       stiffness_study.py --out DIR --study inputs/studies/dm_stiffness.toml   (hdz batch's runs)
Writes DIR/stiffness_study.md (tables) and DIR/stiffness_study.png.
"""
import argparse
import json
import math
import os
import sys

import h5py
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hdz_plot import open_run  # noqa: E402  (reads a file a run still writes, too)


def load(run):
    with open(os.path.join(run, "summary.json")) as f:
        summ = json.load(f)
    name = os.path.basename(summ.get("scene", "run")).replace(".toml", "")
    h5 = None
    for cand in sorted(os.listdir(run)):
        if cand.endswith(".h5") or cand.endswith(".h5.partial"):
            if cand.startswith("checkpoint"):
                continue
            h5 = os.path.join(run, cand)
            if cand.endswith(".h5"):
                break
    if h5 is None:
        sys.exit(f"{run}: no output file")
    d = {"summary": summ, "file": h5, "name": name}
    f, tmp = open_run(h5)
    with f:
        ts = f["timeseries"]
        for k in ("time", "x_front", "E_kt", "E_kr", "h", "v", "N_Fr", "L_d", "alpha", "Tr_share"):
            d[k] = ts[k][()] if k in ts else None
        n = min(len(d[k]) for k in d if isinstance(d.get(k), np.ndarray))
        for k in list(d):
            if isinstance(d[k], np.ndarray):
                d[k] = d[k][:n]
        th = f["thermo"] if "thermo" in f else None
        if th is not None and "max_overlap_ratio" in th:
            d["thermo_time"] = th["time"][()] if "time" in th else None
            d["max_overlap"] = th["max_overlap_ratio"][()]
        else:
            d["thermo_time"] = d["max_overlap"] = None
    if tmp:
        os.unlink(tmp)
    return d


def wall_per_sim_s(d):
    s = d["summary"]
    return s["wall_s"] / s["simulated_s"] if s.get("simulated_s") else float("nan")


def compare(ref, run):
    t_end = min(ref["time"][-1], run["time"][-1])
    m = ref["time"] <= t_end
    t = ref["time"][m]
    out = {"t_end": t_end}

    def on_ref(key):
        return np.interp(t, run["time"], run[key]), ref[key][m]

    xa, xr = on_ref("x_front")
    adv = np.nanmax(xr - xr[0])
    out["front"] = np.nanmax(np.abs(xa - xr)) / adv if adv > 0 else float("nan")
    out["front_ref_advance"] = adv
    for key in ("E_kt", "E_kr"):
        a, r = on_ref(key)
        out[key] = np.nanmax(np.abs(a - r)) / np.nanmax(np.abs(r))
    ka, kr_ = on_ref("E_kr")
    ta, tr = on_ref("E_kt")
    with np.errstate(invalid="ignore", divide="ignore"):
        sa = np.nanmean(ka / (ka + ta))
        sr = np.nanmean(kr_ / (kr_ + tr))
    out["rot_share"] = (sa, sr)
    for key in ("h", "v", "N_Fr", "L_d", "alpha"):
        if ref[key] is None or run[key] is None:
            continue
        a, r = on_ref(key)
        ok = np.isfinite(a) & np.isfinite(r) & (r != 0)
        if key in ("h", "v", "N_Fr"):
            ok &= r > 0
        out[key] = (np.mean(np.abs(a[ok] - r[ok])) / np.mean(np.abs(r[ok]))) if ok.sum() > 3 else None
    out["overlap"] = max_overlap(run, t_end)
    out["overlap_ref"] = max_overlap(ref, t_end)
    return out


def max_overlap(d, t_end):
    if d["max_overlap"] is None:
        return float("nan")
    if d["thermo_time"] is None:
        return float(np.nanmax(d["max_overlap"]))
    m = d["thermo_time"] <= t_end + 1e-12
    return float(np.nanmax(d["max_overlap"][m])) if m.any() else float("nan")


def fmt(x, spec=".2e"):
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "–"
    return format(x, spec)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("runs", nargs="*", help="LABEL=RUN_DIR, stiffest first")
    ap.add_argument("--study", help="a study file: its runs (hdz batch's folders), in its order")
    a = ap.parse_args()
    labels, runs = [], []
    if a.study:
        from hdzbatch.study import run_folders
        for name, path, _ in run_folders(a.study):
            labels.append(name)
            runs.append(load(path))
    for item in a.runs:
        lab, path = item.split("=", 1)
        labels.append(lab)
        runs.append(load(path))
    if len(runs) < 2:
        sys.exit("stiffness_study: give two runs or more (LABEL=RUN, or --study with two runs done)")
    os.makedirs(a.out, exist_ok=True)
    lines = ["| configuration | simulated [s] | wall s per simulated s | speed-up | largest overlap [r] |",
             "|---|---|---|---|---|"]
    w0 = wall_per_sim_s(runs[0])
    for lab, d in zip(labels, runs):
        w = wall_per_sim_s(d)
        lines.append(f"| {lab} | {d['time'][-1]:.4f} | {w:.4g} | {w0 / w:.3g} | {fmt(max_overlap(d, 1e300))} |")
    lines.append("")

    def table(pairs, title):
        lines.append(title)
        lines.append("")
        lines.append("| run | against | window [s] | x_front | E_kt | E_kr | rot. share (run / ref) | h | v | N_Fr "
                     "| L_d | α | largest overlap run / ref [r] |")
        lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
        for i, j in pairs:
            c = compare(runs[j], runs[i])
            lines.append(
                f"| {labels[i]} | {labels[j]} | {c['t_end']:.4f} | {fmt(c['front'])} | {fmt(c['E_kt'])} | "
                f"{fmt(c['E_kr'])} | {c['rot_share'][0]:.4f} / {c['rot_share'][1]:.4f} | {fmt(c.get('h'))} | "
                f"{fmt(c.get('v'))} | {fmt(c.get('N_Fr'))} | {fmt(c.get('L_d'))} | {fmt(c.get('alpha'))} | "
                f"{fmt(c['overlap'])} / {fmt(c['overlap_ref'])} |")
        lines.append("")

    table([(i, 0) for i in range(1, len(runs))], "Against the reference (the stiffest run):")
    table([(i, i - 1) for i in range(2, len(runs))], "Against the next stiffer run (longer windows):")
    text = "\n".join(lines)
    # The tables go between the markers; the discussion written around them is kept.
    path = os.path.join(a.out, "stiffness_study.md")
    begin, end = "<!-- tables: written by scripts/stiffness_study.py -->", "<!-- end of tables -->"
    block = begin + "\n\n" + text + "\n" + end
    old_text = open(path).read() if os.path.exists(path) else ""
    if begin in old_text and end in old_text:
        new_text = old_text[:old_text.index(begin)] + block + old_text[old_text.index(end) + len(end):]
    else:
        new_text = block + "\n"
    with open(path + ".tmp", "w") as f:
        f.write(new_text)
    os.replace(path + ".tmp", path)
    print(text)
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return
    fig, ax = plt.subplots(1, 4, figsize=(16, 3.8))
    for lab, d in zip(labels, runs):
        ax[0].plot(d["time"], d["x_front"], label=lab)
        ax[1].plot(d["time"], d["E_kt"], label=lab)
        with np.errstate(invalid="ignore", divide="ignore"):
            ax[2].plot(d["time"], d["E_kr"] / (d["E_kr"] + d["E_kt"]), label=lab)
        if d["L_d"] is not None:
            ax[3].plot(d["time"], d["L_d"], label=lab)
    ax[0].set_ylabel("front x [m]")
    ax[1].set_ylabel("E_kt [J]")
    ax[2].set_ylabel("E_kr / (E_kt + E_kr)")
    ax[3].set_ylabel("L_d [m]")
    for x in ax:
        x.set_xlabel("t [s]")
        x.set_xscale("log")
        x.grid(alpha=0.3)
    ax[1].set_yscale("log")
    ax[0].legend(fontsize=8)
    fig.suptitle("stiffness study: each stiffness with the step at the same fraction of its Rayleigh time")
    fig.tight_layout()
    fig.savefig(os.path.join(a.out, "stiffness_study.png"), dpi=90)


if __name__ == "__main__":
    main()
