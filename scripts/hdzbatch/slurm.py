"""--slurm: the study as a Slurm job array (one task per run) and a collect job (the report)."""
import os
import shlex
import sys


def write(study, driver, batch_py):
    n = len(study.runs)
    out = study.out
    os.makedirs(out, exist_ok=True)
    py = shlex.quote(sys.executable or "python3")
    common = [py, shlex.quote(batch_py)]
    if driver:
        common += ["--driver", shlex.quote(os.path.abspath(driver))]
    common += [shlex.quote(study.path), "--out", shlex.quote(out)]
    opts = [f"#SBATCH --{k}={study.slurm[k]}" for k in ("partition", "time", "account") if k in study.slurm]
    opts += [f"#SBATCH {o}" for o in study.slurm.get("options", [])]
    array = os.path.join(out, "study.slurm")
    collect = os.path.join(out, "study_collect.slurm")
    submit = (f"jid=$(sbatch --parsable {shlex.quote(array)}) && "
              f"sbatch --dependency=afterany:$jid {shlex.quote(collect)}")
    lines = [
        "#!/bin/bash",
        f"# Study {study.name}: {n} runs of "
        + ", ".join(os.path.relpath(b, os.path.dirname(study.path)) for b in study.bases) + ", one",
        "# array task each, written by hdz batch --slurm. Submit it and its collect step (the report):",
        f"#   {submit}",
        "# Each task is `hdz batch --only RUN`: a completed run is skipped, an interrupted one resumes from",
        "# its checkpoint, a failure is recorded in the run's folder (resubmit the array to continue; add",
        "# --retry-failed to the command to rerun failures). The time limit's SIGTERM makes the run",
        "# checkpoint: --signal gives it two minutes.",
        f"#SBATCH --job-name=hdz-{study.name}",
        f"#SBATCH --array=0-{n - 1}",
        "#SBATCH --ntasks=1",
        f"#SBATCH --cpus-per-task={study.threads}",
        f"#SBATCH --output={out}/slurm-%A_%a.out",
        "#SBATCH --signal=B:TERM@120",
        *opts,
        "set -euo pipefail",
        "# task id -> run (its folder is " + out + "/RUN); the command each task runs follows",
        "runs=(",
    ]
    for r in study.runs:
        lines.append(f"  {shlex.quote(r.name)}  # {r.index}: " + " ".join(f"--set {s}" for s in r.sets(study.fixed)))
    lines += [
        ")",
        'run=${runs[$SLURM_ARRAY_TASK_ID]}',
        "exec " + " ".join(common) + ' --only "$run"',
        "",
    ]
    _write(array, "\n".join(lines))
    _write(collect, "\n".join([
        "#!/bin/bash",
        f"# Study {study.name}: the report (study.md, study.csv, study.png in {out}) once the array has",
        "# ended; submitted with --dependency=afterany on the array job (see study.slurm).",
        f"#SBATCH --job-name=hdz-{study.name}-collect",
        "#SBATCH --ntasks=1",
        "#SBATCH --cpus-per-task=1",
        f"#SBATCH --output={out}/slurm-collect-%j.out",
        *opts,
        "set -euo pipefail",
        "exec " + " ".join(common) + " --report",
        "",
    ]))
    return array, collect, submit


def _write(path, text):
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        f.write(text)
    os.chmod(tmp, 0o755)
    os.replace(tmp, path)
