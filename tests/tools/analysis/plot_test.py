#!/usr/bin/python3
"""plot_test.py — rcac-plot and rcac-compare on small generated runs: runs with known curves (numbers worked by
hand), misaligned evaluation steps snapped to the grid, a real tiny run made by rcac-train, the gallery grid of
files as rcac-inspect --frames writes them, and clear errors for folders that hold no run. Run by ctest."""

import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

TOOLS = os.environ.get("RCAC_TOOLS_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..", "tools"))
TRAIN = os.environ.get("RCAC_TRAIN_BIN", "")
PY = "/usr/bin/python3"


def make_run(root, name, task, mode, seed, steps, means, eval_every=1000):
    d = os.path.join(root, name)
    os.makedirs(d)
    with open(os.path.join(d, "config.yaml"), "w") as f:
        f.write(f"# a generated run\ntask: {task}\nmode: {mode}   # rcac | sac_ae | state\nseed: {seed}\n"
                f"eval_every: {eval_every}             # env steps\n")
    with open(os.path.join(d, "eval.csv"), "w") as f:
        f.write("env_steps,agent_steps,updates,mean,std,min,max,return_0\n")
        for s, m in zip(steps, means):
            f.write(f"{s},{s // 8},{s // 8},{m},0,{m},{m},{m}\n")
    return d


def run(args):
    return subprocess.run([PY] + args, capture_output=True, text=True)


class PlotAndCompare(unittest.TestCase):
    def setUp(self):
        self.root = tempfile.mkdtemp(prefix="rcac_plot_test_")
        # cartpole: rcac seeds (0,100,200) and (0,200,400) — the second evaluated a few steps late, as launched
        # runs do; sac_ae seeds (0,50,100) twice. reacher: one sac_ae seed.
        make_run(self.root, "c-rcac-1", "cartpole_swingup", "rcac", 1, [0, 1000, 2000], [0, 100, 200])
        make_run(self.root, "c-rcac-2", "cartpole_swingup", "rcac", 2, [0, 1004, 2008], [0, 200, 400])
        make_run(self.root, "c-sac-1", "cartpole_swingup", "sac_ae", 1, [0, 1000, 2000], [0, 50, 100])
        make_run(self.root, "c-sac-2", "cartpole_swingup", "sac_ae", 2, [0, 1000, 2000], [0, 50, 100])
        make_run(self.root, "r-sac-1", "reacher_easy", "sac_ae", 1, [0, 1000], [5, 15])

    def tearDown(self):
        shutil.rmtree(self.root)

    def compare(self, *extra):
        r = run([os.path.join(TOOLS, "rcac-compare"), self.root, "--json", *extra])
        self.assertEqual(r.returncode, 0, r.stderr)
        return json.loads(r.stdout)

    def test_the_table_holds_the_numbers_of_the_csvs(self):
        t = self.compare("--threshold", "150")
        rc, sa = t["cartpole_swingup"]["rcac"], t["cartpole_swingup"]["sac_ae"]
        self.assertEqual(rc["seeds"], [1, 2])
        self.assertEqual(rc["final_env_steps"], 2000)
        self.assertAlmostEqual(rc["final_mean"], 300.0)   # (200 + 400) / 2
        self.assertAlmostEqual(rc["final_std"], 100.0)    # population std of 200, 400
        self.assertAlmostEqual(rc["best_mean"], 300.0)
        self.assertAlmostEqual(rc["auc"], 150.0)          # mean curve 0, 150, 300: area 300 000 over 2 000 steps
        self.assertEqual(rc["steps_to_threshold"], 1000)  # the mean curve reaches 150 at 1 000
        self.assertAlmostEqual(sa["final_mean"], 100.0)
        self.assertAlmostEqual(sa["final_std"], 0.0)
        self.assertAlmostEqual(sa["auc"], 50.0)
        self.assertIsNone(sa["steps_to_threshold"])       # never reaches 150
        self.assertAlmostEqual(t["reacher_easy"]["sac_ae"]["final_mean"], 15.0)
        # the default threshold: 0.8 × the task's best final mean (0.8 × 300 = 240 → rcac at 2 000)
        d = self.compare()
        self.assertAlmostEqual(d["cartpole_swingup"]["rcac"]["threshold"], 240.0)
        self.assertEqual(d["cartpole_swingup"]["rcac"]["steps_to_threshold"], 2000)

    def test_the_text_table_has_one_row_per_mode(self):
        r = run([os.path.join(TOOLS, "rcac-compare"), self.root])
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertIn("| rcac | 2 | 2,000 | 300.0 | 100.0 | 300.0 (2,000) | 150.0 |", r.stdout)
        self.assertIn("| sac_ae | 2 | 2,000 | 100.0 | 0.0 |", r.stdout)
        self.assertIn("reacher_easy", r.stdout)

    def test_the_plot_has_one_panel_per_task_and_a_band_over_seeds(self):
        out = os.path.join(self.root, "fig.png")
        ref = os.path.join(self.root, "ref.csv")
        with open(ref, "w") as f:
            f.write("task,mode,env_steps,return,label\ncartpole_swingup,rcac,2000,350,RCAC paper\n")
        summ = os.path.join(self.root, "fig.json")
        r = run([os.path.join(TOOLS, "rcac-plot"), self.root, "-o", out, "--reference", ref, "--summary", summ])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(out, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        with open(summ) as f:
            s = json.load(f)
        self.assertEqual(s["axes"], ["cartpole_swingup", "reacher_easy"])  # the figure's real panels
        cart = s["panels"][0]
        self.assertEqual([x["mode"] for x in cart["series"]], ["rcac", "sac_ae"])
        rc = cart["series"][0]
        self.assertEqual(rc["env_steps"], [0, 1000, 2000])
        self.assertEqual(rc["mean"], [0, 150, 300])
        self.assertEqual(rc["std"], [0, 50, 100])
        self.assertEqual(cart["reference"][0]["return"], 350)

    def test_a_train_csv_metric_by_another_config_key(self):
        # Two runs of one mode that differ in `precision`; their critic_loss rows worked by hand.
        root = os.path.join(self.root, "by")
        for name, precision, losses in (("a", "fp32", [4.0, 2.0, 1.0]), ("b", "bf16", [4.5, 2.5, 0.5])):
            d = make_run(root, name, "cartpole_swingup", "rcac", 1, [0, 1000], [10, 20])
            with open(os.path.join(d, "config.yaml"), "a") as f:
                f.write(f"precision: {precision}  # fp32 | bf16\n")
            with open(os.path.join(d, "train.csv"), "w") as f:
                f.write("update,env_steps,agent_steps,critic_loss,rcure_mean\n")
                for k, v in enumerate(losses):
                    f.write(f"{100 * (k + 1)},{8000 + 800 * k},{1000 + 100 * k},{v},0.01\n")
        out, summ = os.path.join(self.root, "by.png"), os.path.join(self.root, "by.json")
        r = run([os.path.join(TOOLS, "rcac-plot"), root, "--by", "precision", "--metric", "critic_loss", "-o", out,
                 "--summary", summ])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(summ) as f:
            series = json.load(f)["panels"][0]["series"]
        self.assertEqual([x["precision"] for x in series], ["bf16", "fp32"])
        self.assertEqual(series[0]["env_steps"], [8000, 8800, 9600])
        self.assertEqual(series[0]["mean"], [4.5, 2.5, 0.5])
        self.assertEqual(series[1]["mean"], [4.0, 2.0, 1.0])
        r = run([os.path.join(TOOLS, "rcac-plot"), root, "--metric", "critic_los", "-o", out])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("no column 'critic_los'", r.stderr)
        r = run([os.path.join(TOOLS, "rcac-plot"), root, "--by", "precisio", "-o", out])
        self.assertIn("no 'precisio' key", r.stderr)

    def test_the_diagnostics_are_plotted_and_compared_per_mode(self):
        # diagnostics.csv rows worked by hand: coverage of rcac seeds (0.1, 0.3) and (0.2, 0.5), sac_ae (0.1, 0.2).
        root = os.path.join(self.root, "diag")
        head = ("env_steps,agent_steps,updates,transitions,coverage,coverage_task,coverage_cure,probe_error,"
                "rcure_random,rcure_task,rcure_cure,n_random,n_task,n_cure\n")
        for name, mode, seed, cov, probe in (("r1", "rcac", 1, [0.1, 0.3], [0.05, 0.01]),
                                             ("r2", "rcac", 2, [0.2, 0.5], [0.05, 0.03]),
                                             ("s1", "sac_ae", 1, [0.1, 0.2], [0.05, 0.04])):
            d = make_run(root, name, "cartpole_swingup", mode, seed, [0, 1000], [10, 20])
            with open(os.path.join(d, "diagnostics.csv"), "w") as f:
                f.write(head)
                for k in range(2):
                    f.write(f"{1000 * k},{125 * k},{125 * k},{125 * k},{cov[k]},{cov[k] / 2},{cov[k] / 4},"
                            f"{probe[k]},0.3,0.1,0.2,1,2,{0 if mode == 'sac_ae' else 3}\n")
        out, summ = os.path.join(self.root, "cov.png"), os.path.join(self.root, "cov.json")
        r = run([os.path.join(TOOLS, "rcac-plot"), root, "--metric", "coverage", "-o", out, "--summary", summ])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(summ) as f:
            series = {x["mode"]: x for x in json.load(f)["panels"][0]["series"]}
        self.assertEqual(series["rcac"]["env_steps"], [0, 1000])
        self.assertEqual([round(v, 6) for v in series["rcac"]["mean"]], [0.15, 0.4])
        self.assertEqual(series["sac_ae"]["mean"], [0.1, 0.2])
        # π_cure's coverage: no line for sac_ae, which sampled no π_cure transition.
        r = run([os.path.join(TOOLS, "rcac-plot"), root, "--metric", "coverage_cure", "-o", out, "--summary", summ])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(summ) as f:
            self.assertEqual([x["mode"] for x in json.load(f)["panels"][0]["series"]], ["rcac"])
        t = self.compare_at(root)["cartpole_swingup"]
        self.assertAlmostEqual(t["rcac"]["diagnostics"]["coverage"], 0.4)
        self.assertAlmostEqual(t["rcac"]["diagnostics"]["coverage_cure"], 0.1)
        self.assertAlmostEqual(t["rcac"]["diagnostics"]["probe_error"], 0.02)
        self.assertAlmostEqual(t["sac_ae"]["diagnostics"]["rcure_task"], 0.1)
        r = run([os.path.join(TOOLS, "rcac-compare"), root])
        self.assertIn("| rcac | 1,000 | 0.400 | 0.200 | 0.100 | 0.02000 |", r.stdout)
        # sac_ae sampled no π_cure transition: its π_cure columns are empty, not 0.
        self.assertIn("| sac_ae | 1,000 | 0.200 | 0.100 | — | 0.04000 | 0.10000 | — | 0.30000 |", r.stdout)
        self.assertIsNone(t["sac_ae"]["diagnostics"]["rcure_cure"])
        # --at compares the modes at one point: at 0 env steps every diagnostic is the first row's.
        r = run([os.path.join(TOOLS, "rcac-compare"), root, "--at", "500", "--json"])
        self.assertEqual(r.returncode, 0, r.stderr)
        t0 = json.loads(r.stdout)["cartpole_swingup"]
        self.assertEqual(t0["rcac"]["final_env_steps"], 0)
        self.assertAlmostEqual(t0["rcac"]["final_mean"], 10)
        self.assertAlmostEqual(t0["rcac"]["diagnostics"]["coverage"], 0.15)
        # A run without diagnostics.csv (state runs) is named.
        os.remove(os.path.join(root, "s1", "diagnostics.csv"))
        r = run([os.path.join(TOOLS, "rcac-plot"), root, "--metric", "probe_error", "-o", out])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("no diagnostics.csv", r.stderr)

    def test_folders_without_runs_are_refused_clearly(self):
        empty = os.path.join(self.root, "empty")
        os.makedirs(empty)
        r = run([os.path.join(TOOLS, "rcac-plot"), empty])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("holds no rcac run", r.stderr)
        r = run([os.path.join(TOOLS, "rcac-compare"), os.path.join(self.root, "nope")])
        self.assertIn("no such run directory", r.stderr)

    def test_the_gallery_grid_is_drawn_from_inspect_frames(self):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.image as mpimg
        import numpy as np
        d = os.path.join(self.root, "frames")
        os.makedirs(d)
        with open(os.path.join(d, "gallery.csv"), "w") as f:
            f.write("row,rank,lane,index,r_cure,update\n0,0,0,10,0.01,40\n1,1,1,20,0.05,40\n")
        for row in range(2):
            for kind in ("frame", "reconstruction"):
                mpimg.imsave(os.path.join(d, f"item-{row}-{kind}.png"), np.full((8, 8, 3), 0.5 * row))
        out = os.path.join(self.root, "gallery.png")
        summ = os.path.join(self.root, "gallery.json")
        r = run([os.path.join(TOOLS, "rcac-plot"), "--gallery", d, "-o", out, "--summary", summ])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(summ) as f:
            s = json.load(f)
        self.assertEqual(s["items"], 2)
        self.assertEqual(s["axes"], 4)  # frame and reconstruction per item

    def test_the_video_strip_takes_every_kth_frame(self):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.image as mpimg
        import numpy as np
        d = os.path.join(self.root, "video", "eval-0")
        os.makedirs(d)
        for k in range(26):
            mpimg.imsave(os.path.join(d, f"frame-{k:05d}.png"), np.full((8, 8, 3), k / 26))
        summ = os.path.join(self.root, "video.json")
        r = run([os.path.join(TOOLS, "rcac-plot"), "--video", d, "--every", "5", "-o",
                 os.path.join(self.root, "strip.png"), "--summary", summ])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(summ) as f:
            self.assertEqual(json.load(f)["frames"], 6)  # frames 0, 5, 10, 15, 20, 25
        r = run([os.path.join(TOOLS, "rcac-plot"), "--video", self.root])
        self.assertIn("no frame-NNNNN.png", r.stderr)

    @unittest.skipUnless(TRAIN and os.path.exists(TRAIN), "RCAC_TRAIN_BIN not set")
    def test_a_real_run_made_by_rcac_train(self):
        d = os.path.join(self.root, "real", "state-1")
        r = subprocess.run([TRAIN, "--task", "cartpole_swingup", "--mode", "state", "--seed", "1", "--run-dir", d,
                            "--quiet", "--set", "num_env_steps=3000", "--set", "eval_every=1000", "--set",
                            "eval_episodes=2", "--set", "init_steps=100", "--set", "hidden_dim=32", "--set",
                            "batch_size=16", "--set", "threads=1"], capture_output=True, text=True)
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(os.path.join(d, "eval.csv")) as f:
            rows = [line.split(",") for line in f.read().splitlines()[1:]]
        t = self.compare_at(os.path.join(self.root, "real"))
        s = t["cartpole_swingup"]["state"]
        self.assertEqual(s["final_env_steps"], int(rows[-1][0]))
        self.assertAlmostEqual(s["final_mean"], float(rows[-1][3]), places=5)
        self.assertAlmostEqual(s["best_mean"], max(float(x[3]) for x in rows), places=5)

    def compare_at(self, path):
        r = run([os.path.join(TOOLS, "rcac-compare"), path, "--json"])
        self.assertEqual(r.returncode, 0, r.stderr)
        return json.loads(r.stdout)


if __name__ == "__main__":
    unittest.main(verbosity=2)
