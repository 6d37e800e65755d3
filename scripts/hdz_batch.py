#!/usr/bin/env python3
"""hdz batch: a parameter study of hdz runs as one command.

    hdz batch STUDY.toml                run the study (resumes where it stopped), then its report
    hdz batch STUDY.toml --report       the report only (study.md, study.csv, study.png), also while runs go on
    hdz batch STUDY.toml --list         validate and list the runs with their state and command
    hdz batch STUDY.toml --slurm        write a Slurm job array (study.slurm) and its collect step instead
    hdz batch STUDY.toml --retry-failed rerun the runs that failed before

Under mpirun each rank takes every size-th run; rank 0 writes the report. The study file, the run
states and the report: docs/batch.md (and scripts/hdzbatch/study.py, runs.py, report.py).
Exit status: 0 every run completed, 1 a run failed, 2 a bad study file, 130 interrupted.
"""
import argparse
import os
import re
import signal
import subprocess
import sys
import tomllib

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from hdzbatch import report, runs, slurm  # noqa: E402
from hdzbatch.study import Study, StudyError  # noqa: E402


def fail(msg):
    print(f"hdz: error: {msg}", file=sys.stderr)
    sys.exit(2)


def check_scene(study, driver):
    """The study's scene keys through `hdz check`, before any run starts: the first run of each base
    scene and set of keys (with [[case]], each case), so that a key the scene does not know, or a
    value it refuses in those runs, fails here, named at its line of the study file. The other
    runs' values are checked as each starts (a refused one fails that run alone). Returns the
    first run's resolved scene (for the base seed)."""
    firsts = {}
    for r in study.runs:  # every key once: the first run of each scene and set of keys
        firsts.setdefault((r.base, tuple(k for k, _ in r.params)), r)
    resolved = {}
    for r in reversed(list(firsts.values())):
        resolved = check_one(study, driver, r)
    return resolved  # the first run's resolved scene


def check_one(study, driver, first):
    sets = [s for s in first.sets(study.fixed) if not s.startswith("scene.seed=") or study.seeds is None]
    cmd = [driver, "check", first.base] + [a for s in sets for a in ("--set", s)]
    p = subprocess.run(cmd, capture_output=True, text=True, env=runs.child_env(1))
    if p.returncode != 0:
        err = next((ln for ln in p.stderr.splitlines() if ln.startswith("hdz: error:")), p.stderr.strip()[-300:])
        err = err.removeprefix("hdz: error: ")
        m = re.match(r"--set(?: [^:]*)?: (.*)", err)
        if m:
            what = m.group(1)
            k = re.search(r"key '([^']+)'", what)
            if k and k.group(1) in study.paths:
                rest = what[k.end():].strip()
                if what.startswith("unknown key"):
                    msg = "unknown scene key" + rest
                elif rest.startswith("="):
                    msg = "value " + rest[1:].strip()
                else:
                    msg = rest
                study.error(study.paths[k.group(1)], f"{msg} (base scene {os.path.relpath(first.base)})")
            raise StudyError(f"{study.file}: the first run's settings: {what} (base scene {os.path.relpath(first.base)})")
        raise StudyError(err)
    text = p.stdout.split("\n# parameters")[0]
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        return {}


def base_seed(study, resolve):
    for k, v in study.fixed:
        if k == "scene.seed":
            return v
    try:
        with open(study.base, "rb") as f:
            s = tomllib.load(f).get("scene", {}).get("seed")
        if s is not None:
            return s
    except (OSError, tomllib.TOMLDecodeError):
        pass
    resolved = resolve()
    if resolved and "seed" in resolved.get("scene", {}):
        return resolved["scene"]["seed"]
    fail(f"{study.file}: study.seeds is a count and the base scene's seed is unknown: give the seeds as a list")


def main(argv=None):
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # `hdz batch S --list | head`: no traceback
    ap = argparse.ArgumentParser(prog="hdz batch", description=__doc__.splitlines()[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    ap.add_argument("study", help="the study file (TOML)")
    ap.add_argument("--driver", help="the hdz program (the ./hdz script gives it)")
    ap.add_argument("--out", help="the study's folder (default: study.out, else runs/studies/NAME)")
    mode = ap.add_mutually_exclusive_group()
    mode.add_argument("--report", action="store_true", help="write the report only")
    mode.add_argument("--list", action="store_true", help="validate and list the runs, run nothing")
    mode.add_argument("--slurm", action="store_true", help="write study.slurm and study_collect.slurm")
    ap.add_argument("--retry-failed", action="store_true", help="rerun the runs that failed")
    ap.add_argument("--only", action="append", help="only this run (name or index; repeatable)")
    a = ap.parse_args(argv)
    try:
        study = Study(a.study, out=a.out)
        resolved = {}
        if not a.report:
            if not a.driver or not os.access(a.driver, os.X_OK):
                fail(f"no hdz program at {a.driver} (./hdz batch builds it; or give --driver)")
            resolved = check_scene(study, a.driver)
        if isinstance(study.seeds, int):
            usable = a.driver and os.access(a.driver, os.X_OK)
            study.resolve_seeds(base_seed(study, lambda: resolved or (check_scene(study, a.driver) if usable else {})))
        study.check_reference()
        if a.only:
            names = {r.name for r in study.runs} | {str(r.index) for r in study.runs}
            for o in a.only:
                if o not in names:
                    fail(f"--only {o}: no such run in {a.study} (hdz batch {a.study} --list names them)")
    except StudyError as e:
        fail(str(e))

    if a.list:
        print(f"study {study.name}: {len(study.runs)} runs in {os.path.relpath(study.out)}, "
              f"{study.concurrent} at a time, {study.threads} thread(s) each")
        for r in study.runs:
            st, detail = runs.state(study, r)
            print(f"{r.index:4d}  {r.name}  [{st}{': ' + detail if detail else ''}]")
            print("      " + " ".join(runs.command_of(study, r, a.driver)))
        return 0
    if a.slurm:
        arr, col, submit = slurm.write(study, a.driver, os.path.abspath(__file__))
        print(f"hdz batch: wrote {os.path.relpath(arr)} ({len(study.runs)} array tasks) and {os.path.relpath(col)}")
        print(f"hdz batch: submit with: {submit}")
        return 0
    rank, size = runs.mpi_rank()
    if a.report:
        report.write(study, log=lambda s: print("hdz batch: " + s))
        return 0
    rc = runs.Runner(study, a.driver, retry_failed=a.retry_failed, only=a.only, rank=rank, size=size).run()
    if rank == 0 and not a.only:
        if size > 1 and rc != 130:
            runs.wait_for_others(study)
        report.write(study, log=lambda s: print("hdz batch: " + s))
    return rc


if __name__ == "__main__":
    sys.exit(main())
