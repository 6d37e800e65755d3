"""What a run's folder says about it, and running the study's runs.

A run's folder holds what the driver writes (summary.json, NAME.h5, checkpoint.h5) and three files
of the batch: batch_run.json (its parameters, the command, how often it was started), run.log (the
driver's output, every start appended) and batch_status.json (how its last start ended: the exit
status and the error line). Its state follows from them alone, so a study interrupted or killed
anywhere continues where it stopped:

    completed    summary.json says "completed": skipped
    failed       the last start ended with an error (batch_status.json): reported; rerun only with
                 --retry-failed
    interrupted  a checkpoint and no end: resumed from it (--resume)
    running      another hdz batch holds the folder's lock (a second invocation, an MPI rank, a job)
    stale        made with other settings (the study's fixed keys or base scene changed): reported
    pending      not started, or killed before its first checkpoint: started from the beginning
"""
import fcntl
import json
import os
import re
import signal
import subprocess
import sys
import time

END_STATES = ("completed", "failed", "stale")


def write_json(path, obj):
    """Atomically: a reader never sees half a file."""
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=2)
        f.write("\n")
    os.replace(tmp, path)


def read_json(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def locked_by_other(d):
    """True while another process holds the run's lock (it is running there)."""
    try:
        fd = os.open(os.path.join(d, ".lock"), os.O_RDONLY)
    except OSError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        fcntl.flock(fd, fcntl.LOCK_UN)
        return False
    except OSError:
        return True
    finally:
        os.close(fd)


def state(study, run):
    """(state, detail) of a run, from its folder."""
    d = study.run_dir(run)
    if not os.path.isdir(d):
        return "pending", ""
    if locked_by_other(d):
        return "running", ""
    rec = read_json(os.path.join(d, "batch_run.json"))
    if rec is not None and (sorted(rec.get("sets", [])) != sorted(run.sets(study.fixed)) or rec.get("base") != run.base):
        return "stale", "made with other settings than the study's now (delete the folder to rerun it)"
    summ = read_json(os.path.join(d, "summary.json")) or {}
    if summ.get("status") == "completed":
        return "completed", ""
    st = read_json(os.path.join(d, "batch_status.json")) or {}
    if st.get("status") == "failed":
        return "failed", f"exit status {st.get('exit_code')}: {st.get('error', '')}"
    if os.path.exists(os.path.join(d, "checkpoint.h5")):
        return "interrupted", "resumes from its checkpoint"
    return "pending", ""


def error_line(log_path):
    """The run's error as its log gives it: the last 'error' or blow-up line, else the last line."""
    try:
        with open(log_path, errors="replace") as f:
            lines = [ln.strip() for ln in f.read().splitlines()[-400:] if ln.strip()]
    except OSError:
        return ""
    for ln in reversed(lines):
        if ln.startswith("==") and "hdz batch" in ln:
            break  # the start of this attempt
        if "error" in ln.lower() or "blow-up" in ln.lower() or "diverged" in ln.lower():
            return ln
    return lines[-1] if lines else ""


def child_env(threads):
    """The runs' environment: their thread count, no binding (several runs share the cores), and
    none of an MPI launcher's variables (each run initialises MPI alone, as one rank)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("OMPI_", "PMIX_", "PMI_", "SLURM_STEP"))}
    env.update(OMP_NUM_THREADS=str(threads), OMP_PROC_BIND="false")
    env.pop("OMP_PLACES", None)
    return env


def _die_with_parent():
    """A run gets SIGTERM (and checkpoints) when the batch process dies, even by SIGKILL."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except Exception:
        pass


def command_of(study, run, driver):
    cmd = [driver, "run", run.base]
    for s in run.sets(study.fixed):
        cmd += ["--set", s]
    return cmd + ["--out", study.run_dir(run), "--no-progress"]


def fmt_time(s):
    if s is None:
        return "?"
    s = int(round(s))
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"


class Runner:
    """Runs a study's runs, `concurrent` at a time, in one process (no threads: the runs' parent
    is the main thread, which their death signal follows)."""

    def __init__(self, study, driver, retry_failed=False, only=None, rank=0, size=1, out=sys.stdout):
        self.study, self.driver, self.retry = study, driver, retry_failed
        self.rank, self.size, self.out = rank, size, out
        runs = [r for r in study.runs if r.index % size == rank]
        if only is not None:
            runs = [r for r in runs if r.name in only or str(r.index) in only]
        self.mine = runs
        self.stop = False
        self.running = {}  # index -> (Popen, run, t0, lock fd, log file)
        self.durations = []  # wall of runs finished in this invocation
        self.failed_now = 0
        self.log_start, self.first_row = {}, {}  # per running run: its log offset, its first thermo row

    def say(self, line):
        print(f"hdz batch: {line}", file=self.out, flush=True)

    def tag(self, run):
        return f"[{run.index + 1}/{len(self.study.runs)}] {run.name}"

    def _signal(self, signum, frame):
        if self.stop:  # a second Ctrl-C: end the runs at once (each resumes from its last checkpoint)
            for p, *_ in self.running.values():
                p.kill()
        self.stop = True

    def start(self, run, resume):
        d = self.study.run_dir(run)
        os.makedirs(d, exist_ok=True)
        fd = os.open(os.path.join(d, ".lock"), os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            return False  # another process took it since the state was read
        cmd = command_of(self.study, run, self.driver) + (["--resume"] if resume else [])
        rec = read_json(os.path.join(d, "batch_run.json")) or {}
        starts = rec.get("starts", 0) + 1
        write_json(os.path.join(d, "batch_run.json"), {
            "study": self.study.name, "name": run.name, "index": run.index,
            "params": {k: v for k, v in run.params}, "seed": run.seed,
            "base": run.base, "sets": run.sets(self.study.fixed),
            "threads": self.study.threads, "command": cmd[:-1] if resume else cmd,
            "starts": starts, "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")})
        try:
            os.unlink(os.path.join(d, "batch_status.json"))
        except FileNotFoundError:
            pass
        log = open(os.path.join(d, "run.log"), "a")
        log.write(f"== hdz batch: {'resume' if resume else 'start'} {time.strftime('%Y-%m-%d %H:%M:%S')}: "
                  + " ".join(cmd) + "\n")
        log.flush()
        # The run holds the folder's lock too (an inherited descriptor): should the batch die first,
        # the folder stays locked until the run has written its checkpoint and ended.
        p = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                             env=child_env(self.study.threads), preexec_fn=_die_with_parent, pass_fds=(fd,))
        self.running[run.index] = (p, run, time.time(), fd, log)
        self.log_start[run.index] = log.tell()
        self.first_row.pop(run.index, None)
        self.say(f"{self.tag(run)}: {'resumed from its checkpoint' if resume else 'started'} "
                 f"({self.study.threads} thread{'s' * (self.study.threads > 1)}, log {os.path.relpath(d)}/run.log)")
        return True

    def finish(self, index, rc):
        p, run, t0, fd, log = self.running.pop(index)
        log.close()
        d = self.study.run_dir(run)
        el = time.time() - t0
        sp = os.path.join(d, "summary.json")
        summ = read_json(sp) or {}
        # An "interrupted" summary counts if this start wrote it, not an earlier one.
        fresh = os.path.exists(sp) and os.path.getmtime(sp) >= t0 - 2
        if rc == 0 and summ.get("status") == "completed":
            write_json(os.path.join(d, "batch_status.json"), {"status": "completed", "exit_code": 0, "elapsed_s": el})
            self.durations.append(el)
            self.say(f"{self.tag(run)}: completed in {fmt_time(el)} "
                     f"({summ.get('grain_steps_per_s', float('nan')):.3g} grain-steps/s)")
        elif rc == 130 or (rc < 0 and self.stop) or (rc != 0 and fresh and summ.get("status") == "interrupted"):
            self.say(f"{self.tag(run)}: interrupted after {fmt_time(el)}; resumes from its checkpoint")
        else:
            err = error_line(os.path.join(d, "run.log"))
            if rc < 0:  # killed from outside (out of memory, a kill): its checkpoint stays
                err = f"killed by signal {signal.Signals(-rc).name}; last log line: {err}"
            write_json(os.path.join(d, "batch_status.json"),
                       {"status": "failed", "exit_code": rc, "error": err, "elapsed_s": el})
            self.failed_now += 1
            self.say(f"{self.tag(run)}: FAILED (exit status {rc}) after {fmt_time(el)}: {err}")
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)

    def progress(self, index):
        """(elapsed wall s, estimated wall s left or None) of a running run, from its log: the
        simulated time of its last thermo row against the end time its start line names, at the
        rate since its first row of this start (a resumed run starts from its checkpoint's time)."""
        p, run, t0, fd, log = self.running[index]
        now = time.time()
        try:
            with open(log.name, errors="replace") as f:
                f.seek(self.log_start.get(index, 0))
                text = f.read()
        except OSError:
            return now - t0, None
        end = re.search(r"steps to t = ([0-9.eE+-]+) s", text)
        rows = re.findall(r"^\s+\d+\s+([0-9.eE+-]+)\s+\d+\s", text, re.M)
        first = self.first_row.setdefault(index, {})
        if end and rows:
            t_now = float(rows[-1])
            if "t" not in first:
                first.update(t=t_now, wall=now)
            elif t_now > first["t"] and now > first["wall"]:
                rate = (t_now - first["t"]) / (now - first["wall"])
                return now - t0, max(float(end.group(1)) - t_now, 0.0) / rate
        return now - t0, None

    def overall(self, todo):
        counts = {}
        for r in self.study.runs:
            s = "running" if r.index in self.running else state(self.study, r)[0]
            counts[s] = counts.get(s, 0) + 1
        # ETA: what the running runs have left at their rates, and the waiting ones at the mean
        # duration of the runs finished in this invocation (or the running ones' projected totals).
        est = {i: self.progress(i) for i in self.running}
        totals = list(self.durations) or [e + left for e, left in est.values() if left is not None]
        eta = None
        if not todo and not self.running:
            eta = 0
        elif totals and all(left is not None or self.durations for _, left in est.values()):
            avg = sum(totals) / len(totals)
            lefts = sorted(left if left is not None else max(avg - e, 0) for e, left in est.values())
            # The waiting runs start as slots free up: a slot per running run, in order.
            slots = lefts + [0.0] * max(self.study.concurrent - len(lefts), 0)
            for _ in todo:
                slots.sort()
                slots[0] += avg
            eta = max(slots) if slots else 0
        parts = [f"{counts.get('completed', 0)} done", f"{counts.get('running', 0)} running",
                 f"{counts.get('failed', 0)} failed"]
        waiting = counts.get("pending", 0) + counts.get("interrupted", 0)
        if waiting:
            parts.append(f"{waiting} waiting")
        if counts.get("stale"):
            parts.append(f"{counts['stale']} stale")
        self.say(f"{', '.join(parts)} of {len(self.study.runs)}; "
                 f"ETA {fmt_time(eta) if eta is not None else 'once the runs have reported their progress'}")

    def run(self):
        todo = []
        for r in self.mine:
            s, detail = state(self.study, r)
            if s == "completed":
                continue
            if s == "failed" and not self.retry:
                self.say(f"{self.tag(r)}: failed before ({detail}); not retried (--retry-failed)")
                continue
            if s in ("running", "stale"):
                self.say(f"{self.tag(r)}: {s}{': ' + detail if detail else ' elsewhere'}; left alone")
                continue
            todo.append(r)
        done_before = len(self.mine) - len(todo)
        self.say(f"study {self.study.name}: {len(self.study.runs)} runs in {os.path.relpath(self.study.out)}"
                 + (f" (this rank: {len(self.mine)})" if self.size > 1 else "")
                 + f"; {done_before} need nothing, {len(todo)} to run, {self.study.concurrent} at a time")
        old = {s: signal.signal(s, self._signal) for s in (signal.SIGINT, signal.SIGTERM)}
        last_line = last_sample = time.time()
        try:
            while (todo and not self.stop) or self.running:
                while todo and not self.stop and len(self.running) < self.study.concurrent:
                    r = todo.pop(0)
                    s, _ = state(self.study, r)
                    if s in ("completed", "running"):
                        continue
                    d = self.study.run_dir(r)
                    killed = s == "failed" and (read_json(os.path.join(d, "batch_status.json")) or {}).get("exit_code", 0) < 0
                    # A run killed from outside resumes from its checkpoint; other failures start anew.
                    self.start(r, resume=(s == "interrupted" or killed) and os.path.exists(os.path.join(d, "checkpoint.h5")))
                if self.stop:
                    for p, *_ in self.running.values():
                        if p.poll() is None:
                            try:
                                p.send_signal(signal.SIGTERM)
                            except ProcessLookupError:
                                pass
                ended = False
                for idx, (p, *_ ) in list(self.running.items()):
                    rc = p.poll()
                    if rc is not None:
                        self.finish(idx, rc)
                        ended = True
                if time.time() - last_sample > 5:  # the runs' progress, for the ETA
                    for i in self.running:
                        self.progress(i)
                    last_sample = time.time()
                if ended or time.time() - last_line > 60:
                    self.overall(todo)
                    last_line = last_sample = time.time()
                time.sleep(0.2)
        finally:
            for s, h in old.items():
                signal.signal(s, h)
        if self.stop:
            self.say("interrupted: every run left resumes from its checkpoint (run the same command again)")
            return 130
        return 1 if any(state(self.study, r)[0] == "failed" for r in self.mine) else 0


def mpi_rank():
    """(rank, size) when started by an MPI launcher (Open MPI, MPICH/PMI, Slurm's srun), else (0, 1)."""
    for r, s in (("OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"), ("PMI_RANK", "PMI_SIZE"),
                 ("PMIX_RANK", "PMIX_SIZE")):
        if r in os.environ and s in os.environ:
            return int(os.environ[r]), int(os.environ[s])
    return 0, 1


def wait_for_others(study, grace=10.0, poll=1.0):
    """Rank 0, its own runs done: wait while another rank's run still runs (or may start soon)."""
    quiet_since = time.time()
    while True:
        states = [state(study, r)[0] for r in study.runs]
        if all(s in END_STATES for s in states):
            return
        if "running" in states:
            quiet_since = time.time()
        elif time.time() - quiet_since > grace:
            return
        time.sleep(poll)
