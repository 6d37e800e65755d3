"""The study's table and figure, from the runs' summary.json files alone (so it also works while
runs go on): study.csv and study.md, one row per run, and study.png, error against cost.

Columns: the varied parameters (and the seed), the state, wall s and simulated s (summary.json's,
the stepping's wall time, cumulative over resumes, without the sample's deposition), grain-steps/s,
the cost (wall s per simulated s, or core-seconds: wall s x threads), and for each figure asked for
its value and its error against the reference, (value - reference) / |reference|. The reference is
the run whose parameters the study's report.reference names, or the mean over its seeds.

With seeds (an ensemble), a second table gives per group of runs that differ only in the seed each
figure's mean with its 95 % interval, mean +- t(0.975, n-1) s / sqrt(n) (Student t), and n.
"""
import csv
import math
import os
import time

from .runs import read_json, state
from .study import short_value


def t975(dof):
    """The 0.975 quantile of Student's t with `dof` (>= 1) degrees of freedom: the closed forms of
    the two-sided probability for integer dof, inverted by bisection."""

    def inside(t):  # P(|T| < t)
        th = math.atan(t / math.sqrt(dof))
        c, s = math.cos(th), math.sin(th)
        if dof % 2 == 1:
            total, term = 0.0, c
            for k in range(1, (dof - 1) // 2 + 1):
                if k > 1:
                    term *= c * c * (2 * k - 2) / (2 * k - 1)
                total += term
            return (2 / math.pi) * (th + s * total) if dof > 1 else 2 * th / math.pi
        total, term = 1.0, 1.0
        for k in range(1, dof // 2):
            term *= c * c * (2 * k - 1) / (2 * k)
            total += term
        return s * total

    lo, hi = 0.0, 1000.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if inside(mid) < 0.95 else (lo, mid)
    return 0.5 * (lo + hi)


def mean_interval(xs):
    """(mean, half-width of the 95 % interval or None for one value, n)."""
    n = len(xs)
    if n == 0:
        return None, None, 0
    m = sum(xs) / n
    if n == 1:
        return m, None, 1
    sd = math.sqrt(sum((x - m) ** 2 for x in xs) / (n - 1))
    return m, t975(n - 1) * sd / math.sqrt(n), n


def number(v):
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) else None


def collect(study):
    rows = []
    for r in study.runs:
        d = study.run_dir(r)
        st, detail = state(study, r)
        summ = read_json(os.path.join(d, "summary.json")) or {}
        done = st == "completed"
        row = {"run": r.name, "index": r.index, "params": r.params, "seed": r.seed, "group": r.group, "state": st, "detail": detail,
               "summary": summ if done else {}}
        wall, sim = number(summ.get("wall_s")), number(summ.get("simulated_s"))
        threads = number(summ.get("threads"))
        row["wall_s"] = wall if done else None
        row["simulated_s"] = sim if done else None
        row["grain_steps_per_s"] = number(summ.get("grain_steps_per_s")) if done else None
        if done and wall is not None:
            if study.cost == "core_s":
                row["cost"] = wall * threads if threads else None
            else:
                row["cost"] = wall / sim if sim else None
        else:
            row["cost"] = None
        row["values"] = {f: number(summ.get(f)) if done else None for f in study.figures}
        rows.append(row)
    return rows


def reference_values(study, rows):
    """Per figure: the reference's value (mean over its seeds) or None, and a sentence saying what
    it is."""
    if not study.reference:
        return {f: None for f in study.figures}, "no reference run (report.reference): no error column"
    names = {r.name for r in study.reference_runs()}
    ref_rows = [row for row in rows if row["run"] in names]
    done = [row for row in ref_rows if row["state"] == "completed"]
    what = ", ".join(f"{k} = {short_value(v)}" for k, v in study.reference)
    vals = {}
    for f in study.figures:
        xs = [row["values"][f] for row in done if row["values"][f] is not None]
        vals[f] = sum(xs) / len(xs) if xs else None
    if len(ref_rows) > 1:
        what = f"the mean of the {len(done)} completed of {len(ref_rows)} runs with {what}"
    else:
        what = f"the run with {what}" + ("" if done else f" ({ref_rows[0]['state']}: no reference yet)")
    return vals, what


def rel_error(v, ref):
    if v is None or ref is None or ref == 0:
        return None
    return (v - ref) / abs(ref)


def groups(study, rows, ref):
    """The ensemble table's rows: one per parameter set, over its completed seeds."""
    out = {}
    for row in rows:
        out.setdefault(row["group"], []).append(row)
    result = []
    for g, members in out.items():
        done = [m for m in members if m["state"] == "completed"]
        entry = {"params": members[0]["params"], "scene": g[0], "n": len(done), "of": len(members), "figures": {}}
        costs = [m["cost"] for m in done if m["cost"] is not None]
        entry["cost"] = mean_interval(costs)
        for f in study.figures:
            xs = [m["values"][f] for m in done if m["values"][f] is not None]
            m_, h_, n_ = mean_interval(xs)
            e = rel_error(m_, ref[f])
            eh = h_ / abs(ref[f]) if h_ is not None and ref[f] else None
            entry["figures"][f] = (m_, h_, n_, e, eh)
        result.append(entry)
    return result


def g(v, spec=".4g"):
    return "—" if v is None else format(v, spec)


def pct(v):
    return "—" if v is None else f"{100 * v:+.2f} %"


def write(study, quiet=False, log=print):
    os.makedirs(study.out, exist_ok=True)
    rows = collect(study)
    ref, ref_what = reference_values(study, rows)
    pkeys = study.param_keys()
    pnames = [study.names[k] for k in pkeys]

    def pvals(params):  # the run's value of each column ('' where the run leaves the base scene's)
        d = dict(params)
        return [d.get(k, "") for k in pkeys]

    cost_name = "core_s" if study.cost == "core_s" else "wall_per_simulated_s"
    # study.csv
    head = ["run"] + pnames + (["seed"] if study.seeds is not None else []) + [
        "state", "wall_s", "simulated_s", "grain_steps_per_s", cost_name]
    for f in study.figures:
        head += [f, f + "_error"]
    head.append("detail")
    tmp = os.path.join(study.out, f"study.csv.tmp{os.getpid()}")
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(head)
        for row in rows:
            line = [row["run"]] + pvals(row["params"]) + ([row["seed"]] if study.seeds is not None else [])
            line += [row["state"], row["wall_s"], row["simulated_s"], row["grain_steps_per_s"], row["cost"]]
            for f in study.figures:
                line += [row["values"][f], rel_error(row["values"][f], ref[f])]
            line.append(row["detail"])
            w.writerow(["" if x is None else x for x in line])
    os.replace(tmp, os.path.join(study.out, "study.csv"))

    # study.md
    n_done = sum(r["state"] == "completed" for r in rows)
    cost_label = "core-seconds (wall s x threads)" if study.cost == "core_s" else "wall s per simulated s"
    md = [f"# Study {study.name}", ""]
    if study.description:
        md += [study.description, ""]
    md += [f"Base scene{'s' * (len(study.bases) > 1)} "
           + ", ".join(f"`{os.path.relpath(b, os.path.dirname(study.path))}`" for b in study.bases)
           + " (relative to the study file); "
           f"{len(rows)} runs, {n_done} completed; from their summary.json files, "
           f"{time.strftime('%Y-%m-%d %H:%M')}.", ""]
    if study.fixed:
        md += ["Set in every run: " + ", ".join(f"`{k} = {short_value(v)}`" for k, v in study.fixed) + ".", ""]
    md += [f"**Reference**: {ref_what}. Error = (value − reference) / |reference|. "
           f"Cost: {cost_label}; wall s is the stepping's (summary.json `wall_s`, over all resumes, "
           "without the sample's deposition).", ""]
    cols = ["#", "run"] + [f"`{p}`" for p in pnames] + (["seed"] if study.seeds is not None else []) + [
        "state", "wall [s]", "simulated [s]", "grain-steps/s", "cost"]
    for f in study.figures:
        cols += [f"`{f}`", "error"]
    md += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for row in rows:
        st = row["state"] + (f" ({row['detail']})" if row["state"] in ("failed", "stale") else "")
        cells = [str(row["index"] + 1), row["run"]] + [short_value(v) if v != "" else "" for v in pvals(row["params"])]
        cells += [str(row["seed"])] if study.seeds is not None else []
        cells += [st.replace("|", "\\|"), g(row["wall_s"], ".1f"), g(row["simulated_s"]),
                  g(row["grain_steps_per_s"], ".3g"), g(row["cost"])]
        for f in study.figures:
            cells += [g(row["values"][f]), pct(rel_error(row["values"][f], ref[f]))]
        md.append("| " + " | ".join(cells) + " |")
    missing = [f for f in study.figures if n_done and all(r["values"][f] is None for r in rows if r["state"] == "completed")]
    for f in missing:
        keys = sorted({k for r in rows for k in r["summary"]})
        import difflib
        close = difflib.get_close_matches(f, keys, n=1)
        md += ["", f"`{f}`: in no completed run's summary.json (`null` or absent)"
               + (f"; did you mean `{close[0]}`?" if close and close[0] != f else ".")]
    ens = groups(study, rows, ref) if study.ensemble else []
    if ens:
        md += ["", "## Means over the seeds", "",
               "Each figure as its mean over the group's completed runs ± the half-width of its 95 % interval "
               "(Student t, n − 1 degrees of freedom; none for n = 1), and the error of the mean against the "
               "reference, with the same interval.", ""]
        several = len(study.bases) > 1
        cols = (["scene"] if several else []) + [f"`{p}`" for p in pnames] + ["n", "cost"]
        for f in study.figures:
            cols += [f"`{f}`", "error"]
        md += ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for e in ens:
            cm, ch, _ = e["cost"]
            cells = ([os.path.splitext(os.path.basename(e["scene"]))[0]] if several else [])
            cells += [short_value(v) if v != "" else "" for v in pvals(e["params"])] + [f"{e['n']} of {e['of']}",
                                                                 g(cm) + ("" if ch is None else f" ± {ch:.2g}")]
            for f in study.figures:
                m_, h_, n_, er, eh = e["figures"][f]
                cells.append(g(m_) + ("" if h_ is None else f" ± {h_:.2g}"))
                cells.append(pct(er) + ("" if eh is None or er is None else f" ± {100 * eh:.2f} %"))
            md.append("| " + " | ".join(cells) + " |")
    md += ["", "![error against cost](study.png)", ""] if study.figures and study.reference else [""]
    tmp = os.path.join(study.out, f"study.md.tmp{os.getpid()}")
    with open(tmp, "w") as fh:
        fh.write("\n".join(md))
    os.replace(tmp, os.path.join(study.out, "study.md"))
    fig = figure(study, rows, ref, ens, cost_label)
    if not quiet:
        log(f"report: {os.path.relpath(study.out)}/study.md, study.csv" + (", study.png" if fig else "")
            + f" ({n_done} of {len(rows)} runs completed)")
    return rows


def figure(study, rows, ref, ens, cost_label):
    """Error against cost, one panel per figure; an ensemble's groups with their 95 % intervals."""
    figs = [f for f in study.figures if ref.get(f) not in (None, 0)]
    if not figs:
        return False
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        return False
    n = len(figs)
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 4.0), squeeze=False)
    for ax, f in zip(axes[0], figs):
        if ens:
            for e in ens:
                m_, h_, n_, er, eh = e["figures"][f]
                cm = e["cost"][0]
                if er is None or cm is None:
                    continue
                ax.errorbar([cm], [er], yerr=[[eh or 0], [eh or 0]], fmt="o", capsize=3)
                ax.annotate(",".join(short_value(v) for _, v in e["params"]) + f" (n={n_})", (cm, er),
                            fontsize=7, xytext=(4, 3), textcoords="offset points")
        else:
            for row in rows:
                er = rel_error(row["values"][f], ref[f])
                if er is None or row["cost"] is None:
                    continue
                ax.plot([row["cost"]], [er], "o", color="C0")
                ax.annotate(str(row["index"] + 1), (row["cost"], er), fontsize=7, xytext=(4, 3),
                            textcoords="offset points")
        ax.axhline(0, color="k", lw=0.6)
        xs = [row["cost"] for row in rows if row["cost"]]
        if xs and max(xs) > 10 * min(xs):
            ax.set_xscale("log")
        ax.set_xlabel(cost_label)
        ax.set_ylabel(f"error of {f}")
        ax.set_title(f, fontsize=9)
        ax.grid(alpha=0.3)
    fig.suptitle(f"study {study.name}: error against the reference, against cost"
                 + (" (mean, 95 % interval)" if ens else " (points: the runs' numbers in study.md)"), fontsize=10)
    fig.tight_layout()
    path = os.path.join(study.out, "study.png")
    fig.savefig(path + ".tmp.png", dpi=100)
    plt.close(fig)
    os.replace(path + ".tmp.png", path)
    return True
