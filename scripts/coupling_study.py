#!/usr/bin/env python3
"""Speed against error of the coupling's parameters, from runs of one wet scene.

    coupling_study.py --table OUT.md --figure OUT.png  GROUP:LABEL:RUN_DIR[:ref] ...
    coupling_study.py --table OUT.md --figure OUT.png --study STUDY.toml   (hdz batch's runs: one
        group, the study's; its report.reference the ref)

Each argument names a run directory (holding NAME.h5 and summary.json), the study group it
belongs to (N_c, cell size, kernel width, regularization, noise) and its label; one run of each
group is marked `ref`, the configuration the others are measured against. Every run is compared
over the time window they all cover (the shortest run's end):
  - t_impact, v, h, N_Fr of the incoming flow (summary.json), relative to the reference;
  - e_E: the relative L2 distance of the grains' translational kinetic energy E_kt(t) from the
    reference's over the window, ||E - E_ref|| / ||E_ref||;
  - e_x: the same for the granular front x_front(t);
  - the slurry front and the slurry volume's relative change at the window's end (the fluid's
    series);
  - wall time of the window (the run's thermo log when the run went further) and its ratio to the
    reference's;
  - with --motion: the grains' E_kt at the window's end and how far the granular front moved
    (x_front at the end less at the start), for windows where the flow may not have started.
The `noise` group holds runs that differ from the base only in what should not matter (a solver's
iterates): their distance is the floor below which no difference means anything (the granular
front is chaotic).
"""
import argparse
import json
import os
import re
import sys

import h5py
import numpy as np


def load(run_dir):
    names = [n for n in os.listdir(run_dir) if n.endswith(".h5") and n != "checkpoint.h5"]
    if not names:
        raise SystemExit("no run file in " + run_dir)
    f = h5py.File(os.path.join(run_dir, names[0]), "r")
    ts = f["timeseries"]
    r = {"t": np.asarray(ts["time"]), "E": np.asarray(ts["E_kt"]), "x": np.asarray(ts["x_front"])}
    s = f["fluid/series"]
    r["ft"] = np.asarray(s["time"])
    r["front"] = np.asarray(s["front"])
    r["vol"] = np.asarray(s["slurry_volume"])
    r["substeps"] = np.asarray(s["substeps"])
    with open(os.path.join(run_dir, "summary.json")) as fh:
        r["summary"] = json.load(fh)
    # Wall time against simulated time from the thermo log (step, time, ..., wall/step cumulative).
    log = run_dir.rstrip("/") + ".log"
    if not os.path.exists(log):  # hdz batch keeps the log in the run's folder
        log = os.path.join(run_dir, "run.log")
    r["wall_at"] = []
    if os.path.exists(log):
        for line in open(log):
            m = re.match(r"\s+(\d+)\s+([0-9.]+)\s+\d+\s+\S+\s+\S+\s+\S+\s+(\S+)", line)
            if m:
                r["wall_at"].append((float(m.group(2)), int(m.group(1)) * float(m.group(3))))
    f.close()
    return r


def wall_until(r, t_end):
    s = r["summary"]
    if s.get("simulated_s", 0) <= t_end + 1e-9:
        return s["wall_s"]
    for t, w in r["wall_at"]:
        if t >= t_end - 1e-6:
            return w
    return float("nan")


def rel_l2(t, y, tr, yr, t_end):
    m = tr <= t_end + 1e-9
    yi = np.interp(tr[m], t, y)
    return float(np.linalg.norm(yi - yr[m]) / max(np.linalg.norm(yr[m]), 1e-300))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("runs", nargs="*", help="GROUP:LABEL:RUN_DIR[:ref]")
    ap.add_argument("--study", help="a study file: its runs (hdz batch's folders) as one group")
    ap.add_argument("--table", required=True)
    ap.add_argument("--figure", required=True)
    ap.add_argument("--motion", action="store_true", help="add E_kt and the front's travel at the window's end")
    a = ap.parse_args(argv)
    groups = {}
    if a.study:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from hdzbatch.study import run_folders
        name = os.path.splitext(os.path.basename(a.study))[0]
        for label, d, ref in run_folders(a.study):
            groups.setdefault(name, []).append((label, d, ref))
    for spec in a.runs:
        parts = spec.split(":")
        g, label, d = parts[0], parts[1], parts[2]
        groups.setdefault(g, []).append((label, d, len(parts) > 3 and parts[3] == "ref"))
    data = {d: load(d) for g in groups.values() for (_, d, _) in g}
    t_end = min(min(r["t"][-1], r["ft"][-1]) for r in data.values())
    rows = []
    for g, runs in groups.items():
        ref = [d for (_, d, isref) in runs if isref]
        if not ref:
            raise SystemExit("group %s has no ref" % g)
        R = data[ref[0]]
        rs = R["summary"]
        w_ref = wall_until(R, t_end)
        for label, d, isref in runs:
            r = data[d]
            s = r["summary"]

            def rel(key):
                a_, b_ = s.get(key), rs.get(key)
                if a_ is None or b_ is None or not b_:
                    return float("nan")
                return (a_ - b_) / abs(b_)

            w = wall_until(r, t_end)
            k = np.searchsorted(r["ft"], t_end - 1e-9)
            k = min(k, len(r["ft"]) - 1)
            rows.append(dict(group=g, label=label, ref=isref, t_imp=s.get("flow_t_impact"), d_t=rel("flow_t_impact"),
                             d_v=rel("flow_v_pre_impact"), d_h=rel("flow_h_pre_impact"),
                             N_Fr=s.get("flow_N_Fr_pre_impact"),
                             e_E=rel_l2(r["t"], r["E"], R["t"], R["E"], t_end),
                             e_x=rel_l2(r["t"], r["x"], R["t"], R["x"], t_end), front=float(r["front"][k]),
                             dvol=float((r["vol"][k] - r["vol"][0]) / r["vol"][0]),
                             sub=float(np.mean(r["substeps"][: k + 1])), wall=w, ratio=w / w_ref,
                             E_end=float(np.interp(t_end, r["t"], r["E"])),
                             dx=float(np.interp(t_end, r["t"], r["x"]) - r["x"][0])))
    with open(a.table, "w") as out:
        out.write("Window: 0 to %.3g s of flow. Relative differences against each group's reference (ref).\n\n" % t_end)
        extra = " E_kt(end) [J] | front moved [m] |" if a.motion else ""
        out.write("| group | run | t_impact [s] | Δt_impact | Δv | Δh | N_Fr | e_E | e_x | slurry front [m] | "
                  "ΔV_slurry/V | sub-steps | wall [s] | wall / ref |" + extra + "\n")
        out.write("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|" + ("---|---|" if a.motion else "") + "\n")
        f3 = lambda v: "—" if v is None or (isinstance(v, float) and not np.isfinite(v)) else "%.3g" % v
        pc = lambda v: "—" if not np.isfinite(v) else "%+.1f %%" % (100 * v)
        for q in rows:
            out.write("| %s | %s%s | %s | %s | %s | %s | %s | %.3f | %.3f | %s | %.2e | %.2f | %.0f | %.2f |" % (
                q["group"], q["label"], " (ref)" if q["ref"] else "", f3(q["t_imp"]), pc(q["d_t"]), pc(q["d_v"]),
                pc(q["d_h"]), f3(q["N_Fr"]), q["e_E"], q["e_x"], f3(q["front"]), q["dvol"], q["sub"], q["wall"],
                q["ratio"]))
            if a.motion:
                out.write(" %.3g | %.3f |" % (q["E_end"], q["dx"]))
            out.write("\n")
    print(a.table)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    ncol = min(3, len(groups))
    nrow = (len(groups) + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.0 * ncol, 3.2 * nrow), squeeze=False)
    for ax in axes.flat[len(groups):]:
        ax.axis("off")
    for ax, (g, runs) in zip(axes.flat, groups.items()):
        for q in (q for q in rows if q["group"] == g):
            ax.plot(q["ratio"], q["e_E"], "o", color="k" if q["ref"] else "C0")
            ax.annotate(q["label"], (q["ratio"], q["e_E"]), fontsize=8, xytext=(3, 3), textcoords="offset points")
        noise = [q["e_E"] for q in rows if q["group"] == "noise" and not q["ref"]]
        if noise and g != "noise":
            ax.axhline(max(noise), color="r", lw=0.8, ls="--", label="noise floor")
            ax.legend(fontsize=7)
        es = [q["e_E"] for q in rows if q["group"] == g and q["e_E"] > 0]
        if es and max(es) > 100 * min(es):  # a wide range: keep the small values readable
            ax.set_yscale("symlog", linthresh=min(es))
        ax.set_title(g, fontsize=9)
        ax.set_xlabel("wall time / reference")
        ax.set_ylabel(r"$e_E$ (relative L2 of $E_k^t(t)$)")
    fig.tight_layout()
    fig.savefig(a.figure, dpi=110)
    print(a.figure)
    # E_kt(t) of every run of each group, the curves the e_E column compares.
    fig, axes = plt.subplots(nrow, ncol, figsize=(4.0 * ncol, 3.0 * nrow), squeeze=False)
    for ax in axes.flat[len(groups):]:
        ax.axis("off")
    for ax, (g, runs) in zip(axes.flat, groups.items()):
        for label, d, isref in runs:
            r = data[d]
            m = r["t"] <= t_end + 1e-9
            ax.plot(r["t"][m], r["E"][m], "k-" if isref else "-", lw=1.6 if isref else 1.0,
                    label=label + (" (ref)" if isref else ""))
        tops = [data[d]["E"][data[d]["t"] <= t_end + 1e-9].max() for (_, d, _) in runs]
        if max(tops) > 100 * min(tops):
            ax.set_yscale("log")
        ax.set_title(g, fontsize=9)
        ax.set_xlabel("t [s]")
        ax.set_ylabel(r"$E_k^t$ [J]")
        ax.legend(fontsize=7)
    fig.tight_layout()
    root, ext = os.path.splitext(a.figure)
    fig.savefig(root + "_Ekt" + ext, dpi=110)
    print(root + "_Ekt" + ext)
    return 0


if __name__ == "__main__":
    sys.exit(main())
