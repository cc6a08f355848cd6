"""slurm_test.py — rcac-sweep --slurm against a real Slurm on this machine (tools/slurm-local.sh: munged, slurmctld
and slurmd started for the test, stopped after it). A 2 × 2 state grid, its folder's path holding a space, submitted
as one job array finishes every cell with the same eval.csv as the local runner (one thread each), and --export
right after it (no --status first) copies every cell as done; a cancelled task (scancel) stops cleanly and the next
--slurm resumes its cell; a second --slurm with SBATCH_JOB_NAME set, and a local sweep on the same folder, leave a
running task's cell alone (one process per cell); a real time limit (--time, Slurm's own warning) stops the cell
cleanly, requeues it and, started at once each time, it finishes; a task that fails, or whose node lacks the
build's instructions, shows failed with its log; a held task shows held and is submitted again; a task killed
outright shows as Slurm's completion records say; --status with the controller unreachable shows the folders;
a cell over two ranks; a bad grid is refused before anything is submitted; slurm-local.sh stop leaves no job's
process behind and start begins clean. Holds a lock so two of these never run two Slurms at once (ctest -j).
Exits 77 (ctest: skipped) where Slurm or munge is not installed. Never touches a Slurm it did not start (its own
daemons, ports 16817/16818, state in a temporary folder). Run by ctest."""

import csv
import fcntl
import signal
import os
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

TOOLS = os.environ.get("RCAC_TOOLS_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..", "tools"))
SWEEP = os.path.join(TOOLS, "rcac-sweep")
NEEDED = ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "scancel", "scontrol")
SEARCH = os.environ.get("PATH", "") + ":/usr/sbin:/sbin"  # Debian puts the daemons there
MISSING = [t for t in NEEDED if not shutil.which(t, path=SEARCH)]

GRID = """tasks: [{tasks}]
modes: [state]
seeds: [{seeds}]
num_env_steps: {steps}
set:
  hidden_dim: 32
  batch_size: 8
  init_steps: 100
  eval_every: 1000
  eval_episodes: 2
  checkpoint_every: {ckpt}
"""


def run(args, env, timeout=120):
    return subprocess.run(args, capture_output=True, text=True, env=env, timeout=timeout)


def start_slurm(path):
    r = subprocess.run([os.path.join(TOOLS, "slurm-local.sh"), "start", path], capture_output=True, text=True,
                       timeout=180)
    if r.returncode != 0:
        subprocess.run([os.path.join(TOOLS, "slurm-local.sh"), "stop", path], capture_output=True)
        raise RuntimeError(f"slurm-local.sh start failed:\n{r.stdout}\n{r.stderr}")
    return dict(os.environ, SLURM_CONF=os.path.join(path, "slurm.conf"), OMPI_ALLOW_RUN_AS_ROOT="1",
                OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")


def stop_slurm(path, env):
    subprocess.run(["scancel", "--user", str(os.getuid())], env=env, capture_output=True)
    t0 = time.monotonic()  # the cancelled tasks stop (their checkpoints) before the daemons go
    while time.monotonic() - t0 < 60:
        q = subprocess.run(["squeue", "-h", "-o", "%i"], env=env, capture_output=True, text=True)
        if q.returncode != 0 or not q.stdout.strip():
            break
        time.sleep(0.5)
    subprocess.run([os.path.join(TOOLS, "slurm-local.sh"), "stop", path], capture_output=True, timeout=180)


def read(path):
    with open(path) as f:
        return f.read()


def processes_naming(text):
    """The pids whose command line holds text (this test's own process left out)."""
    found = []
    for pid in os.listdir("/proc"):
        if not pid.isdigit() or int(pid) == os.getpid():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                if text.encode() in f.read():
                    found.append(int(pid))
        except OSError:
            pass
    return found


class SlurmCase(unittest.TestCase):
    """One Slurm for the class, started in setUpClass, stopped in tearDownClass; helpers."""

    @classmethod
    def setUpClass(cls):
        cls.lock = open(os.path.join(tempfile.gettempdir(), "rcac-slurm-test.lock"), "w")
        fcntl.flock(cls.lock, fcntl.LOCK_EX)  # one Slurm at a time on this machine
        cls.root = tempfile.mkdtemp(prefix="rcac-slurm-")
        cls.slurm = os.path.join(cls.root, "slurm")
        try:
            cls.env = start_slurm(cls.slurm)
        except BaseException:  # tearDownClass does not run after a failed setUpClass: let the next class go on
            shutil.rmtree(cls.root, ignore_errors=True)
            fcntl.flock(cls.lock, fcntl.LOCK_UN)
            cls.lock.close()
            raise

    @classmethod
    def tearDownClass(cls):
        try:
            stop_slurm(cls.slurm, cls.env)
        finally:
            shutil.rmtree(cls.root, ignore_errors=True)
            fcntl.flock(cls.lock, fcntl.LOCK_UN)
            cls.lock.close()

    def tearDown(self):
        # Whatever a test left in the queue (a failure midway) is cancelled, so that no test sees another's jobs.
        run(["scancel", "--user", str(os.getuid())], self.env)
        self.wait(self.queue_empty, 90)

    def grid(self, name, tasks="cartpole_swingup", seeds="1", steps=2000, ckpt=1000, big=False):
        path = os.path.join(self.root, name + ".yaml")
        text = GRID.format(tasks=tasks, seeds=seeds, steps=steps, ckpt=ckpt)
        if big:  # about 6 s per 10 000 env steps on one core
            text = text.replace("hidden_dim: 32", "hidden_dim: 256").replace("batch_size: 8", "batch_size: 64")
        with open(path, "w") as f:
            f.write(text)
        return path

    def sweep(self, *args, env=None, timeout=120):
        return run([sys.executable, SWEEP, *args], env or self.env, timeout)

    def submit(self, g, out, *extra, env=None):
        r = self.sweep(g, "--out", out, "--slurm", *extra, env=env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("submitted job array", r.stdout)
        n = max(int(f[6:-4]) for f in os.listdir(os.path.join(out, "slurm")) if f.endswith(".job"))
        with open(os.path.join(out, "slurm", f"array-{n}.job")) as f:
            return f.read().strip()

    def queue_empty(self):
        r = run(["squeue", "-h", "-o", "%i"], self.env)
        return r.returncode == 0 and not r.stdout.strip()

    def squeue(self, job, fmt="%T"):
        return run(["squeue", "-h", "-r", "-j", job, "-o", fmt], self.env).stdout.strip()

    def wait(self, what, seconds=180):
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            if what():
                return True
            time.sleep(0.5)
        return False

    def wait_for_checkpoint(self, cell, seconds=120):
        return self.wait(lambda: os.path.isdir(cell) and any(n.endswith(".rcac") for n in os.listdir(cell)), seconds)

    def status(self, grid, out, env=None):
        r = self.sweep(grid, "--out", out, "--status", env=env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        # The header, one line per cell, the counts, then notes: the cells' lines only.
        lines = [x for x in r.stdout.splitlines()[1:] if x.split() and "-s" in x.split()[0]]
        return {line.split()[0]: (line.split()[2], " ".join(line.split()[4:])) for line in lines}, r.stdout

    def slurm_story(self, task, log):
        """What Slurm says of a task, for a failure's message: its record, its log, the controller's last lines."""
        parts = [run(["scontrol", "show", "job", task], self.env).stdout]
        for path in (log, os.path.join(self.slurm, "log", "slurmctld.log")):
            if os.path.exists(path):
                parts.append(f"--- {path} (end)\n" + read(path)[-4000:])
        return "\n".join(parts)

    def states(self, grid, out, env=None):
        return {c: v[0] for c, v in self.status(grid, out, env)[0].items()}


@unittest.skipIf(MISSING, f"Slurm is not installed here (missing {', '.join(MISSING)}; tools/setup.sh installs it)")
class SlurmSweep(SlurmCase):
    def test_a_grid_runs_as_a_job_array_with_the_local_runners_results(self):
        g = self.grid("grid", tasks="cartpole_swingup, reacher_easy", seeds="1, 2")
        out = os.path.join(self.root, "array out")  # a space in the path
        job = self.submit(g, out, "--cpus-per-task", "1", "--max-running", "2")
        with open(os.path.join(out, "slurm", "array-1.sh")) as f:
            text = f.read()
        self.assertIn("#SBATCH --array=0-3%2", text)
        self.assertIn("ArrayTaskThrottle=2", run(["scontrol", "show", "job", job], self.env).stdout)
        self.assertIn("#SBATCH --cpus-per-task=1", text)
        self.assertNotIn("--nodes", text)
        self.assertTrue(self.wait(self.queue_empty), "the array did not finish")
        # --export right after the array, with no --status before it: every cell exported as done.
        dest = os.path.join(self.root, "exported")
        r = self.sweep(g, "--out", out, "--export", dest)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(os.path.join(dest, "sweep.csv")) as f:
            exported = {row["cell"]: row["state"] for row in csv.DictReader(f)}
        self.assertEqual(set(exported.values()), {"done"}, exported)
        self.assertEqual(len(exported), 4)
        self.status(g, out)
        with open(os.path.join(out, "sweep.csv")) as f:  # --status writes the index (the path holds a space)
            states = {row["cell"]: row["state"] for row in csv.DictReader(f)}
        self.assertEqual(set(states.values()), {"done"}, states)
        # The same cells through the local runner (one thread each): the same evaluations, bit for bit.
        local = os.path.join(self.root, "local")
        r = self.sweep(g, "--out", local, "--jobs", str(os.cpu_count() or 1), timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for cell in states:
            with open(os.path.join(out, cell, "eval.csv")) as a, open(os.path.join(local, cell, "eval.csv")) as b:
                self.assertEqual(a.read(), b.read(), cell)
            with open(os.path.join(dest, cell, "eval.csv")) as a, open(os.path.join(out, cell, "eval.csv")) as b:
                self.assertEqual(a.read(), b.read(), cell)
        r = self.sweep(g, "--out", out, "--slurm")  # submitted again: nothing to do
        self.assertIn("nothing to submit", r.stdout)

    def test_a_running_cell_is_trained_by_one_process_and_a_cancelled_one_resumes_when_submitted_again(self):
        g = self.grid("cancel", steps=50000000, ckpt=50)
        out = os.path.join(self.root, "cancel")
        cell = os.path.join(out, "cartpole_swingup-state-s1")
        job = self.submit(g, out)
        self.assertTrue(self.wait_for_checkpoint(cell), "no checkpoint")
        # A second --slurm while it runs skips it, even with the job renamed by the user's shell: matched by job id.
        r = self.sweep(g, "--out", out, "--slurm", env=dict(self.env, SBATCH_JOB_NAME="renamed"))
        self.assertNotIn("warning", r.stdout)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("running in Slurm", r.stdout)
        self.assertIn("nothing to submit", r.stdout)
        # A local sweep on the same folder leaves the cell to the task that holds it.
        r = self.sweep(g, "--out", out)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("cartpole_swingup-state-s1 is run by another process", r.stdout)
        # And the task's own check: the same script submitted again by hand while the first task runs (as a user
        # might), whose task finds the cell's folder held and leaves it be.
        r = run(["sbatch", "--parsable", "--array=0", f"--output={os.path.join(self.root, 'dup-%A_%a.out')}",
                 os.path.join(out, "slurm", "array-1.sh")], self.env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        dup = r.stdout.strip().split(";")[0]
        self.assertTrue(self.wait(lambda: not self.squeue(dup), 120), "the duplicate task did not end")
        with open(os.path.join(self.root, f"dup-{dup}_0.out")) as f:
            self.assertIn("this task leaves it to that process", f.read())
        with open(os.path.join(cell, "train.log")) as f:
            log = f.read()
        self.assertEqual(log.count("resumed from"), 0, log[-2000:])
        self.assertEqual(self.squeue(job + "_0"), "RUNNING")
        run(["scancel", job], self.env)
        self.assertTrue(self.wait(self.queue_empty, 90), "scancel did not end the task")
        with open(os.path.join(cell, "train.log")) as f:
            self.assertIn("checkpoint (stop)", f.read())
        self.assertEqual(self.states(g, out)["cartpole_swingup-state-s1"], "interrupted")
        r = self.sweep(g, "--out", out, "--slurm", "--cpus-per-task", "2")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("warning: cartpole_swingup-state-s1 resumes with the 1 thread(s) it started with", r.stdout)
        with open(os.path.join(out, "slurm", "array-2.job")) as f:
            job2 = f.read().strip()

        def resumed():
            with open(os.path.join(cell, "train.log")) as f:
                return "resumed from" in f.read()
        self.assertTrue(self.wait(resumed, 60))
        run(["scancel", job2], self.env)
        self.assertTrue(self.wait(self.queue_empty, 90))

    def test_a_real_time_limit_stops_the_cell_cleanly_requeues_it_and_it_resumes(self):
        # --time 3 minutes: Slurm itself warns the task 90 s before its limit (up to a minute earlier), the cell
        # stops with its checkpoint and the task requeues itself; Slurm 22.05 holds a requeued task back for 121 s,
        # so the test starts it at once (scontrol update StartTime=now, its exit status checked) and sees the cell
        # resume from its stop checkpoint. The cell is far longer than the test: it is cancelled after that.
        g = self.grid("limit", steps=50000000, ckpt=50, big=True)
        out = os.path.join(self.root, "limit")
        cell = os.path.join(out, "cartpole_swingup-state-s1")
        # SBATCH_* variables in the user's shell do not override the submission's own options.
        job = self.submit(g, out, "--time", "0-0:03", env=dict(self.env, SBATCH_TIMELIMIT="1", SBATCH_SIGNAL="B:USR1@5"))
        task = job + "_0"
        self.assertEqual(self.squeue(task, "%l"), "3:00")
        with open(os.path.join(out, "slurm", "array-1.sh")) as f:
            script = f.read()
        self.assertIn("#SBATCH --signal=B:USR1@90", script)
        self.assertIn("#SBATCH --requeue", script)
        self.assertIn("#SBATCH --time=0-0:03", script)
        log = os.path.join(out, "slurm", "logs", task + ".out")

        def requeued():
            return os.path.exists(log) and "before the time limit; requeueing" in read(log) \
                and self.squeue(task) == "PENDING"
        self.assertTrue(self.wait(requeued, 200), "Slurm's warning did not stop and requeue the cell")
        with open(os.path.join(cell, "train.log")) as f:
            stop = [x for x in f.read().splitlines() if "checkpoint (stop)" in x]
        self.assertEqual(len(stop), 1)
        # Slurm sets the requeue's hold as the old run completes, perhaps after a first update: the start time is
        # set to now whenever the task still waits. Resumed well inside the 121-s hold, it was started at once.
        # Not sooner than 2 s after the requeue: slurmd refuses a job whose credential was made in the second its
        # old one was revoked ("Job credential revoked", the task FAILED) -- the race the hold exists to avoid.
        time.sleep(3)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 100 and "resumed from" not in read(os.path.join(cell, "train.log")):
            if self.squeue(task).startswith("PENDING"):
                r = run(["scontrol", "update", f"jobid={task}", "StartTime=now"], self.env)
                self.assertTrue(r.returncode == 0 or not self.squeue(task).startswith("PENDING"), r.stdout + r.stderr)
            time.sleep(1)
        self.assertIn("resumed from", read(os.path.join(cell, "train.log"))[-3000:],
                      "the requeued task did not start at once\n" + self.slurm_story(task, log))
        self.assertEqual(self.squeue(task), "RUNNING")
        stopped_at = stop[0].split("ckpt-")[1].split(".rcac")[0]
        with open(os.path.join(cell, "train.log")) as f:
            self.assertIn(f"ckpt-{stopped_at}.rcac (update {int(stopped_at)}", f.read())
        with open(log) as f:
            self.assertNotIn("DUE TO TIME LIMIT", f.read())  # Slurm's warning stopped it, never the limit itself
        run(["scancel", job], self.env)
        self.assertTrue(self.wait(self.queue_empty, 90))

    def test_a_failed_task_and_a_node_without_the_builds_instructions_show_failed_with_the_log(self):
        real = os.environ["RCAC_BIN_DIR"]
        bins = {}
        for kind in ("crash", "cpu"):
            d = os.path.join(self.root, "bin-" + kind)
            os.makedirs(d)
            for b in ("rcac-train", "rcac-launch", "rcac-cpu-check"):
                os.symlink(os.path.join(real, b), os.path.join(d, b))
            bins[kind] = d
        os.remove(os.path.join(bins["crash"], "rcac-train"))
        with open(os.path.join(bins["crash"], "rcac-train"), "w") as f:  # validates grids; crashes when it trains
            f.write(f"#!/bin/sh\ncase \"$*\" in *--print-config*) exec {real}/rcac-train \"$@\";; esac\n"
                    "echo 'rcac-train: simulated crash' >&2\nexit 1\n")
        os.chmod(os.path.join(bins["crash"], "rcac-train"), 0o755)
        with open(os.path.join(bins["cpu"], "cpu-needs.txt"), "w") as f:
            f.write("build: -march=future on nowhere\nneeds: avx2 avx512_imaginary\n")
        g = self.grid("fails")
        for kind, words in (("crash", ["exit 1"]), ("cpu", ["lacks avx512_imaginary", "-march=future"])):
            out = os.path.join(self.root, "fails-" + kind)
            job = self.submit(g, out, env=dict(self.env, RCAC_BIN_DIR=bins[kind]))
            self.assertTrue(self.wait(self.queue_empty, 120))
            (state, detail), = self.status(g, out)[0].values()
            self.assertEqual(state, "failed", kind)
            log = os.path.join(out, "slurm", "logs", f"{job}_0.out")
            self.assertIn(log, detail)
            for w in words:
                self.assertIn(w, detail)
            with open(log) as f:
                text = f.read()
            self.assertIn("simulated crash" if kind == "crash" else "lacks avx512_imaginary", text)
            self.assertFalse(os.path.exists(os.path.join(out, "cartpole_swingup-state-s1", "train.log")), kind)
        # A submission sbatch refuses leaves the failure records as they were.
        r = self.sweep(g, "--out", out, "--slurm", "--sbatch-arg=--partition=no-such-partition")
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("sbatch refused", r.stderr)
        self.assertEqual(self.states(g, out)["cartpole_swingup-state-s1"], "failed")
        # A local sweep that moves the cell on afterwards (here stopped midway) makes that record stale: the cell
        # shows as its folder says, in --status and --export.
        longer = self.grid("fails-longer", steps=50000000, ckpt=50)
        p = subprocess.Popen([sys.executable, SWEEP, longer, "--out", out], stdout=subprocess.DEVNULL,
                             stderr=subprocess.STDOUT, env=self.env)
        self.assertTrue(self.wait_for_checkpoint(os.path.join(out, "cartpole_swingup-state-s1")))
        p.send_signal(signal.SIGINT)
        self.assertEqual(p.wait(timeout=120), 0)
        self.assertEqual(self.states(longer, out)["cartpole_swingup-state-s1"], "interrupted")
        r = self.sweep(longer, "--out", out, "--export", os.path.join(self.root, "fails-export"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(os.path.join(self.root, "fails-export", "sweep.csv")) as f:
            row = next(csv.DictReader(f))
        self.assertEqual(row["state"], "interrupted")
        self.assertRegex(row["last_eval"], r"^[-0-9.]+@[0-9]+$")  # the evaluation, not a task's detail

    def test_a_users_hold_is_left_alone_and_slurms_own_hold_is_cancelled_and_resubmitted(self):
        g = self.grid("held")
        out = os.path.join(self.root, "held")
        job = self.submit(g, out, "--sbatch-arg=--hold")  # a user's hold (JobHeldUser)
        states, text = self.status(g, out)
        self.assertEqual(states["cartpole_swingup-state-s1"][0], "held", text)
        self.assertIn("JobHeldUser", states["cartpole_swingup-state-s1"][1])
        r = self.sweep(g, "--out", out, "--slurm")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn(f"is held (JobHeldUser): not submitted again; release it (scontrol release {job}_0)", r.stdout)
        self.assertFalse(os.path.exists(os.path.join(out, "slurm", "array-2.sh")))
        run(["scontrol", "release", job], self.env)
        self.assertTrue(self.wait(lambda: not self.squeue(job), 120))
        self.assertEqual(self.states(g, out)["cartpole_swingup-state-s1"], "done")
        # Slurm's own hold (a task requeued held, as after a failed launch: SPECIAL_EXIT) would wait forever: the
        # next --slurm cancels it and submits the cell again, which resumes it.
        g = self.grid("held2", steps=50000000, ckpt=50)
        out = os.path.join(self.root, "held2")
        cell = os.path.join(out, "cartpole_swingup-state-s1")
        job = self.submit(g, out)
        self.assertTrue(self.wait_for_checkpoint(cell), "no checkpoint")
        r = run(["scontrol", "requeuehold", "State=SpecialExit", job + "_0"], self.env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertTrue(self.wait(lambda: self.squeue(job + "_0") == "SPECIAL_EXIT", 90))
        states, text = self.status(g, out)
        self.assertEqual(states["cartpole_swingup-state-s1"][0], "held", text)
        r = self.sweep(g, "--out", out, "--slurm")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn(f"task {job}_0 is held by Slurm", r.stdout)
        self.assertIn("cancelled there and submitted again", r.stdout)
        self.assertIn("submitted job array", r.stdout)
        self.assertTrue(self.wait(lambda: "resumed from" in read(os.path.join(cell, "train.log")), 90))

    def test_a_task_killed_outright_shows_as_slurms_records_say_and_leaves_no_run_behind(self):
        g = self.grid("killed", steps=50000000, ckpt=50)
        out = os.path.join(self.root, "killed")
        cell = os.path.join(out, "cartpole_swingup-state-s1")
        job = self.submit(g, out)
        self.assertTrue(self.wait_for_checkpoint(cell), "no checkpoint")
        tasks = processes_naming(os.path.join(out, "slurm", "array-1.cells"))
        self.assertTrue(tasks)
        for pid in tasks:
            os.kill(pid, signal.SIGKILL)  # the task's rcac-sweep: it records nothing
        self.assertTrue(self.wait(self.queue_empty, 60))
        self.assertTrue(self.wait(lambda: not processes_naming(cell), 60), "rcac-train went on without its task")
        with open(os.path.join(cell, "train.log")) as f:
            self.assertIn("checkpoint (stop)", f.read())  # it stopped cleanly when its parent died
        (state, detail), = self.status(g, out)[0].values()
        self.assertEqual(state, "failed")
        self.assertIn(f"task {job}_0 ended FAILED", detail)

    def test_status_with_the_controller_unreachable_shows_the_cell_folders(self):
        g = self.grid("unreachable")
        out = os.path.join(self.root, "unreachable")
        self.submit(g, out)
        self.assertTrue(self.wait(self.queue_empty, 120))
        broken = os.path.join(self.root, "broken.conf")
        with open(os.path.join(self.slurm, "slurm.conf")) as f, open(broken, "w") as b:
            b.write(f.read().replace("SlurmctldPort=16817", "SlurmctldPort=16999"))
        env = dict(self.env, SLURM_CONF=broken)
        states, text = self.status(g, out, env=env)
        self.assertEqual(states["cartpole_swingup-state-s1"][0], "done", text)
        self.assertIn("the Slurm queue is unknown", text)
        r = self.sweep(g, "--out", out, "--slurm", env=env)  # submitting needs the queue: refused
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("squeue failed", r.stderr)

    def test_a_cell_over_two_ranks_runs_one_rank_per_node_by_default(self):
        g = self.grid("ranks")
        out = os.path.join(self.root, "ranks")
        # This Slurm has one node: the default (one rank per node) is overridden by --sbatch-arg, which comes last.
        self.submit(g, out, "--ranks", "2", "--sbatch-arg=--nodes=1", "--sbatch-arg=--ntasks-per-node=2")
        with open(os.path.join(out, "slurm", "array-1.sh")) as f:
            script = f.read()
        self.assertIn("#SBATCH --nodes=2", script)
        self.assertIn("#SBATCH --ntasks-per-node=1", script)
        self.assertTrue(self.wait(self.queue_empty, 180))
        self.assertEqual(self.states(g, out)["cartpole_swingup-state-s1"], "done")
        self.assertTrue(os.path.isdir(os.path.join(out, "cartpole_swingup-state-s1", "rank-1")))

    def test_a_bad_grid_is_refused_before_anything_is_submitted(self):
        path = os.path.join(self.root, "bad.yaml")
        with open(path, "w") as f:
            f.write(GRID.format(tasks="cartpole_swingup", seeds="1", steps=2000, ckpt=1000) + "  critic_lrr: 0.1\n")
        out = os.path.join(self.root, "bad")
        r = self.sweep(path, "--out", out, "--slurm")
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("critic_lrr", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "slurm")))


@unittest.skipIf(MISSING, f"Slurm is not installed here (missing {', '.join(MISSING)}; tools/setup.sh installs it)")
class SlurmLocalScript(SlurmCase):
    def test_stop_leaves_no_process_of_a_running_job_and_start_begins_clean(self):
        g = self.grid("stop", steps=50000000, ckpt=50)
        out = os.path.join(self.root, "stop")
        cell = os.path.join(out, "cartpole_swingup-state-s1")
        self.submit(g, out)
        self.assertTrue(self.wait_for_checkpoint(cell), "no checkpoint")
        r = run([os.path.join(TOOLS, "slurm-local.sh"), "stop", self.slurm], dict(os.environ), timeout=180)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(processes_naming(cell), [], "a job's process outlived slurm-local.sh stop")
        self.assertEqual(processes_naming(os.path.join(out, "slurm")), [])
        type(self).env = start_slurm(self.slurm)  # again: no job of the first start reloaded, the node idle
        self.assertTrue(self.queue_empty())
        r = run(["sinfo", "-h", "-o", "%t"], self.env)
        self.assertEqual(r.stdout.strip(), "idle")
        # The fresh Slurm numbers jobs from 1 again: another folder's new job gets the id this folder recorded. It is
        # not this folder's (its script differs): --status does not show it, --slurm neither skips nor cancels it.
        with open(os.path.join(out, "slurm", "array-1.job")) as f:
            old = f.read().strip()
        other = os.path.join(self.root, "other")
        new = self.submit(self.grid("other"), other, "--sbatch-arg=--hold")
        self.assertEqual(new, old)
        states, text = self.status(g, out)
        self.assertEqual(states["cartpole_swingup-state-s1"][0], "interrupted", text)
        r = self.sweep(g, "--out", out, "--slurm")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertNotIn("held", r.stdout)
        self.assertIn("submitted job array", r.stdout)
        self.assertIn("PENDING", self.squeue(new + "_0"))  # the other folder's task is still there


if __name__ == "__main__":
    if MISSING:
        print(f"skipped: Slurm is not installed here (missing {', '.join(MISSING)}; tools/setup.sh installs it)")
        sys.exit(77)  # ctest's SKIP_RETURN_CODE
    unittest.main(verbosity=2)
