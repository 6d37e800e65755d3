#!/usr/bin/env python3
"""Headline summary of a reference case from its runs, as docs/results/<case>/summary.json.

usage: case_summary.py --out FILE [--main LABEL] LABEL=RUN [LABEL=RUN ...]

Each RUN is a run directory (summary.json and NAME.h5, or NAME.h5.partial while it runs). For every
run the keys are:
  x_B [m]                     barrier position (/analysis attribute of the run)
  N_Fr_pre, h_pre [m], v_pre [m/s], HB_over_h_pre, t_impact [s]
                              the incoming flow at the gauge when the front passed (pre-impact):
                              v_pre the depth-averaged velocity at the gauge, N_Fr_pre from it
  v_front_pre [m/s], N_Fr_front_pre
                              the front velocity of the surge (slope of the body front over the
                              0.2 s up to the impact) and N_Fr from it with h_pre (SPEC section 5);
                              null for a run made before the analysis had them
  v_front_lead_pre [m/s]      the leading grain's slope over the same time, for comparison
  L_d_final [m]               dead-zone length at the last analysis frame
  L_d_max [m]                 its largest value over the run
  L_d_map_limit [m], L_d_reached_map_edge
                              the maps' upstream extent from x_B, and whether the zone reached it
                              (then L_d is a lower bound, and alpha is not taken from those frames)
  alpha_max [deg], t_alpha_max [s]
                              the largest impact angle over the frames where the dead zone is at
                              least h_pre (and two windows) long, before the arrest (alpha_max_any: all)
  t_arrest [s]                when the flow stops: from then on E_kt < 1e-3 of its peak
  alpha_final [deg]
  Tr_share                    rotational share T_r/(T_t + T_r) over the dead zone, last frame
  Tr_share_mean               its mean from impact to arrest
  energy_closure_rel_final    the energy budget's relative closure at the last frame
  coupling_scheme, configuration
                              the run's coupling scheme (none, converged, cfdem) and what the scene
                              is against SPEC's case (reference, or reduced and how); null for a
                              run made before the summary had them
  headline                    the run's block headline (docs/analysis.md "Headline"): L_d, alpha,
                              the block's span, its rank flags, the fit's R^2 and x_i, Tr_share;
                              null for a run made before it
  wall_s, simulated_s, grain_steps_per_s, threads, status
  config                      Young's modulus [Pa], step [s], grains, scene, its hash, build
The top level repeats the keys of the --main run (default: the first) and lists all under "runs".

--merge FILE starts from a published summary instead (its runs need not be on this machine): the
runs given are added to its "runs" (a label already there is replaced), and --keys K1,K2 --from
LABEL copies keys of the run LABEL to the top level and to the entry of the summary's main run,
recording under "key_sources" which run each top-level key comes from (the main run's for the rest).
"""
import argparse
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hdz_plot import open_run  # noqa: E402


def finite(x):
    return x is not None and isinstance(x, float) and math.isfinite(x)


def num(x):
    """JSON-safe number: None for NaN / inf."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def run_summary(run):
    with open(os.path.join(run, "summary.json")) as f:
        js = json.load(f)
    h5 = None
    for cand in sorted(os.listdir(run)):
        if cand.startswith("checkpoint"):
            continue
        if cand.endswith(".h5") or cand.endswith(".h5.partial"):
            h5 = os.path.join(run, cand)
            if cand.endswith(".h5"):
                break
    if h5 is None:
        sys.exit(f"case_summary: {run}: no output file")
    f, tmp = open_run(h5)
    try:
        ts = f["timeseries"]
        n = min(len(ts[k]) for k in ("time", "L_d", "alpha", "Tr_share", "E_kt"))
        t = ts["time"][:n]
        L = ts["L_d"][:n]
        a = ts["alpha"][:n]
        tr = ts["Tr_share"][:n]
        ts_ekt = ts["E_kt"][:n]
        clo = ts["energy_closure_rel"][:n] if "energy_closure_rel" in ts else None
        an = f["analysis"].attrs
        att = {k: float(an[k]) for k in an.keys() if np.ndim(an[k]) == 0 and np.issubdtype(np.asarray(an[k]).dtype, np.number)}
        # Upstream extent of the maps: a dead zone cannot be measured longer than that.
        L_lim = None
        if "fields" in f and len(f["fields"]):
            g0 = f["fields"][sorted(f["fields"].keys(), key=int)[0]]
            if "x" in g0:
                L_lim = float(att.get("x_B", np.nan) - np.min(g0["x"][()]))
        run_attrs = f["run"].attrs
        dt = float(run_attrs["timestep"]) if "timestep" in run_attrs else None
        build = {k: (v.decode() if isinstance(v, bytes) else (v.item() if hasattr(v, "item") else v))
                 for k, v in f["build"].attrs.items()}
    finally:
        f.close()
        if tmp:
            os.unlink(tmp)
    # alpha_max over the frames where the dead zone is at least as long as the incoming depth h
    # (alpha is fitted to the boundary within h of the bed; a zone of one or two windows gives it
    # from two or three points: up to 180 deg of noise); the largest over all frames is kept as
    # alpha_max_any.
    t_imp = att.get("t_impact")
    ekt = ts_ekt
    win = att.get("window", float("nan"))
    # Arrest: the first frame after impact from which E_kt stays below 1e-3 of its peak.
    t_arrest = None
    if n and finite(t_imp):
        low = ekt < 1e-3 * np.nanmax(ekt)
        idx = np.nonzero(~low)[0]
        last_high = idx[-1] if len(idx) else -1
        if last_high + 1 < n and t[last_high + 1] > t_imp:
            t_arrest = float(t[last_high + 1])
    # After the arrest every temperature is round-off, T/max T is noise and so is the zone: the
    # angle and the rotational share are taken while the flow moves (impact to arrest).
    moving = t <= (t_arrest if t_arrest is not None else np.inf)
    h_pre = att.get("h_pre_impact")
    l_min = max(2.0 * win if finite(win) else 0.0, h_pre if finite(h_pre) else 0.0)
    # While L_d stands at the map's upstream edge the zone's true length and angle are unknown.
    inside = (L < L_lim - att.get("stride", 0.0)) if L_lim is not None else np.ones(n, bool)
    formed = np.isfinite(a) & moving & inside & (L >= l_min)
    i_max = int(np.argmax(np.where(formed, a, -np.inf))) if formed.any() else None
    ok = np.isfinite(a)
    i_any = int(np.argmax(np.where(ok, a, -np.inf))) if ok.any() else None
    after = np.isfinite(tr) & (t >= (t_imp if finite(t_imp) else np.inf)) & moving
    out = {
        "x_B": num(att.get("x_B")),
        "N_Fr_pre": num(att.get("N_Fr_pre_impact")),
        "h_pre": num(att.get("h_pre_impact")),
        "v_pre": num(att.get("v_pre_impact")),
        "HB_over_h_pre": num(att.get("HB_over_h_pre_impact")),
        "v_front_pre": num(att.get("v_front_pre_impact")),
        "N_Fr_front_pre": num(att.get("N_Fr_front_pre_impact")),
        "v_front_lead_pre": num(att.get("v_front_lead_pre_impact")),
        "t_impact": num(t_imp),
        "L_d_final": num(L[-1]) if n else None,
        "L_d_max": num(np.nanmax(L)) if n else None,
        "L_d_map_limit": num(L_lim),
        "L_d_reached_map_edge": bool(n and L_lim is not None and np.nanmax(L) >= L_lim - att.get("stride", 0.0)),
        "t_L_d_map_edge": num(t[np.argmax(~inside)]) if n and (~inside).any() else None,
        "alpha_max": num(a[i_max]) if i_max is not None else None,
        "t_alpha_max": num(t[i_max]) if i_max is not None else None,
        "alpha_max_any": num(a[i_any]) if i_any is not None else None,
        "t_alpha_max_any": num(t[i_any]) if i_any is not None else None,
        "alpha_final": num(a[-1]) if n else None,
        "t_arrest": num(t_arrest),
        "Tr_share": num(tr[-1]) if n else None,
        "Tr_share_mean": num(np.mean(tr[after])) if after.any() else None,
        "energy_closure_rel_final": num(clo[-1]) if clo is not None and len(clo) else None,
        "time_last_frame": num(t[-1]) if n else None,
        "coupling_scheme": js.get("coupling_scheme"),
        "configuration": js.get("configuration"),
        "headline": ({k: num(js.get(k)) for k in ("hdz_L_d", "hdz_alpha_deg", "hdz_window_start", "hdz_time",
                                                  "hdz_window_frames", "hdz_window_zone_inside",
                                                  "hdz_window_transition_resolved", "fit_space_R2",
                                                  "fit_space_x_i", "hdz_Tr_share")}
                     if "hdz_window_frames" in js else None),
        "wall_s": num(js.get("wall_s")),
        "simulated_s": num(js.get("simulated_s")),
        "grain_steps_per_s": num(js.get("grain_steps_per_s")),
        "threads": js.get("threads"),
        "status": js.get("status"),
        "config": {
            "scene": repo_relative(js.get("scene")),
            "scene_hash": js.get("scene_hash"),
            "n_grains": js.get("n_grains"),
            "timestep_s": dt,
            "version": js.get("version"),
            "build": build,
        },
    }
    return out


def repo_relative(path):
    """A scene path inside this repository as a path from its root (a batch passes it absolute)."""
    if not path or not os.path.isabs(path):
        return path
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    rel = os.path.relpath(path, root)
    return path if rel.startswith("..") else rel


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--main", default=None, help="label of the run whose keys go to the top level")
    ap.add_argument("--set", action="append", default=[], metavar="LABEL:KEY=VALUE",
                    help="record a configuration value of a run (e.g. '70 MPa:youngs_modulus_Pa=7e7')")
    ap.add_argument("--merge", default=None, metavar="FILE", help="add to this published summary")
    ap.add_argument("--keys", default="", help="with --merge: keys to copy from the run --from")
    ap.add_argument("--from", dest="from_label", default=None, help="with --merge: label of that run")
    ap.add_argument("runs", nargs="+", metavar="LABEL=RUN")
    args = ap.parse_args()
    runs = {}
    for spec in args.runs:
        label, _, path = spec.partition("=")
        runs[label] = run_summary(path)
        runs[label]["run_dir"] = os.path.basename(os.path.normpath(path))
    for s in args.set:
        label, _, kv = s.partition(":")
        k, _, v = kv.partition("=")
        try:
            v = float(v)
        except ValueError:
            pass
        runs[label]["config"][k] = v
    if args.merge:
        with open(args.merge) as f:
            top = json.load(f)
        main_label = top.get("main_run")
        top.setdefault("runs", {}).update(runs)
        keys = [k for k in args.keys.split(",") if k]
        if keys:
            src = runs[args.from_label]
            sources = top.setdefault("key_sources", {"other keys": "%s (%s)" % (main_label, top.get("run_dir"))})
            for k in keys:
                top[k] = src.get(k)
                if main_label in top["runs"]:
                    top["runs"][main_label][k] = src.get(k)
                sources[k] = "%s (%s)" % (args.from_label, src.get("run_dir"))
        top["runs"] = top.pop("runs")  # keep the runs last
    else:
        main_label = args.main or next(iter(runs))
        top = dict(runs[main_label])
        top["main_run"] = main_label
        top["runs"] = runs
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    tmp = args.out + ".tmp"
    with open(tmp, "w") as f:
        json.dump(top, f, indent=2, sort_keys=False)
        f.write("\n")
    os.replace(tmp, args.out)  # never a half-written summary
    print(args.out)


if __name__ == "__main__":
    main()
