"""slurm_test.py — rcac-sweep --slurm against a real Slurm on this machine (tools/slurm-local.sh: munged, slurmctld
and slurmd started for the test, stopped after it): a 2 × 2 state grid submitted as one job array finishes every
cell with the same eval.csv as the local runner (bit-identical: one thread each); --status during and after;
a cancelled task (scancel) stops cleanly and the next --slurm resumes its cell; a task warned of its time limit
(the --signal the script asks for, sent by the test) stops cleanly, is requeued and finishes; a grid with a bad key is refused before anything is submitted. Holds a lock
so two of these never run two Slurms at once (ctest -j). Skips, saying so, where Slurm or munge is not installed.
Never touches a Slurm it did not start (its own daemons, ports 16817/16818, state in a temporary folder). Run by
ctest."""

import fcntl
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


@unittest.skipIf(MISSING, f"Slurm is not installed here (missing {', '.join(MISSING)}; tools/setup.sh installs it)")
class SlurmSweep(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.lock = open(os.path.join(tempfile.gettempdir(), "rcac-slurm-test.lock"), "w")
        fcntl.flock(cls.lock, fcntl.LOCK_EX)  # one Slurm at a time on this machine
        cls.root = tempfile.mkdtemp(prefix="rcac-slurm-")
        cls.slurm = os.path.join(cls.root, "slurm")
        r = subprocess.run([os.path.join(TOOLS, "slurm-local.sh"), "start", cls.slurm], capture_output=True, text=True,
                           timeout=120)
        if r.returncode != 0:
            subprocess.run([os.path.join(TOOLS, "slurm-local.sh"), "stop", cls.slurm], capture_output=True)
            raise RuntimeError(f"slurm-local.sh start failed:\n{r.stdout}\n{r.stderr}")
        cls.env = dict(os.environ, SLURM_CONF=os.path.join(cls.slurm, "slurm.conf"))

    @classmethod
    def tearDownClass(cls):
        subprocess.run(["scancel", "--user", str(os.getuid())], env=cls.env, capture_output=True)
        t0 = time.monotonic()  # the cancelled tasks stop (their checkpoints) before the daemons go
        while time.monotonic() - t0 < 60:
            q = subprocess.run(["squeue", "-h", "-o", "%i"], env=cls.env, capture_output=True, text=True)
            if q.returncode != 0 or not q.stdout.strip():
                break
            time.sleep(0.5)
        subprocess.run([os.path.join(TOOLS, "slurm-local.sh"), "stop", cls.slurm], capture_output=True, timeout=120)
        shutil.rmtree(cls.root, ignore_errors=True)
        fcntl.flock(cls.lock, fcntl.LOCK_UN)
        cls.lock.close()

    def grid(self, name, tasks="cartpole_swingup", seeds="1", steps=2000, ckpt=1000):
        path = os.path.join(self.root, name + ".yaml")
        with open(path, "w") as f:
            f.write(GRID.format(tasks=tasks, seeds=seeds, steps=steps, ckpt=ckpt))
        return path

    def queue_empty(self):
        r = run(["squeue", "-h", "-o", "%i"], self.env)
        return r.returncode == 0 and not r.stdout.strip()

    def wait(self, what, seconds=180):
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds:
            if what():
                return True
            time.sleep(0.5)
        return False

    def status(self, grid, out):
        r = run([sys.executable, SWEEP, grid, "--out", out, "--status"], self.env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        # The header, one line per cell, then the counts ("2 queued, 2 running"): only the cells' lines.
        lines = r.stdout.splitlines()[1:-1]
        return {line.split()[0]: line.split()[2] for line in lines if len(line.split()) > 2}

    def test_a_grid_runs_as_a_job_array_with_the_local_runners_results(self):
        g = self.grid("grid", tasks="cartpole_swingup, reacher_easy", seeds="1, 2")
        out = os.path.join(self.root, "array")
        r = run([sys.executable, SWEEP, g, "--out", out, "--slurm", "--cpus-per-task", "1"], self.env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("submitted job array", r.stdout)
        script = os.path.join(out, "slurm", "array-1.sh")
        self.assertTrue(os.path.exists(script))
        with open(script) as f:
            text = f.read()
        self.assertIn("#SBATCH --array=0-3", text)
        self.assertIn("#SBATCH --cpus-per-task=1", text)
        # During: every cell is queued, running or done, none pending outside Slurm.
        states = self.status(g, out)
        self.assertEqual(len(states), 4, states)
        self.assertTrue(set(states.values()) <= {"queued", "running", "done"}, states)
        self.assertTrue(self.wait(self.queue_empty), "the array did not finish")
        states = self.status(g, out)
        self.assertEqual(set(states.values()), {"done"}, states)
        # The same cells through the local runner (one thread each): the same evaluations, bit for bit.
        local = os.path.join(self.root, "local")
        r = run([sys.executable, SWEEP, g, "--out", local, "--jobs", str(os.cpu_count() or 1)], self.env,
                timeout=300)  # one thread per cell, as each array task has
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        for cell in states:
            with open(os.path.join(out, cell, "eval.csv")) as a, open(os.path.join(local, cell, "eval.csv")) as b:
                self.assertEqual(a.read(), b.read(), cell)
        # Submitted again: nothing to do.
        r = run([sys.executable, SWEEP, g, "--out", out, "--slurm"], self.env)
        self.assertIn("nothing to submit", r.stdout)

    def test_a_cancelled_task_resumes_its_cell_when_submitted_again(self):
        g = self.grid("cancel", steps=40000, ckpt=50)
        out = os.path.join(self.root, "cancel")
        cell = os.path.join(out, "cartpole_swingup-state-s1")
        r = run([sys.executable, SWEEP, g, "--out", out, "--slurm"], self.env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(os.path.join(out, "slurm", "array-1.job")) as f:
            job = f.read().strip()
        self.assertTrue(self.wait(lambda: any(n.endswith(".rcac") for n in os.listdir(cell)) if os.path.isdir(cell)
                                  else False, 120), "no checkpoint")
        # A second --slurm while it runs skips it.
        r = run([sys.executable, SWEEP, g, "--out", out, "--slurm"], self.env)
        self.assertIn("in Slurm", r.stdout)
        self.assertIn("nothing to submit", r.stdout)
        run(["scancel", job], self.env)
        self.assertTrue(self.wait(self.queue_empty, 90), "scancel did not end the task")
        with open(os.path.join(cell, "train.log")) as f:
            log = f.read()
        self.assertIn("checkpoint (stop)", log)
        self.assertEqual(self.status(g, out)["cartpole_swingup-state-s1"], "interrupted")
        r = run([sys.executable, SWEEP, g, "--out", out, "--slurm"], self.env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        def resumed():
            with open(os.path.join(cell, "train.log")) as f:
                return "resumed from" in f.read()
        self.assertTrue(self.wait(resumed, 60))
        with open(os.path.join(out, "slurm", "array-2.job")) as f:
            run(["scancel", f.read().strip()], self.env)
        self.assertTrue(self.wait(self.queue_empty, 90))

    def test_a_task_warned_of_its_time_limit_stops_cleanly_is_requeued_and_finishes(self):
        # Slurm 22.05 sends the --signal warning up to a minute early and holds a requeued job for 121 s, so a real
        # time limit short enough for a test would warn a task as it starts. The test sends the same warning itself
        # (scancel --signal=USR1 --batch: what --signal=B:USR1@W sends) and lets the requeued task start at once.
        g = self.grid("limit", steps=40000, ckpt=50)
        with open(g) as f:
            text = f.read().replace("hidden_dim: 32", "hidden_dim: 256").replace("batch_size: 8", "batch_size: 64")
        with open(g, "w") as f:
            f.write(text)
        out = os.path.join(self.root, "limit")
        cell = os.path.join(out, "cartpole_swingup-state-s1")
        r = run([sys.executable, SWEEP, g, "--out", out, "--slurm", "--time", "00:20:00"], self.env)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        with open(os.path.join(out, "slurm", "array-1.sh")) as f:
            script = f.read()
        self.assertIn("#SBATCH --signal=B:USR1@120", script)
        self.assertIn("#SBATCH --requeue", script)
        self.assertIn("#SBATCH --time=00:20:00", script)
        with open(os.path.join(out, "slurm", "array-1.job")) as f:
            task = f.read().strip() + "_0"
        self.assertTrue(self.wait(lambda: os.path.isdir(cell) and any(n.endswith(".rcac") for n in os.listdir(cell)),
                                  120), "no checkpoint")
        run(["scancel", "--signal=USR1", "--batch", task], self.env)
        def requeued():
            q = run(["squeue", "-h", "-j", task, "-o", "%T"], self.env)
            return "PENDING" in q.stdout
        self.assertTrue(self.wait(requeued, 60), "the task was not requeued")
        run(["scontrol", "update", f"jobid={task}", "begintime=now"], self.env)
        self.assertTrue(self.wait(self.queue_empty, 300), "the requeued task did not finish")
        states = self.status(g, out)
        self.assertEqual(states["cartpole_swingup-state-s1"], "done", states)
        with open(os.path.join(out, "slurm", "logs", task + ".out")) as f:
            self.assertIn("before the time limit; requeueing", f.read())
        with open(os.path.join(cell, "train.log")) as f:
            log = f.read()
        self.assertIn("checkpoint (stop)", log)
        self.assertIn("resumed from", log)

    def test_a_bad_grid_is_refused_before_anything_is_submitted(self):
        path = os.path.join(self.root, "bad.yaml")
        with open(path, "w") as f:
            f.write(GRID.format(tasks="cartpole_swingup", seeds="1", steps=2000, ckpt=1000) + "  critic_lrr: 0.1\n")
        out = os.path.join(self.root, "bad")
        r = run([sys.executable, SWEEP, path, "--out", out, "--slurm"], self.env)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("critic_lrr", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(out, "slurm")))


if __name__ == "__main__":
    unittest.main(verbosity=2)
