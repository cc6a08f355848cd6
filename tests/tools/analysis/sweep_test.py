#!/usr/bin/python3
"""sweep_test.py — rcac-sweep as a user runs it, on a 2 × 2 grid of tiny state-SAC runs made by the real rcac-train:
interrupted by SIGINT while its cells run and started again, every cell completes with each run's train.csv unique
and in order; a finished grid started again runs nothing; --status reads the index without running; --dry-run
starts nothing and lists the cells in the order they start (interrupted ones first); bad grid files are refused
before anything starts, naming the key, task, mode or value; rcac-compare reads the sweep folder as it is. Run by
ctest."""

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
        self.assertIn("no sweep.csv", r.stderr)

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

    def test_bad_grid_files_are_refused_naming_what_is_wrong(self):
        cases = [
            (TINY.format(steps=4000) + "sedes: [3]\n", "unknown key 'sedes'"),
            (TINY.format(steps=4000).replace("reacher_easy", "walker_walk"), "unknown task 'walker_walk'"),
            (TINY.format(steps=4000).replace("[state]", "[state, curl]"), "unknown mode 'curl'"),
            (TINY.format(steps=4000).replace("hidden_dim", "hiden_dim"), "hiden_dim"),
            (TINY.format(steps=4000).replace("batch_size: 8", "batch_size: -8"), "batch_size"),
            (TINY.format(steps=4000).replace("num_env_steps: 4000", "num_env_steps: lots"), "num_env_steps"),
            ("tasks: cartpole_swingup\n", "'tasks' must be a non-empty list"),
        ]
        for i, (text, expect) in enumerate(cases):
            g = self.grid(text, f"bad{i}.yaml")
            r = self.sweep(g, "--out", self.out)
            self.assertEqual(r.returncode, 2, f"{expect}: {r.stdout}{r.stderr}")
            self.assertIn(expect, r.stderr)
            self.assertFalse(os.path.exists(self.out), f"{expect}: the sweep folder was created")


if __name__ == "__main__":
    unittest.main(verbosity=2)
