#!/usr/bin/python3
"""sweep_test.py — rcac-sweep as a user runs it, on a 2 × 2 grid of tiny state-SAC runs made by the real rcac-train:
interrupted by SIGINT while its cells run and started again, every cell completes with each run's train.csv unique
and in order; a finished grid started again runs nothing; a grid whose num_env_steps is not a multiple of
eval_every finishes and is not restarted; --status reads the index without running; --dry-run starts nothing and
lists the cells in the order they start (interrupted ones first); bad grid files are refused before anything
starts, naming the key, task, mode or value; rcac-compare reads the sweep folder as it is. The sweep's own logic
(exit status of a stop after a failed cell, a stop that arrives while a child is being started, a cell that ends
short of num_env_steps) runs against a stand-in binary that takes milliseconds. Run by ctest."""

import csv
import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import unittest

TOOLS = os.environ.get("RCAC_TOOLS_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..", "tools"))
SWEEP = os.path.join(TOOLS, "rcac-sweep")
PY = "/usr/bin/python3"

TINY = """tasks: [cartpole_swingup, reacher_easy]
modes: [state]
seeds: [1, 2]
num_env_steps: {steps}
set:
  hidden_dim: 32
  batch_size: 8
  replay_capacity: 1000
  init_steps: 40
  eval_every: 4000
  eval_episodes: 2
  checkpoint_every: 20
"""
CELLS = ["cartpole_swingup-state-s1", "cartpole_swingup-state-s2", "reacher_easy-state-s1", "reacher_easy-state-s2"]


# A stand-in for rcac-train, for rcac-sweep's own logic: what it does is FAKE_BEHAVIOUR's, in milliseconds.
FAKE = """#!/usr/bin/python3
import os, signal, sys, time
args = sys.argv[1:]
if "--print-config" in args:
    sys.exit(0)
def flag(name):
    return args[args.index(name) + 1] if name in args else None
run_dir, seed = flag("--run-dir") or flag("--resume"), flag("--seed")
os.makedirs(run_dir, exist_ok=True)
with open(os.path.join(run_dir, "config.yaml"), "w") as f:
    f.write("task: cartpole_swingup\\nmode: state\\nseed: %s\\neval_every: 4000\\n" % seed)
behaviour = os.environ.get("FAKE_BEHAVIOUR", "wait")
if behaviour == "fail-seed-1" and seed == "1":
    sys.exit(3)
if behaviour == "short":  # ends by itself with its last evaluation before num_env_steps
    with open(os.path.join(run_dir, "eval.csv"), "w") as f:
        f.write("env_steps,agent_steps,updates,mean,std,min,max\\n0,0,0,1,0,1,1\\n4000,500,500,2,0,2,2\\n")
    sys.exit(0)
stopped = []
signal.signal(signal.SIGINT, lambda *_: stopped.append(1))
open(os.path.join(run_dir, "ready"), "w").close()  # its stop handler is in place
deadline = time.monotonic() + 60
while not stopped and time.monotonic() < deadline:
    time.sleep(0.02)
if stopped:
    open(os.path.join(run_dir, "stopped"), "w").close()
sys.exit(0)
"""
FAKE_GRID = "tasks: [cartpole_swingup]\nmodes: [state]\nseeds: {seeds}\nnum_env_steps: 6000\n"

# rcac-sweep in this process with Popen delayed: SIGINT reaches the sweep after the child is forked (and ready),
# before Popen returns — before the sweep can have recorded the child.
LATE_STOP = """import os, signal, subprocess, sys, time
sys.path.insert(0, os.path.join(sys.argv[1], "analysis"))
import sweep
real = subprocess.Popen
class Late(real):
    def __init__(self, cmd, *a, **k):
        super().__init__(cmd, *a, **k)
        if "--print-config" not in cmd:
            ready = os.path.join(cmd[cmd.index("--run-dir") + 1], "ready")
            while not os.path.exists(ready):
                time.sleep(0.01)
            os.kill(os.getpid(), signal.SIGINT)
subprocess.Popen = Late
sys.argv = ["rcac-sweep"] + sys.argv[2:]
sys.exit(sweep.main())
"""


def read(path):
    with open(path) as f:
        return f.read()


def index(out):
    with open(os.path.join(out, "sweep.csv"), newline="") as f:
        return {r["cell"]: r for r in csv.DictReader(f)}


class Sweep(unittest.TestCase):
    def setUp(self):
        self.root = tempfile.mkdtemp(prefix="rcac_sweep_test_")
        self.out = os.path.join(self.root, "grid")

    def tearDown(self):
        shutil.rmtree(self.root)

    def grid(self, text, name="grid.yaml"):
        p = os.path.join(self.root, name)
        with open(p, "w") as f:
            f.write(text)
        return p

    def sweep(self, *args):
        return subprocess.run([PY, SWEEP, *args], capture_output=True, text=True, timeout=600)

    def wait_for_checkpoints(self, cells, n, timeout=120):
        """Until n of the cells' run directories hold a checkpoint file (or the timeout passes)."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if sum(os.path.isdir(os.path.join(self.out, c)) and
                   any(f.endswith(".rcac") for f in os.listdir(os.path.join(self.out, c))) for c in cells) >= n:
                return
            time.sleep(0.05)

    def test_an_interrupted_grid_resumes_to_completion_and_a_finished_one_does_nothing(self):
        g = self.grid(TINY.format(steps=40000))
        p = subprocess.Popen([PY, SWEEP, g, "--out", self.out, "--jobs", "2"], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True)
        self.wait_for_checkpoints(CELLS, 2)  # interrupt once both running cells have checkpointed
        # A second sweep on the same folder while this one runs is refused (it could restart a live cell).
        r = self.sweep(g, "--out", self.out)
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("another rcac-sweep is running", r.stderr)
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=120)
        self.assertEqual(p.returncode, 0, out)
        self.assertIn("stopped by SIGINT", out)
        states = {c: r["state"] for c, r in index(self.out).items()}
        self.assertEqual(sorted(states), CELLS)
        self.assertNotIn("running", states.values(), states)
        self.assertTrue(any(s != "done" for s in states.values()), f"nothing was left to resume: {states}")
        for c, s in states.items():
            if s == "interrupted":
                log = read(os.path.join(self.out, c, "train.log"))
                self.assertIn("checkpoint (stop)", log, c)

        r = self.sweep(g, "--out", self.out, "--jobs", "2")
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        rows = index(self.out)
        for c in CELLS:
            self.assertEqual(rows[c]["state"], "done", rows[c])
            self.assertGreaterEqual(int(rows[c]["env_steps"]), 40000)  # a resumed run ends at an episode boundary
            with open(os.path.join(self.out, c, "train.csv"), newline="") as f:
                updates = [int(row["update"]) for row in csv.DictReader(f)]
            self.assertTrue(updates, c)
            self.assertEqual(updates, sorted(set(updates)), f"{c}: train.csv rows repeated or out of order")
        resumed = [c for c, s in states.items() if s == "interrupted"]
        for c in resumed:
            self.assertIn("resumed from", read(os.path.join(self.out, c, "train.log")), c)

        stamps = {c: os.path.getmtime(os.path.join(self.out, c, "train.log")) for c in CELLS}
        r = self.sweep(g, "--out", self.out)
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("nothing to run", r.stdout)
        self.assertEqual(stamps, {c: os.path.getmtime(os.path.join(self.out, c, "train.log")) for c in CELLS})

        r = self.sweep(g, "--out", self.out, "--status")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("4 done", r.stdout)
        for c in CELLS:
            self.assertIn(c, r.stdout)

        # rcac-compare takes the sweep folder as it is: two tasks, one mode, two seeds each.
        r = subprocess.run([PY, os.path.join(TOOLS, "rcac-compare"), self.out, "--json"], capture_output=True,
                           text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        table = json.loads(r.stdout)
        for task in ("cartpole_swingup", "reacher_easy"):
            self.assertEqual(table[task]["state"]["seeds"], [1, 2])

        # --export copies the small result files of every cell, never a checkpoint, and the copy reads the same.
        dest = os.path.join(self.out + "-export", "grid")
        r = self.sweep(g, "--out", self.out, "--export", dest)
        self.assertEqual(r.returncode, 0, r.stderr)
        for c in CELLS:
            self.assertEqual(sorted(os.listdir(os.path.join(dest, c))), ["config.yaml", "eval.csv", "train.csv"], c)
            with open(os.path.join(dest, c, "eval.csv")) as a, open(os.path.join(self.out, c, "eval.csv")) as b:
                self.assertEqual(a.read(), b.read())
        with open(os.path.join(dest, "sweep.csv")) as f:  # the copy's index names the folders beside it
            exported = list(csv.DictReader(f))
        self.assertEqual(sorted(r["cell"] for r in exported), sorted(CELLS))
        for r in exported:
            self.assertEqual(r["run_dir"], r["cell"])
            self.assertEqual(r["state"], "done")
        r = subprocess.run([PY, os.path.join(TOOLS, "rcac-compare"), dest, "--json"], capture_output=True, text=True)
        self.assertEqual(json.loads(r.stdout), table)
        shutil.rmtree(self.out + "-export")

    def test_a_grid_whose_length_is_not_a_multiple_of_eval_every_finishes_and_is_not_restarted(self):
        # 6 000 env steps, eval_every 4 000: the run's last evaluation is its end at 6 000, not the one at 4 000.
        g = self.grid(TINY.format(steps=6000).replace("tasks: [cartpole_swingup, reacher_easy]",
                                                      "tasks: [cartpole_swingup]").replace("seeds: [1, 2]",
                                                                                           "seeds: [1]"))
        # --jobs 2 for one cell: one thread (two OpenMP threads of a tiny run only contend for the cores).
        r = subprocess.run([PY, SWEEP, g, "--out", self.out, "--jobs", "2"], capture_output=True, text=True,
                           timeout=300)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        cell = "cartpole_swingup-state-s1"
        self.assertEqual(index(self.out)[cell]["state"], "done")
        with open(os.path.join(self.out, cell, "eval.csv"), newline="") as f:
            self.assertGreaterEqual(int(list(csv.DictReader(f))[-1]["env_steps"]), 6000)
        with open(os.path.join(self.out, "logs", cell + ".out")) as f:
            self.assertEqual(f.read().count("$ "), 1, "the cell was started more than once")
        stamp = os.path.getmtime(os.path.join(self.out, cell, "train.log"))
        r = subprocess.run([PY, SWEEP, g, "--out", self.out, "--jobs", "2"], capture_output=True, text=True,
                           timeout=60)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("nothing to run", r.stdout)
        self.assertEqual(stamp, os.path.getmtime(os.path.join(self.out, cell, "train.log")))

    def fake_bin(self):
        d = os.path.join(self.root, "bin")
        os.makedirs(d, exist_ok=True)
        path = os.path.join(d, "rcac-train")
        with open(path, "w") as f:
            f.write(FAKE)
        os.chmod(path, 0o755)
        return d

    def fake_env(self, behaviour):
        return dict(os.environ, RCAC_BIN_DIR=self.fake_bin(), FAKE_BEHAVIOUR=behaviour)

    def test_a_stop_after_a_failed_cell_exits_non_zero(self):
        g = self.grid(FAKE_GRID.format(seeds="[1, 2]"))
        p = subprocess.Popen([PY, SWEEP, g, "--out", self.out, "--jobs", "2"], stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, env=self.fake_env("fail-seed-1"))
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if os.path.exists(os.path.join(self.out, "cartpole_swingup-state-s2", "ready")) and \
                    os.path.exists(os.path.join(self.out, "sweep.csv")) and \
                    index(self.out).get("cartpole_swingup-state-s1", {}).get("state") == "failed":
                break
            time.sleep(0.05)
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=30)
        self.assertIn("cell cartpole_swingup-state-s1 failed (exit 3)", out)
        self.assertIn("stopped by SIGINT", out)
        self.assertEqual(p.returncode, 1, out)
        self.assertTrue(os.path.exists(os.path.join(self.out, "cartpole_swingup-state-s2", "stopped")))
        self.assertEqual(index(self.out)["cartpole_swingup-state-s2"]["state"], "interrupted")

    def test_a_stop_that_arrives_while_a_child_is_started_is_not_lost(self):
        g = self.grid(FAKE_GRID.format(seeds="[1]"))
        r = subprocess.run([PY, "-c", LATE_STOP, TOOLS, g, "--out", self.out], capture_output=True, text=True,
                           timeout=30, env=self.fake_env("wait"))
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertIn("stopped by SIGINT", r.stdout)
        self.assertTrue(os.path.exists(os.path.join(self.out, "cartpole_swingup-state-s1", "stopped")),
                        "the child never heard the stop")

    def test_a_cell_that_ends_short_of_its_length_fails_once_instead_of_restarting_forever(self):
        g = self.grid(FAKE_GRID.format(seeds="[1]"))
        r = subprocess.run([PY, SWEEP, g, "--out", self.out], capture_output=True, text=True, timeout=30,
                           env=self.fake_env("short"))
        self.assertEqual(r.returncode, 1, r.stdout + r.stderr)
        self.assertIn("short of num_env_steps 6,000", r.stdout)
        self.assertEqual(index(self.out)["cartpole_swingup-state-s1"]["state"], "failed")
        with open(os.path.join(self.out, "logs", "cartpole_swingup-state-s1.out")) as f:
            self.assertEqual(f.read().count("$ "), 1)

    def test_a_cell_run_by_another_process_is_left_to_it_and_resumed_once_it_stops(self):
        # rcac-train started by hand on one cell's folder (as a Slurm task would): the sweep runs the other cell,
        # leaves that one to its holder (named), --status shows it running, and once it stops the sweep resumes it.
        g = self.grid(TINY.format(steps=40000).replace("tasks: [cartpole_swingup, reacher_easy]",
                                                        "tasks: [cartpole_swingup]"))
        cell = os.path.join(self.out, "cartpole_swingup-state-s1")
        os.makedirs(self.out)
        r = self.sweep(g, "--out", self.out, "--dry-run")
        line = next(x for x in r.stdout.splitlines() if x.startswith("cartpole_swingup-state-s1"))
        cmd = line.split(None, 2)[2].split()
        cmd[cmd.index("threads=2") if "threads=2" in cmd else cmd.index("--quiet")] = (
            "threads=1" if "threads=2" in cmd else "--quiet")
        env = dict(os.environ, OMP_NUM_THREADS="1")
        holder = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, env=env)
        try:
            self.wait_for_checkpoints(["cartpole_swingup-state-s1"], 1)
            holder.send_signal(signal.SIGSTOP)  # paused, it holds the folder but makes no progress meanwhile
            # --status and --export read the folders themselves: no sweep has written a sweep.csv here yet.
            r = self.sweep(g, "--out", self.out, "--status")
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertRegex(r.stdout, r"cartpole_swingup-state-s1 +\S+ +running")
            self.assertIn(f"pid {holder.pid} on host", r.stdout)
            dest = os.path.join(self.root, "export")
            r = self.sweep(g, "--out", self.out, "--export", dest)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertEqual(index(dest)["cartpole_swingup-state-s1"]["state"], "running")
            self.assertTrue(os.path.exists(os.path.join(dest, "cartpole_swingup-state-s1", "train.csv")))
            r = self.sweep(g, "--out", self.out, "--jobs", "1")
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
            self.assertIn(f"cartpole_swingup-state-s1 is run by another process (pid {holder.pid} on host", r.stdout)
            self.assertEqual(index(self.out)["cartpole_swingup-state-s2"]["state"], "done")
            self.assertEqual(index(self.out)["cartpole_swingup-state-s1"]["state"], "running")
            self.assertEqual(read(os.path.join(cell, "train.log")).count("resumed from"), 0)
            self.assertIsNone(holder.poll(), "the holder was stopped")
        finally:
            holder.send_signal(signal.SIGCONT)
            holder.send_signal(signal.SIGINT)
            holder.wait(timeout=60)
        r = self.sweep(g, "--out", self.out)
        self.assertEqual(r.returncode, 0, r.stdout + r.stderr)
        self.assertEqual(index(self.out)["cartpole_swingup-state-s1"]["state"], "done")
        self.assertEqual(read(os.path.join(cell, "train.log")).count("resumed from"), 1)

    def test_an_unstarted_folder_is_emptied_under_its_lock_and_never_while_held(self):
        import fcntl
        import sys
        sys.path.insert(0, os.path.join(TOOLS, "analysis"))
        import grid_cells
        d = os.path.join(self.root, "cell")
        os.makedirs(os.path.join(d, "sub"))
        for name in ("train.log", "config.yaml", "sub/x"):
            open(os.path.join(d, name), "w").close()
        with open(os.path.join(d, "run.lock"), "w") as held:
            fcntl.flock(held, fcntl.LOCK_EX)  # a process that has just taken the folder
            self.assertFalse(grid_cells.clear_unstarted(d))
            self.assertEqual(sorted(os.listdir(d)), ["config.yaml", "run.lock", "sub", "train.log"])
            self.assertEqual(grid_cells.folder_holder(d), "a process starting up")
        inode = os.stat(os.path.join(d, "run.lock")).st_ino
        self.assertTrue(grid_cells.clear_unstarted(d))
        self.assertEqual(os.listdir(d), ["run.lock"])  # the lock file itself stays, the same file
        self.assertEqual(os.stat(os.path.join(d, "run.lock")).st_ino, inode)
        self.assertIsNone(grid_cells.folder_holder(d))

    def test_slurm_time_limits_parse_in_every_form_sbatch_takes(self):
        import sys
        sys.path.insert(0, os.path.join(TOOLS, "analysis"))
        import slurm
        for spec, secs in (("30", 1800), ("5:30", 330), ("01:02:03", 3723), ("2-0", 172800), ("0-0:03", 180),
                           ("1-02:03", 93780), ("1-02:03:04", 93784), ("UNLIMITED", 0), ("infinite", 0)):
            self.assertEqual(slurm.seconds(spec), secs, spec)
        for bad in ("", "1:2:3:4", "x", "1-2:3:4:5", "-5", "1h"):
            self.assertIsNone(slurm.seconds(bad), bad)
        self.assertEqual(slurm.warning_seconds("UNLIMITED"), slurm.LEAVE)
        self.assertEqual(slurm.warning_seconds("0-0:03"), 90)

    def test_dry_run_and_status_start_nothing(self):
        g = self.grid(TINY.format(steps=4000))
        r = self.sweep(g, "--out", self.out, "--dry-run")
        self.assertEqual(r.returncode, 0, r.stderr)
        for c in CELLS:
            self.assertIn(c, r.stdout)
        self.assertIn("--task reacher_easy --mode state --seed 2", r.stdout)
        self.assertFalse(os.path.exists(self.out))
        r = self.sweep(g, "--out", self.out, "--status")
        self.assertEqual(r.returncode, 2)
        self.assertIn("holds no sweep", r.stderr)

    def test_a_continued_grid_resumes_its_interrupted_cells_before_it_starts_new_ones(self):
        # Seed 2 alone, stopped by SIGINT once it has checkpointed; then the grid of seeds 1 and 2 on the same folder.
        cartpole = TINY.format(steps=40000).replace("tasks: [cartpole_swingup, reacher_easy]",
                                                    "tasks: [cartpole_swingup]")
        one = self.grid(cartpole.replace("seeds: [1, 2]", "seeds: [2]"), "s2.yaml")
        p = subprocess.Popen([PY, SWEEP, one, "--out", self.out], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True)
        self.wait_for_checkpoints(["cartpole_swingup-state-s2"], 1)
        p.send_signal(signal.SIGINT)
        out, _ = p.communicate(timeout=120)
        self.assertEqual(p.returncode, 0, out)
        self.assertEqual(index(self.out)["cartpole_swingup-state-s2"]["state"], "interrupted")

        both = self.grid(cartpole, "both.yaml")
        r = self.sweep(both, "--out", self.out, "--dry-run")
        self.assertEqual(r.returncode, 0, r.stderr)
        lines = [l.split()[:2] for l in r.stdout.splitlines() if l.startswith("cartpole_swingup-")]
        self.assertEqual(lines, [["cartpole_swingup-state-s2", "interrupted"],
                                 ["cartpole_swingup-state-s1", "pending"]], r.stdout)

    def test_a_changed_grid_is_refused_naming_each_cell_and_key(self):
        # Two cells as the grid started them: their folders' config.yaml as rcac-train resolves it.
        train = os.path.join(os.environ.get("RCAC_BIN_DIR", os.path.join(TOOLS, "..", "build", "release", "tools")),
                             "rcac-train")
        g = self.grid(TINY.format(steps=4000))
        for task, seed in (("cartpole_swingup", 1), ("reacher_easy", 2)):
            d = os.path.join(self.out, f"{task}-state-s{seed}")
            os.makedirs(d)
            sets = [a for k, v in (("hidden_dim", 32), ("batch_size", 8), ("replay_capacity", 1000),
                                   ("init_steps", 40), ("eval_every", 4000), ("eval_episodes", 2),
                                   ("checkpoint_every", 20)) for a in ("--set", f"{k}={v}")]
            r = subprocess.run([train, "--task", task, "--mode", "state", "--seed", str(seed), "--run-dir", d,
                                *sets, "--print-config"], capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stderr)
            with open(os.path.join(d, "config.yaml"), "w") as f:
                f.write(r.stdout)
        # The same grid, and the same grid longer (num_env_steps is the grid's length, not the cells' content).
        self.assertEqual(self.sweep(g, "--out", self.out, "--dry-run").returncode, 0)
        longer = self.grid(TINY.format(steps=8000), "longer.yaml")
        self.assertEqual(self.sweep(longer, "--out", self.out, "--dry-run").returncode, 0)
        # init_steps changed and a key added: refused, each started cell named with the key that differs.
        changed = self.grid(TINY.format(steps=4000).replace("init_steps: 40", "init_steps: 100") +
                            "  p_curious: 0.5\n", "changed.yaml")
        for extra in ((), ("--dry-run",)):
            r = self.sweep(changed, "--out", self.out, *extra)
            self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
            self.assertIn("cartpole_swingup-state-s1: init_steps: the grid gives 100, the cell ran 40; p_curious: "
                          "the grid gives 0.5, the cell ran 0.2", r.stderr)
            self.assertIn("reacher_easy-state-s2: init_steps", r.stderr)
            self.assertNotIn("cartpole_swingup-state-s2", r.stderr)  # not started: nothing to differ from
            self.assertIn("another folder (--out DIR)", r.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.out, "logs")), "nothing was started")
        # A key removed from the grid (the cell ran 40, the grid now gives the default 1 000) and a grid without
        # `set` at all are changes too; so is another runner than the one that made the cell.
        removed = self.grid(TINY.format(steps=20000).replace("  init_steps: 40\n", ""), "removed.yaml")
        r = self.sweep(removed, "--out", self.out, "--dry-run")
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("cartpole_swingup-state-s1: init_steps: the grid gives 1000, the cell ran 40", r.stderr)
        bare = self.grid("tasks: [cartpole_swingup]\nmodes: [state]\nseeds: [1]\nnum_env_steps: 20000\n",
                         "bare.yaml")
        r = self.sweep(bare, "--out", self.out, "--dry-run")
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("hidden_dim: the grid gives 1024, the cell ran 32", r.stderr)
        open(os.path.join(self.out, "cartpole_swingup-state-s1", "train.log"), "w").close()
        launch = self.grid(TINY.format(steps=4000) + "runner: launch\n", "launch.yaml")
        r = self.sweep(launch, "--out", self.out, "--dry-run")
        self.assertEqual(r.returncode, 2, r.stdout + r.stderr)
        self.assertIn("runner: the grid gives launch, the cell was run by rcac-train", r.stderr)

    def test_bad_grid_files_are_refused_naming_what_is_wrong(self):
        cases = [
            (TINY.format(steps=4000) + "sedes: [3]\n", "unknown key 'sedes'"),
            (TINY.format(steps=4000).replace("reacher_easy", "walker_walk"), "unknown task 'walker_walk'"),
            (TINY.format(steps=4000).replace("[state]", "[state, curl]"), "unknown mode 'curl'"),
            (TINY.format(steps=4000).replace("hidden_dim", "hiden_dim"), "hiden_dim"),
            (TINY.format(steps=4000).replace("batch_size: 8", "batch_size: -8"), "batch_size"),
            (TINY.format(steps=4000).replace("num_env_steps: 4000", "num_env_steps: lots"), "num_env_steps"),
            ("tasks: cartpole_swingup\n", "'tasks' must be a non-empty list"),
            # 40 init steps × action repeat 8 = 320 env steps of warm-up: a grid of 300 would never train.
            (TINY.format(steps=300), "num_env_steps 300 does not pass the warm-up"),
        ]
        for i, (text, expect) in enumerate(cases):
            g = self.grid(text, f"bad{i}.yaml")
            r = self.sweep(g, "--out", self.out)
            self.assertEqual(r.returncode, 2, f"{expect}: {r.stdout}{r.stderr}")
            self.assertIn(expect, r.stderr)
            self.assertFalse(os.path.exists(self.out), f"{expect}: the sweep folder was created")


if __name__ == "__main__":
    unittest.main(verbosity=2)
