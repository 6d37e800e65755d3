#!/usr/bin/env python3
"""hdz batch: a study of four short runs completes and its report has one row per run with the
error against the stated reference; killed midway (the batch and its runs, SIGKILL) and started
again it finishes without repeating a completed run, the interrupted one resumed from its
checkpoint; a failing run is reported and the others complete; a seed study reports means with
95 % intervals; a malformed study file gets one clear error line; --slurm writes a script bash
accepts that names every run; every study file under inputs/studies/ validates.

    test_batch.py --driver BUILD/bin/hdz [unittest options, e.g. Batch.test_kill_and_restart]

The runs are of tests/batch/tiny.toml (216 grains, about a second of one thread each).
"""
import csv
import glob
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
BATCH = os.path.join(ROOT, "scripts", "hdz_batch.py")
TINY = os.path.join(HERE, "tiny.toml")
DRIVER = None
sys.path.insert(0, os.path.join(ROOT, "scripts"))
from hdzbatch import report  # noqa: E402

try:
    import matplotlib  # noqa: F401
    HAVE_MPL = True
except ImportError:
    HAVE_MPL = False


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def text_of(path):
    with open(path) as f:
        return f.read()


def load(path):
    with open(path) as f:
        return json.load(f)


class Batch(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.mkdtemp(prefix="hdz_batch_")
        self.addCleanup(shutil.rmtree, self.dir, ignore_errors=True)

    def study(self, name, text):
        path = os.path.join(self.dir, name + ".toml")
        with open(path, "w") as f:
            f.write(text.replace("@TINY@", TINY))
        return path

    def batch(self, *args, **kw):
        """hdz batch in the test's folder (the runs' sample cache goes there too)."""
        return subprocess.run([sys.executable, BATCH, "--driver", DRIVER, *args], cwd=self.dir,
                              capture_output=True, text=True, timeout=kw.get("timeout", 120))

    def run_dir(self, study, run):
        return os.path.join(self.dir, "runs", "studies", study, run)

    # ------------------------------------------------------------------------------------------
    def test_small_study_completes_with_report(self):
        s = self.study("four", """
[study]
base = "@TINY@"
[vary]
grains.youngs_modulus = [7e7, 2e8]
run.end_time = { from = 0.01, to = 0.02, step = 0.01 }
[report]
figures = ["fit_space_x_i", "energy_closure_rel_max"]
reference = { grains.youngs_modulus = 2e8, run.end_time = 0.02 }
[resources]
concurrent = 2
threads = 1
cores = 2
""")
        p = self.batch(s)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        names = ["youngs_modulus=7e7,end_time=0.01", "youngs_modulus=7e7,end_time=0.02",
                 "youngs_modulus=2e8,end_time=0.01", "youngs_modulus=2e8,end_time=0.02"]
        for n in names:  # one line as each run starts and as it ends
            self.assertRegex(p.stdout, r"\] " + re.escape(n) + r": started")
            self.assertRegex(p.stdout, r"\] " + re.escape(n) + r": completed in")
        self.assertRegex(p.stdout, r"4 done, 0 running, 0 failed of 4; ETA 0s")
        out = os.path.join(self.dir, "runs", "studies", "four")
        rows = read_csv(os.path.join(out, "study.csv"))
        self.assertEqual([r["run"] for r in rows], names)
        ref = load(os.path.join(out, names[3], "summary.json"))
        for r in rows:
            summ = load(os.path.join(out, r["run"], "summary.json"))
            self.assertEqual(r["state"], "completed")
            self.assertAlmostEqual(float(r["wall_s"]), summ["wall_s"], places=6)
            self.assertAlmostEqual(float(r["grain_steps_per_s"]), summ["grain_steps_per_s"], delta=1e-6 * summ["grain_steps_per_s"])
            self.assertAlmostEqual(float(r["wall_per_simulated_s"]), summ["wall_s"] / summ["simulated_s"], places=6)
            for f in ("fit_space_x_i", "energy_closure_rel_max"):
                want = (summ[f] - ref[f]) / abs(ref[f])
                self.assertAlmostEqual(float(r[f + "_error"]), want, places=9, msg=f"{r['run']} {f}")
        self.assertEqual(float(rows[3]["fit_space_x_i_error"]), 0.0)
        self.assertNotEqual(float(rows[0]["fit_space_x_i_error"]), 0.0)  # the runs differ
        md = text_of(os.path.join(out, "study.md"))
        self.assertIn("**Reference**: the run with grains.youngs_modulus = 2e8, run.end_time = 0.02.", md)
        self.assertEqual(sum(1 for ln in md.splitlines() if re.match(r"\| \d+ \| youngs_modulus=", ln)), 4)
        if HAVE_MPL:
            self.assertTrue(os.path.getsize(os.path.join(out, "study.png")) > 1000)
        # Again: nothing to run, the same table.
        p = self.batch(s)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertIn("4 need nothing, 0 to run", p.stdout)
        self.assertNotIn("started", p.stdout)
        # The study changed under its runs (a key set in every run): they are stale, reported, not rerun.
        with open(s) as f:
            text = f.read()
        with open(s, "w") as f:
            f.write(text.replace("[vary]", "[set]\nrun.thermo_interval = 50\n[vary]"))
        p = self.batch(s)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(p.stdout.count(": stale: made with other settings"), 4, p.stdout)
        self.assertNotIn("started", p.stdout)
        self.assertEqual([r["state"] for r in read_csv(os.path.join(out, "study.csv"))], ["stale"] * 4)

    def test_kill_and_restart(self):
        # Runs of 0.5-4 s (a quiet and a loaded machine) with a checkpoint every 0.05 s of wall time:
        # the batch and its runs are killed once a run has completed and a later one has a checkpoint.
        s = self.study("kill", """
[study]
base = "@TINY@"
[set]
run.checkpoint_interval = 0.05
[vary]
grains.youngs_modulus = [7e7, 8e7, 9e7, 1e8]
run.end_time = [0.12]
[resources]
concurrent = 2
threads = 1
cores = 2
""")
        names = [f"youngs_modulus={e},end_time=0.12" for e in ("7e7", "8e7", "9e7", "1e8")]
        dirs = [self.run_dir("kill", n) for n in names]
        p = subprocess.Popen([sys.executable, BATCH, "--driver", DRIVER, s], cwd=self.dir, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, start_new_session=True)
        t0 = time.time()
        completed, interrupted, reported = [], [], False
        while time.time() - t0 < 90:
            summ = [load(os.path.join(d, "summary.json")) if os.path.exists(os.path.join(d, "summary.json")) else {}
                    for d in dirs]
            completed = [d for d, sm in zip(dirs, summ) if sm.get("status") == "completed"]
            interrupted = [d for d, sm in zip(dirs, summ) if not sm and os.path.exists(os.path.join(d, "checkpoint.h5"))]
            if completed and interrupted:
                break
            if not reported and any(os.path.exists(os.path.join(d, "tiny.h5.partial")) for d in dirs):
                # The report while the runs go on: one row per run, from the summary.json files there are.
                rep = self.batch(s, "--report")
                self.assertEqual(rep.returncode, 0, rep.stderr)
                rows = read_csv(os.path.join(self.dir, "runs", "studies", "kill", "study.csv"))
                self.assertEqual([r["run"] for r in rows], names)
                self.assertTrue({r["state"] for r in rows} <= {"completed", "running", "pending"}, rows)
                reported = True
                continue
            self.assertIsNone(p.poll(), "the study ended before it could be killed midway")
            time.sleep(0.05)
        os.killpg(p.pid, signal.SIGKILL)
        p.wait()
        p.stdout.close()
        self.assertTrue(completed and interrupted, "no moment with one run completed and one checkpointed")
        self.assertTrue(reported)
        before = {d: (os.path.getmtime(os.path.join(d, "summary.json")), load(os.path.join(d, "batch_run.json"))["starts"])
                  for d in completed}
        q = self.batch(s)
        self.assertEqual(q.returncode, 0, q.stdout + q.stderr)
        for d in dirs:
            self.assertEqual(load(os.path.join(d, "summary.json"))["status"], "completed", d)
        for d, (mtime, starts) in before.items():  # not repeated
            self.assertEqual(os.path.getmtime(os.path.join(d, "summary.json")), mtime, d)
            self.assertEqual(load(os.path.join(d, "batch_run.json"))["starts"], starts, d)
            self.assertNotIn(os.path.basename(d) + ": started", q.stdout)
        for d in interrupted:  # resumed from its checkpoint, not started anew
            self.assertIn(os.path.basename(d) + ": resumed from its checkpoint", q.stdout)
            self.assertEqual(load(os.path.join(d, "batch_run.json"))["starts"], 2)
            self.assertIn("--resume", text_of(os.path.join(d, "run.log")))
        self.assertEqual(len(read_csv(os.path.join(self.dir, "runs", "studies", "kill", "study.csv"))), 4)

    def test_sigterm_checkpoints_the_runs_and_a_rerun_resumes_them(self):
        # Runs of about 0.8 s at least: the signal comes as soon as both write their output.
        s = self.study("term", """
[study]
base = "@TINY@"
[vary]
grains.youngs_modulus = [7e7, 8e7]
run.end_time = [0.15]
[resources]
concurrent = 2
cores = 2
""")
        dirs = [self.run_dir("term", f"youngs_modulus={e},end_time=0.15") for e in ("7e7", "8e7")]
        p = subprocess.Popen([sys.executable, BATCH, "--driver", DRIVER, s], cwd=self.dir, stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
        t0 = time.time()
        while not all(os.path.exists(os.path.join(d, "tiny.h5.partial")) for d in dirs) and time.time() - t0 < 60:
            time.sleep(0.02)
        p.send_signal(signal.SIGTERM)  # the batch alone: it passes the signal on to its runs
        out, _ = p.communicate(timeout=60)
        self.assertEqual(p.returncode, 130, out)
        self.assertIn("interrupted: every run left resumes from its checkpoint", out)
        for d in dirs:
            self.assertEqual(load(os.path.join(d, "summary.json"))["status"], "interrupted", out)
            self.assertFalse(os.path.exists(os.path.join(d, "batch_status.json")), "an interruption is no failure")
        q = self.batch(s)
        self.assertEqual(q.returncode, 0, q.stdout + q.stderr)
        self.assertEqual(q.stdout.count("resumed from its checkpoint"), 2, q.stdout)
        for d in dirs:
            self.assertEqual(load(os.path.join(d, "summary.json"))["status"], "completed")

    def test_failing_run_is_reported_and_the_others_complete(self):
        # The third value is out of the scene's range: the up-front check takes the first run's
        # values, so that run fails at its start (exit status 2) and the study goes on.
        s = self.study("fail", """
[study]
base = "@TINY@"
[vary]
grains.youngs_modulus = [7e7, 8e7, 1.0, 9e7]
[report]
figures = ["fit_space_x_i"]
reference = { grains.youngs_modulus = 7e7 }
[resources]
concurrent = 2
threads = 1
cores = 2
""")
        p = self.batch(s)
        self.assertEqual(p.returncode, 1, p.stdout + p.stderr)
        self.assertRegex(p.stdout, r"youngs_modulus=1: FAILED \(exit status 2\) after \S+: hdz: error: .*out of range")
        self.assertIn("3 done, 0 running, 1 failed of 4", p.stdout)
        rows = {r["run"]: r for r in read_csv(os.path.join(self.dir, "runs", "studies", "fail", "study.csv"))}
        self.assertEqual(len(rows), 4)
        self.assertEqual(rows["youngs_modulus=1"]["state"], "failed")
        self.assertIn("out of range", rows["youngs_modulus=1"]["detail"])
        for n in ("youngs_modulus=7e7", "youngs_modulus=8e7", "youngs_modulus=9e7"):
            self.assertEqual(rows[n]["state"], "completed")
        st = os.path.join(self.run_dir("fail", "youngs_modulus=1"), "batch_run.json")
        self.assertEqual(load(st)["starts"], 1)
        p = self.batch(s)  # not retried unless asked
        self.assertEqual(p.returncode, 1)
        self.assertIn("youngs_modulus=1: failed before (exit status 2", p.stdout)
        self.assertEqual(load(st)["starts"], 1)
        p = self.batch(s, "--retry-failed")
        self.assertEqual(p.returncode, 1)
        self.assertEqual(load(st)["starts"], 2)
        self.assertIn("3 done, 0 running, 1 failed of 4", p.stdout)

    def test_seed_study_reports_means_with_intervals(self):
        s = self.study("seeds", """
[study]
base = "@TINY@"
seeds = 3
[vary]
grains.youngs_modulus = { values = [7e7, 2e8], name = "E" }
[report]
figures = ["fit_space_x_i"]
reference = { grains.youngs_modulus = 2e8 }
[resources]
concurrent = 2
cores = 2
""")
        p = self.batch(s)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        out = os.path.join(self.dir, "runs", "studies", "seeds")
        rows = read_csv(os.path.join(out, "study.csv"))
        # seeds = 3: the base scene's seed (tiny.toml sets none: the schema's 12345) and the next two
        self.assertEqual([r["run"] for r in rows][:3], ["E=7e7,seed=12345", "E=7e7,seed=12346", "E=7e7,seed=12347"])
        md = text_of(os.path.join(out, "study.md"))
        self.assertIn("## Means over the seeds", md)
        for e, label in ((7e7, "7e7"), (2e8, "2e8")):
            xs = [load(os.path.join(out, f"E={label},seed={s_}", "summary.json"))["fit_space_x_i"] for s_ in (12345, 12346, 12347)]
            m = sum(xs) / 3
            sd = math.sqrt(sum((x - m) ** 2 for x in xs) / 2)
            half = 4.302652729911275 * sd / math.sqrt(3)  # t(0.975, 2)
            self.assertGreater(half, 0)  # the seeds give different samples
            line = next(ln for ln in md.splitlines() if ln.startswith(f"| {label} | 3 of 3 |"))
            self.assertIn(f"{m:.4g} ± {half:.2g}", line)
        self.assertIn("+0.00 % ± ", next(ln for ln in md.splitlines() if ln.startswith("| 2e8 | 3 of 3 |")))
        if HAVE_MPL:
            self.assertTrue(os.path.exists(os.path.join(out, "study.png")))

    def test_t_quantiles(self):
        # Tables of Student's t, 0.975 quantile: 12.706 (1), 4.303 (2), 2.776 (4), 2.228 (10), 2.042 (30)
        for dof, want in ((1, 12.7062), (2, 4.3027), (3, 3.1824), (4, 2.7764), (10, 2.2281), (30, 2.0423)):
            self.assertAlmostEqual(report.t975(dof), want, delta=1e-4, msg=dof)
        m, h, n = report.mean_interval([1.0, 2.0, 3.0])
        self.assertEqual((m, n), (2.0, 3))
        self.assertAlmostEqual(h, 4.302652729911275 / math.sqrt(3), places=9)

    def test_malformed_study_gets_one_error_line(self):
        cases = [
            ("[study]\nbase = \"@TINY@\"\n[vary]\ngrains.youngs_modlus = [7e7, 8e7]\n", 4,
             "key 'vary.grains.youngs_modlus': unknown scene key; did you mean 'grains.youngs_modulus'?"),
            ("[study]\nbase = \"@TINY@\"\n[vary]\ngrains.youngs_modulus = []\n", 4,
             "key 'vary.grains.youngs_modulus': is an empty list"),
            ("[study]\nbase = \"@TINY@\"\n[vary]\n\nrun.end_time = { from = 0.1, to = 0.02, step = 0.01 }\n", 5,
             "key 'vary.run.end_time.step': a step of 0.01 does not lead from 0.1 to 0.02"),
            ("[study]\nbase = \"@TINY@\"\n[vary]\nrun.end_time = [0.1]\n[resources]\nthreads = \"two\"\n", 6,
             "key 'resources.threads': must be an integer, not str"),
            ("[study]\nbase = \"@TINY@\"\n[vary]\nrun.end_time = [0.1, 0.2\n", 4, "TOML syntax: Unclosed array"),
            ("[study]\nbase = \"@TINY@\"\n[varry]\nrun.end_time = [0.1]\n", 3,
             "key 'varry': unknown section (allowed: study, set, vary, zip, case, report, resources, slurm); did you mean 'vary'?"),
            ("[study]\nbase = \"@TINY@\"\n[[zip]]\ngrains.youngs_modulus = [7e7, 8e7]\ndem.timestep = [1e-5]\n", 5,
             "key 'zip[1].dem.timestep': has 1 values where 'grains.youngs_modulus' has 2"),
            ("[study]\nbase = \"@TINY@\"\n[vary]\nrun.end_time = [0.01, 0.02]\n[report]\nreference = { run.end_time = 0.5 }\n", 6,
             "key 'report.reference': matches no run of the study"),
            ("[study]\nbase = \"@TINY@\"\n[vary]\nrun.end_time = [0.01, \"0.02\"]\n", 4,
             "key 'vary.run.end_time': mixes numbers and strings"),
            ("[study]\nbase = \"@TINY@\"\n[vary]\nrun.end_time = [-1.0, 0.02]\n", 4,
             "key 'vary.run.end_time': value -1 is out of range"),
        ]
        for i, (text, line, what) in enumerate(cases):
            s = self.study(f"bad{i}", text)
            p = self.batch(s, "--list")
            self.assertEqual(p.returncode, 2, f"case {i}: {p.stdout} {p.stderr}")
            err = p.stderr.strip().splitlines()
            self.assertEqual(len(err), 1, f"case {i}: {p.stderr}")
            self.assertTrue(err[0].startswith(f"hdz: error: {s}:{line}: "), f"case {i}: {err[0]}")
            self.assertIn(what, err[0], f"case {i}")
            self.assertFalse(os.path.exists(os.path.join(self.dir, "runs", "studies", f"bad{i}")), f"case {i}")

    def test_ranges_and_names(self):
        s = self.study("ranges", """
study = { base = "@TINY@" }
vary.grains.youngs_modulus = { from = 1e7, to = 1e9, num = 3, scale = "log", name = "E" }
vary.dem.sort_interval = { from = 20, to = 50, step = 15 }
vary."run.end_time" = { from = 0.01, to = 0.02, num = 2 }
""")
        p = self.batch(s, "--list")
        self.assertEqual(p.returncode, 0, p.stderr)
        names = re.findall(r"^\s+\d+  (\S+)  \[", p.stdout, re.M)
        want = [f"E={e},sort_interval={n},end_time={t}" for e in ("1e7", "1e8", "1e9") for n in (20, 35, 50)
                for t in ("0.01", "0.02")]
        self.assertEqual(names, want)
        self.assertIn("--set dem.sort_interval=35 --set run.end_time=0.02 --out", p.stdout)  # an integer stays one

    def test_cases_set_only_their_keys(self):
        s = self.study("cases", """
[study]
base = "@TINY@"
[vary]
run.end_time = [0.01]
[[case]]
name = "soft"
grains.youngs_modulus = 7e7
[[case]]
name = "stiff_short_step"
grains.youngs_modulus = 7e8
dem.timestep = 5e-6
[report]
figures = ["fit_space_x_i"]
reference = { case = "stiff_short_step" }
""")
        p = self.batch(s, "--list")
        self.assertEqual(p.returncode, 0, p.stderr)
        lines = p.stdout.splitlines()
        self.assertIn("end_time=0.01,soft  [pending]", lines[1])
        self.assertIn("--set run.end_time=0.01 --set grains.youngs_modulus=70000000.0 --out", lines[2])
        self.assertIn("--set grains.youngs_modulus=700000000.0 --set dem.timestep=5e-06 --out", lines[4])

    @unittest.skipUnless(shutil.which("mpirun"), "no mpirun")
    def test_mpi_ranks_share_the_runs(self):
        s = self.study("mpi", """
[study]
base = "@TINY@"
[vary]
grains.youngs_modulus = [7e7, 8e7, 9e7, 1e8]
[resources]
concurrent = 1
cores = 1
""")
        extra = ["--allow-run-as-root"] if os.geteuid() == 0 else []
        p = subprocess.run(["mpirun", *extra, "--oversubscribe", "-np", "2", sys.executable, BATCH, "--driver", DRIVER, s],
                           cwd=self.dir, capture_output=True, text=True, timeout=120)
        self.assertEqual(p.returncode, 0, p.stdout + p.stderr)
        self.assertEqual(p.stdout.count("(this rank: 2)"), 2, p.stdout)
        self.assertEqual(p.stdout.count("report: "), 1, p.stdout)  # rank 0 alone
        for n, e in enumerate(("7e7", "8e7", "9e7", "1e8")):
            d = self.run_dir("mpi", f"youngs_modulus={e}")
            self.assertEqual(load(os.path.join(d, "summary.json"))["status"], "completed")
            self.assertEqual(load(os.path.join(d, "batch_run.json"))["starts"], 1)
        self.assertEqual(len(read_csv(os.path.join(self.dir, "runs", "studies", "mpi", "study.csv"))), 4)

    def test_slurm_script(self):
        s = self.study("cluster", """
[study]
base = "@TINY@"
seeds = [1, 2]
[[zip]]
grains.youngs_modulus = [7e7, 7e8, 7e9]
dem.timestep = [1e-5, 3.2e-6, 1e-6]
[vary]
fluid.coupling_scheme = ["converged", "cfdem"]
[resources]
threads = 2
cores = 2
[slurm]
time = "02:00:00"
options = ["--mem=4G"]
""")
        p = self.batch(s, "--slurm")
        self.assertEqual(p.returncode, 0, p.stderr)
        out = os.path.join(self.dir, "runs", "studies", "cluster")
        script = os.path.join(out, "study.slurm")
        for f in (script, os.path.join(out, "study_collect.slurm")):
            b = subprocess.run(["bash", "-n", f], capture_output=True, text=True)
            self.assertEqual(b.returncode, 0, b.stderr)
        text = text_of(script)
        self.assertIn("#SBATCH --array=0-11\n", text)
        self.assertIn("#SBATCH --cpus-per-task=2\n", text)
        self.assertIn("#SBATCH --time=02:00:00\n", text)
        lst = subprocess.run([sys.executable, BATCH, "--driver", DRIVER, s, "--list"], cwd=self.dir,
                             capture_output=True, text=True)
        names = re.findall(r"^\s+\d+  (\S+)  \[", lst.stdout, re.M)
        self.assertEqual(len(names), 12)
        self.assertIn("coupling_scheme=cfdem,youngs_modulus=7e9,timestep=1e-6,seed=2", names)
        for n in names:
            self.assertIn(f"  {n}  # ", text)
        # The array maps each task id to its run, in order: run the script's array part in bash.
        prog = text.split("runs=(")[1].split(")\n")[0]
        for i in (0, 11):
            b = subprocess.run(["bash", "-c", f"runs=({prog}); echo ${{runs[{i}]}}"], capture_output=True, text=True)
            self.assertEqual(b.stdout.strip(), names[i])
        self.assertFalse(any(os.path.isdir(os.path.join(out, n)) for n in names), "--slurm ran something")

    def test_project_studies_validate(self):
        files = sorted(glob.glob(os.path.join(ROOT, "inputs", "studies", "*.toml")))
        self.assertGreaterEqual(len(files), 4)
        for f in files:
            p = self.batch(f, "--list", "--out", os.path.join(self.dir, os.path.basename(f)))
            self.assertEqual(p.returncode, 0, f"{f}: {p.stderr}")
            self.assertRegex(p.stdout, r"^study \S+: \d+ runs", f)


if __name__ == "__main__":
    args = sys.argv[1:]
    if "--driver" in args:
        i = args.index("--driver")
        DRIVER = os.path.abspath(args[i + 1])
        del args[i:i + 2]
    if not DRIVER or not os.access(DRIVER, os.X_OK):
        sys.exit("test_batch.py: give --driver BUILD/bin/hdz")
    unittest.main(argv=[sys.argv[0]] + args, verbosity=2)
