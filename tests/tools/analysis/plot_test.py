#!/usr/bin/python3
"""plot_test.py — rcac-plot and rcac-compare on small generated runs: runs with known curves (numbers worked by
hand), late evaluation steps floored to their grid point, one evaluation grid common to every mode of a task, an
off-grid end-of-run evaluation, the statistics (IQM, stratified bootstrap, probability of improvement, maximum
return) on hand-worked values, the threshold of a curve that starts above it, diagnostics files older than their
newest columns, train.csv metrics of seeds logged at different env steps, a real tiny run made by rcac-train, the
gallery grid of files as rcac-inspect --frames writes them, and clear errors for folders that hold no run. Run by
ctest."""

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


sys.path.insert(0, os.path.join(TOOLS, "analysis"))
import rcac_runs  # noqa: E402


def make_run(root, name, task, mode, seed, steps, means, eval_every=1000, maxes=None, num_env_steps=None):
    d = os.path.join(root, name)
    os.makedirs(d)
    with open(os.path.join(d, "config.yaml"), "w") as f:
        f.write(f"# a generated run\ntask: {task}\nmode: {mode}   # rcac | sac_ae | state\nseed: {seed}\n"
                f"eval_every: {eval_every}             # env steps\n")
        if num_env_steps is not None:
            f.write(f"num_env_steps: {num_env_steps}  # run length\n")
    with open(os.path.join(d, "eval.csv"), "w") as f:
        f.write("env_steps,agent_steps,updates,mean,std,min,max,return_0\n")
        for k, (s, m) in enumerate(zip(steps, means)):
            best = m if maxes is None else maxes[k]
            f.write(f"{s},{s // 8},{s // 8},{m},0,{m},{best},{best}\n")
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
        r = run([os.path.join(TOOLS, "rcac-plot"), root, "--by", "precision", "--metric", "critic_los", "-o", out])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn("no column 'critic_los'", r.stderr)
        r = run([os.path.join(TOOLS, "rcac-plot"), root, "--by", "precisio", "-o", out])
        self.assertIn("no 'precisio' key", r.stderr)
        # By mode alone the two are one (task, mode, seed) twice: refused.
        r = run([os.path.join(TOOLS, "rcac-plot"), root, "-o", out])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("cartpole_swingup rcac seed 1 appears twice", r.stderr)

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


class Statistics(unittest.TestCase):
    """rcac_runs' statistics on values worked by hand."""

    def test_the_iqm_is_rliables_trimmed_mean_of_the_middle_half(self):
        self.assertAlmostEqual(rcac_runs.iqm([4, 1, 3, 2]), 2.5)          # n = 4: the middle two, (2 + 3) / 2
        self.assertAlmostEqual(rcac_runs.iqm(range(1, 9)), 4.5)           # n = 8: (3 + 4 + 5 + 6) / 4
        self.assertAlmostEqual(rcac_runs.iqm([7]), 7)                     # n = 1: the score
        self.assertAlmostEqual(rcac_runs.iqm([1, 3]), 2)                  # n = 2: the mean
        self.assertAlmostEqual(rcac_runs.iqm([0, 0, 6]), 2)               # n = 3: nothing cut, the mean
        self.assertAlmostEqual(rcac_runs.iqm([0, 10, 20, 30, 1000]), 20)  # n = 5: (10 + 20 + 30) / 3
        self.assertAlmostEqual(rcac_runs.iqm([i * i for i in range(1, 11)]), 199 / 6)  # n = 10: 2 cut each end, 9 … 64
        for got, want in zip(rcac_runs.iqm_weights(3), [1 / 3, 1 / 3, 1 / 3]):
            self.assertAlmostEqual(got, want)

    def test_the_bootstrap_interval(self):
        x = [1, 2, 3, 4, 5, 6, 7, 8]
        point, ci = rcac_runs.stratified_iqm([x])
        self.assertAlmostEqual(point, 4.5)
        self.assertEqual((point, ci), rcac_runs.stratified_iqm([x]))  # the fixed seed: the same interval every time
        self.assertLessEqual(ci[0], point)
        self.assertLessEqual(point, ci[1])
        self.assertLess(ci[0], ci[1])
        self.assertNotEqual(ci, rcac_runs.stratified_iqm([x], seed=1)[1])
        self.assertEqual(rcac_runs.stratified_iqm([[5, 5, 5]]), (5.0, [5.0, 5.0]))  # equal runs: a point
        # Stratified: the runs of each task are resampled within the task. Tasks whose runs agree give a point ...
        self.assertEqual(rcac_runs.stratified_iqm([[1, 1], [3, 3]]), (2.0, [2.0, 2.0]))
        # ... where resampling the four pooled runs would not.
        lo, hi = rcac_runs.stratified_iqm([[1, 1, 3, 3]])[1]
        self.assertLess(lo, 2)
        self.assertGreater(hi, 2)

    def test_the_probability_of_improvement(self):
        poi = rcac_runs.probability_of_improvement
        self.assertAlmostEqual(poi([([1, 3], [2, 2])])[0], 0.5)      # 1 < 2 twice, 3 > 2 twice: 2 of 4 pairs
        self.assertAlmostEqual(poi([([2], [2])])[0], 0.5)            # a tie counts 1/2
        self.assertAlmostEqual(poi([([1, 2, 3], [2])])[0], 0.5)      # (0 + 1/2 + 1) / 3
        self.assertEqual(poi([([3, 4], [1, 2])]), (1.0, [1.0, 1.0]))  # every pair: 1 whatever the resample
        p, ci = poi([([1, 3], [2, 2]), ([3, 4], [1, 2])])              # averaged over tasks: (0.5 + 1) / 2
        self.assertAlmostEqual(p, 0.75)
        self.assertEqual((p, ci), poi([([1, 3], [2, 2]), ([3, 4], [1, 2])]))
        self.assertLessEqual(ci[0], p)
        self.assertLessEqual(p, ci[1])
        self.assertGreaterEqual(ci[0], 0.5)  # the second task is 1 in every resample, the first at least 0

    @staticmethod
    def bootstrap_by_hand(draw, values_x, values_y=None, resamples=2000, seed=0):
        """The bootstrap distribution recomputed with loops from the same generator draws: IQMs of resampled runs
        (values_y None) or P(X > Y) of resampled pairs."""
        import numpy as np
        rng = np.random.default_rng(seed)
        ix = rng.integers(0, len(values_x), size=(resamples, len(values_x)))
        iy = None if values_y is None else rng.integers(0, len(values_y), size=(resamples, len(values_y)))
        out = []
        for k in range(resamples):
            xs = sorted(values_x[i] for i in ix[k])
            if values_y is None:
                cut = len(xs) // 4
                mid = xs[cut:len(xs) - cut]
                out.append(sum(mid) / len(mid))
            else:
                ys = [values_y[i] for i in iy[k]]
                out.append(sum(1.0 if a > b else 0.5 if a == b else 0.0 for a in xs for b in ys) / (len(xs) * len(ys)))
        return sorted(out)

    def test_the_interval_is_the_95_percentile_of_the_bootstrap_pinned_by_hand(self):
        import numpy as np
        x = [float(v) for v in (3, 9, 1, 14, 6, 11, 2, 20, 8, 5)]
        _, ci = rcac_runs.stratified_iqm([x])
        boot = self.bootstrap_by_hand(None, x)
        self.assertAlmostEqual(ci[0], float(np.percentile(boot, 2.5)))
        self.assertAlmostEqual(ci[1], float(np.percentile(boot, 97.5)))
        # the level is 95 %: a 50 % interval (25th–75th percentile) lies strictly inside it
        self.assertLess(ci[0], float(np.percentile(boot, 25)))
        self.assertGreater(ci[1], float(np.percentile(boot, 75)))
        y = [float(v) for v in (4, 2, 7, 1, 9, 3)]
        p, pci = rcac_runs.probability_of_improvement([(x, y)])
        self.assertAlmostEqual(p, sum(1.0 if a > b else 0.5 if a == b else 0 for a in x for b in y) / 60)
        boot = self.bootstrap_by_hand(None, x, y)
        self.assertAlmostEqual(pci[0], float(np.percentile(boot, 2.5)))
        self.assertAlmostEqual(pci[1], float(np.percentile(boot, 97.5)))
        self.assertLess(pci[0], float(np.percentile(boot, 25)))

    def test_below_five_runs_the_interval_shown_is_the_range(self):
        for n in range(1, 8):
            values = [float(v * v) for v in range(n)]
            s = rcac_runs.score_stats(values)
            if n < 5:
                self.assertEqual(s["interval_kind"], "range", n)
                self.assertEqual(s["interval"], [min(values), max(values)], n)
            else:
                self.assertEqual(s["interval_kind"], "95 % CI", n)
                self.assertEqual(s["interval"], s["ci"], n)
                self.assertNotEqual(s["interval"], [min(values), max(values)], n)

    def test_an_evaluation_counts_for_the_grid_point_before_it(self):
        # An evaluation is never early: 1 500 and 1 999 are the evaluation due at 1 000, late.
        self.assertEqual(rcac_runs.grid_point(1500, 1000), 1000)
        self.assertEqual(rcac_runs.grid_point(1999, 1000), 1000)
        self.assertEqual(rcac_runs.grid_point(2000, 1000), 2000)
        self.assertEqual(rcac_runs.grid_point(0, 1000), 0)


DIAG_OLD = ("env_steps,agent_steps,updates,transitions,coverage,coverage_task,coverage_cure,probe_error,"
            "rcure_random,rcure_task,rcure_cure,n_random,n_task,n_cure")
DIAG_NEW = DIAG_OLD + (",rcure_reset,n_reset,states_task,states_cure,coverage_task_only,coverage_cure_only,"
                       "coverage_task_matched,coverage_cure_matched,states_matched,cure_acted,probe_floor")
DIAG_NEWEST = DIAG_NEW + ",rcure_new_random,rcure_new_task,rcure_new_cure,rcure_new_reset"
DIAG_SE = DIAG_NEWEST + (",excl_task_matched,excl_cure_matched,excl_cure_matched_sd,excl_cure_null,excl_cure_p,"
                         "distinct_random,distinct_task,distinct_cure,distinct_reset,rcure_se_random,rcure_se_task,"
                         "rcure_se_cure,rcure_se_reset,rcure_new_se_random,rcure_new_se_task,rcure_new_se_cure,"
                         "rcure_new_se_reset")


class OneGridAndScores(unittest.TestCase):
    def setUp(self):
        self.root = tempfile.mkdtemp(prefix="rcac_grid_test_")

    def tearDown(self):
        shutil.rmtree(self.root)

    def compare(self, *paths_and_extra):
        r = run([os.path.join(TOOLS, "rcac-compare"), *paths_and_extra, "--json"])
        self.assertEqual(r.returncode, 0, r.stderr)
        return json.loads(r.stdout)

    def text(self, path, *extra):
        r = run([os.path.join(TOOLS, "rcac-compare"), path, *extra])
        self.assertEqual(r.returncode, 0, r.stderr)
        return r.stdout

    def plot(self, path, *extra):
        out, summ = os.path.join(self.root, "fig.png"), os.path.join(self.root, "fig.json")
        r = run([os.path.join(TOOLS, "rcac-plot"), path, "-o", out, "--summary", summ, *extra])
        self.assertEqual(r.returncode, 0, r.stderr)
        with open(summ) as f:
            return json.load(f), r.stderr

    def test_a_reader_that_stops_early_ends_the_tools_quietly(self):
        for seed in range(1, 9):
            make_run(self.root, f"r{seed}", "cartpole_swingup", "rcac", seed, list(range(0, 100000, 1000)),
                     [float(i) for i in range(100)])
        for tool in ("rcac-compare",):
            for extra in ((), ("--json",)):
                p = subprocess.Popen([os.path.join(TOOLS, tool), self.root, *extra], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE)
                p.stdout.read(1)
                p.stdout.close()  # `| head -c 1`
                err = p.stderr.read().decode()
                p.wait(timeout=120)
                self.assertNotIn("Traceback", err, f"{tool} {extra}")
                self.assertNotIn("BrokenPipeError", err, f"{tool} {extra}")

    def test_a_frames_folder_given_as_runs_points_to_gallery(self):
        frames = os.path.join(self.root, "frames")
        os.makedirs(frames)
        for name in ("gallery.csv", "gallery.png", "actor-0.png"):
            open(os.path.join(frames, name), "w").close()
        r = run([os.path.join(TOOLS, "rcac-plot"), frames, "-o", os.path.join(self.root, "x.png")])
        self.assertNotEqual(r.returncode, 0)
        self.assertIn(f"rcac-plot --gallery {frames}", r.stderr)

    def test_a_curve_of_one_evaluation_draws_a_marker(self):
        make_run(self.root, "one", "cartpole_swingup", "rcac", 1, [0], [12.5])
        make_run(self.root, "two", "cartpole_swingup", "sac_ae", 1, [0, 1000], [1, 2])
        s, _ = self.plot(self.root)
        series = {x["mode"]: x for x in s["panels"][0]["series"]}
        self.assertEqual(series["rcac"]["env_steps"], [0])
        self.assertEqual(series["rcac"]["marker"], "o")
        self.assertIsNone(series["sac_ae"]["marker"])

    def test_late_evaluations_count_for_the_point_they_were_due_at(self):
        # Seed 1 evaluated 600 steps late each time (due at 1 000 and 2 000); rounding to the nearest point would put
        # its rows at 2 000 and 3 000.
        make_run(self.root, "a", "cartpole_swingup", "rcac", 1, [0, 1600, 2600], [0, 10, 20])
        make_run(self.root, "b", "cartpole_swingup", "rcac", 2, [0, 1000, 2000], [0, 30, 40])
        s = self.compare(self.root)["cartpole_swingup"]["rcac"]
        self.assertEqual(s["final_env_steps"], 2000)
        self.assertAlmostEqual(s["final_mean"], 30)   # (20 + 40) / 2
        self.assertAlmostEqual(s["auc"], 17.5)        # mean curve 0, 20, 30: (10 000 + 25 000) / 2 000

    def test_every_mode_of_a_task_is_compared_on_one_grid(self):
        # rcac's seeds have 1 000; one sac_ae seed missed it. On rcac's own grid (0, 1 000, 2 000) its AUC would be
        # (50 000 + 250 000) / 2 000 = 150; on the task's grid (0, 2 000) it is (0 + 400) / 2 = 200.
        make_run(self.root, "r1", "cartpole_swingup", "rcac", 1, [0, 1000, 2000], [0, 100, 400])
        make_run(self.root, "r2", "cartpole_swingup", "rcac", 2, [0, 1000, 2000], [0, 100, 400])
        make_run(self.root, "s1", "cartpole_swingup", "sac_ae", 1, [0, 1000, 2000], [0, 50, 100])
        make_run(self.root, "s2", "cartpole_swingup", "sac_ae", 2, [0, 2000], [0, 100])
        t = self.compare(self.root)["cartpole_swingup"]
        self.assertAlmostEqual(t["rcac"]["auc"], 200)
        self.assertAlmostEqual(t["sac_ae"]["auc"], 50)
        self.assertEqual(t["rcac"]["scores"]["auc"]["values"], [200, 200])
        # A mode that stopped early sets the task's last point: rcac's final is taken at 1 000 too.
        short = os.path.join(self.root, "short")
        make_run(short, "r1", "cartpole_swingup", "rcac", 1, [0, 1000, 2000], [0, 100, 400])
        make_run(short, "s1", "cartpole_swingup", "sac_ae", 1, [0, 1000], [0, 50])
        t = self.compare(short)["cartpole_swingup"]
        self.assertEqual([t[m]["final_env_steps"] for m in ("rcac", "sac_ae")], [1000, 1000])
        self.assertAlmostEqual(t["rcac"]["final_mean"], 100)
        self.assertIn("one evaluation grid for every mode: 2 points, 0 … 1,000 env steps", self.text(short))

    def test_an_off_grid_end_of_run_evaluation_is_its_own_point(self):
        # num_env_steps 2 500, eval_every 1 000: rows at 0, 1 000, 2 000 and the run's end at 2 500. Floored, the end
        # would land on 2 000 and overwrite it; it is the end point 2 500 instead.
        for seed, means in ((1, [0, 10, 20, 30]), (2, [0, 10, 40, 50])):
            make_run(self.root, f"r{seed}", "cartpole_swingup", "rcac", seed, [0, 1000, 2000, 2500], means,
                     num_env_steps=2500)
        s = self.compare(self.root)["cartpole_swingup"]["rcac"]
        self.assertEqual(s["final_env_steps"], 2500)
        self.assertAlmostEqual(s["final_mean"], 40)  # (30 + 50) / 2
        series = self.plot(self.root)[0]["panels"][0]["series"][0]
        self.assertEqual(series["env_steps"], [0, 1000, 2000, 2500])
        self.assertEqual(series["mean"], [0, 10, 30, 40])
        # A run without the end point (a binary older than the end-of-run evaluation): the task's grid stops at
        # 2 000, and rcac's final there is its 2 000 rows (20, 40), not its end.
        make_run(self.root, "s1", "cartpole_swingup", "sac_ae", 1, [0, 1000, 2000], [0, 5, 6], num_env_steps=2500)
        s = self.compare(self.root)["cartpole_swingup"]["rcac"]
        self.assertEqual(s["final_env_steps"], 2000)
        self.assertAlmostEqual(s["final_mean"], 30)

    def test_the_scores_their_iqms_and_the_probability_of_improvement(self):
        make_run(self.root, "r1", "cartpole_swingup", "rcac", 1, [0, 1000, 2000], [0, 100, 200], maxes=[10, 300, 250])
        make_run(self.root, "r2", "cartpole_swingup", "rcac", 2, [0, 1000, 2000], [0, 200, 150], maxes=[5, 350, 500])
        make_run(self.root, "s1", "cartpole_swingup", "sac_ae", 1, [0, 1000, 2000], [0, 50, 150], maxes=[0, 60, 500])
        out = self.compare(self.root)
        rc = out["cartpole_swingup"]["rcac"]
        self.assertEqual(rc["runs"], 2)
        sc = rc["scores"]
        self.assertEqual(sc["final"]["values"], [200, 150])
        self.assertAlmostEqual(sc["final"]["iqm"], 175)               # 2 runs: their mean
        self.assertEqual(sc["auc"]["values"], [100, 137.5])           # per run: 200 000 / 2 000, 275 000 / 2 000
        self.assertAlmostEqual(rc["auc"], 118.75)                     # the mean curve's AUC: the mean of the runs'
        self.assertEqual(sc["max_eval_mean"]["values"], [200, 200])   # each run's best evaluation mean
        self.assertEqual(sc["max_eval_mean"]["ci"], [200, 200])       # equal runs: a point
        self.assertEqual(sc["max_episode"]["values"], [300, 500])     # each run's best single episode
        self.assertAlmostEqual(sc["max_episode"]["iqm"], 400)
        for k in rcac_runs.SCORES:
            lo, hi = sc[k]["ci"]
            self.assertTrue(lo <= sc[k]["iqm"] <= hi, k)
        poi = rc["probability_of_improvement"]["sac_ae"]
        self.assertEqual(poi["runs"], [2, 1])
        self.assertAlmostEqual(poi["final"]["p"], 0.75)               # 200 > 150, 150 = 150: (1 + 1/2) / 2
        self.assertAlmostEqual(poi["max_episode"]["p"], 0.25)         # 300 < 500, 500 = 500: (0 + 1/2) / 2
        self.assertAlmostEqual(out["cartpole_swingup"]["sac_ae"]["probability_of_improvement"]["rcac"]["final"]["p"],
                               0.25)
        agg = out["aggregate"]
        self.assertAlmostEqual(agg["modes"]["rcac"]["final"]["iqm"], 0.175)  # normalised by 1 000
        self.assertEqual(agg["modes"]["rcac"]["runs"], 2)
        self.assertAlmostEqual(agg["probability_of_improvement"]["rcac>sac_ae"]["final"]["p"], 0.75)
        text = self.text(self.root)
        self.assertIn("| rcac | 2 | 175.0 (range 150.0–200.0) |", text)  # 2 runs: their range, labelled
        self.assertIn("P(rcac > sac_ae), 2 vs 1 runs: final 0.750 · ", text)  # 3 decimals, no interval
        self.assertIn("(no interval: fewer than 5 runs of a mode)", text)
        self.assertIn("Only 1–2 runs per mode", text)
        # A second task: the aggregate pools the normalised scores of both (stratified by task).
        make_run(self.root, "q1", "reacher_easy", "rcac", 1, [0, 1000], [0, 600])
        make_run(self.root, "q2", "reacher_easy", "sac_ae", 1, [0, 1000], [0, 900])
        agg = self.compare(self.root)["aggregate"]
        self.assertEqual(agg["modes"]["rcac"]["tasks"], ["cartpole_swingup", "reacher_easy"])
        # rcac's normalised finals 0.2, 0.15 (cartpole) and 0.6 (reacher), pooled: 3 runs, none cut, their mean
        self.assertAlmostEqual(agg["modes"]["rcac"]["final"]["iqm"], 0.95 / 3)
        # P(rcac > sac_ae) per task 0.75 and 0: averaged 0.375.
        self.assertAlmostEqual(agg["probability_of_improvement"]["rcac>sac_ae"]["final"]["p"], 0.375)
        self.assertIn("all 2 tasks", self.text(self.root))

    def test_three_runs_show_the_mean_and_the_range_five_the_bootstrap_interval(self):
        finals = {"rcac": [300, 100, 200, 500, 400], "sac_ae": [50, 150, 250, 350, 450]}
        for mode, values in finals.items():
            for seed, v in enumerate(values[:3], 1):
                make_run(self.root, f"{mode}{seed}", "cartpole_swingup", mode, seed, [0, 1000], [0, v])
        text = self.text(self.root)
        self.assertIn("| rcac | 3 | 200.0 (range 100.0–300.0) |", text)   # 3 runs: IQM = their mean
        self.assertIn("the IQM of 3 runs is their mean", text)
        self.assertNotIn("x1 + 4·x2", text)
        self.assertIn("final 0.667 · ", text)                              # 6 of 9 pairs, no interval
        self.assertIn("no interval", text)
        for mode, values in finals.items():
            for seed, v in enumerate(values[3:], 4):
                make_run(self.root, f"{mode}{seed}", "cartpole_swingup", mode, seed, [0, 1000], [0, v])
        out = self.compare(self.root)
        sc = out["cartpole_swingup"]["rcac"]["scores"]["final"]
        self.assertEqual(sc["interval_kind"], "95 % CI")
        self.assertEqual(sc["interval"], sc["ci"])
        self.assertAlmostEqual(sc["iqm"], 300)                              # 5 runs: the middle three
        text = self.text(self.root)
        self.assertIn(f"| rcac | 5 | 300.0 [{sc['ci'][0]:.1f}, {sc['ci'][1]:.1f}] |", text)
        self.assertNotIn("(range ", text)
        self.assertNotIn("no interval", text)
        poi = out["cartpole_swingup"]["rcac"]["probability_of_improvement"]["sac_ae"]["final"]
        self.assertIn(f"final {poi['p']:.3f} [{poi['ci'][0]:.3f}, {poi['ci'][1]:.3f}]", text)

    def test_the_aggregate_shows_a_bootstrap_interval_only_with_five_runs_in_every_task(self):
        for task in ("cartpole_swingup", "reacher_easy"):
            for mode, base in (("rcac", 100), ("sac_ae", 50)):
                for seed in range(1, 4):
                    make_run(self.root, f"{task}-{mode}{seed}", task, mode, seed, [0, 1000], [0, base + 10 * seed])
        agg = self.compare(self.root)["aggregate"]["modes"]["rcac"]
        self.assertEqual(agg["runs"], 6)  # 3 + 3: pooled, but 3 per task
        self.assertEqual(agg["final"]["interval_kind"], "range")
        self.assertEqual(agg["final"]["interval"], [0.11, 0.13])
        self.assertIn("| rcac (2 tasks) | 6 | 0.120 (range 0.110–0.130) |", self.text(self.root))

    def test_one_run_found_twice_is_refused_naming_both_folders(self):
        a = make_run(os.path.join(self.root, "grid-a"), "rcac-s1", "reacher_hard", "rcac", 1, [0, 1000], [0, 5])
        b = make_run(os.path.join(self.root, "grid-b"), "rcac-s1", "reacher_hard", "rcac", 1, [0, 1000, 2000], [0, 5, 9])
        make_run(os.path.join(self.root, "grid-b"), "rcac-s2", "reacher_hard", "rcac", 2, [0, 1000], [0, 7])
        for tool in ("rcac-compare", "rcac-plot"):
            extra = ["-o", os.path.join(self.root, "x.png")] if tool == "rcac-plot" else []
            r = run([os.path.join(TOOLS, tool), os.path.join(self.root, "grid-a"), os.path.join(self.root, "grid-b")]
                    + extra)
            self.assertEqual(r.returncode, 2, tool + r.stderr)
            self.assertIn("reacher_hard rcac seed 1 appears twice", r.stderr)
            self.assertIn(a, r.stderr)
            self.assertIn(b, r.stderr)
        out = self.compare(os.path.join(self.root, "grid-a"), os.path.join(self.root, "grid-b"), "--allow-duplicates")
        self.assertEqual(out["reacher_hard"]["rcac"]["runs"], 3)
        self.assertEqual(self.compare(os.path.join(self.root, "grid-b"))["reacher_hard"]["rcac"]["runs"], 2)

    def test_old_labelling_r_cure_lines_are_marked_in_the_plot(self):
        root = os.path.join(self.root, "mixed")
        d = make_run(root, "old1", "cartpole_swingup", "rcac", 1, [0, 1000], [10, 20])
        self.write_diag(d, DIAG_OLD, [[0, 0, 0, 0, 0.1, 0.05, 0, 0.05, 0.3, 0.1, 0.2, 1, 2, 0],
                                      [1000, 125, 125, 125, 0.4, 0.2, 0.1, 0.02, 0.3, 0.1, 0.2, 1, 2, 3]])
        d = make_run(root, "new1", "cartpole_swingup", "sac_ae", 1, [0, 1000], [10, 20])
        self.write_diag(d, DIAG_NEW, [
            [0, 0, 0, 0, 0.1, 0.05, 0, 0.05, 0.3, 0.1, 0.2, 1, 2, 0, 0.4, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0.001],
            [1000, 125, 125, 800, 0.4, 0.2, 0, 0.02, 0.3, 0.1, 0, 1, 2, 0, 0.5, 3, 600, 0, 0.15, 0, 0, 0, 0, 0, 0.001]])
        for metric in ("rcure_task", "rcure_random"):
            s, err = self.plot(root, "--metric", metric)
            self.assertEqual(s["panels"][0]["old_labelling"], [{"mode": "rcac", "runs": [os.path.join(root, "old1")]}])
            self.assertIn("old labelling", err)
            self.assertIn("the warm-up acted", err)
        s, err = self.plot(root, "--metric", "coverage")
        self.assertNotIn("old_labelling", s["panels"][0])
        self.assertNotIn("old labelling", err)
        # rcac seed 2 of the newer labelling beside seed 1 of the older: one group of two measures, never averaged.
        d = make_run(root, "new2", "cartpole_swingup", "rcac", 2, [0, 1000], [10, 20])
        self.write_diag(d, DIAG_NEW, [
            [0, 0, 0, 0, 0.1, 0.05, 0, 0.05, 0.3, 0.1, 0.2, 1, 2, 0, 0.4, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0.001],
            [1000, 125, 125, 800, 0.4, 0.2, 0.1, 0.02, 0.3, 0.1, 0.2, 1, 2, 3, 0.5, 3, 600, 200, 0.15, 0.05, 0.1,
             0.12, 200, 1, 0.001]])
        s, err = self.plot(root, "--metric", "rcure_cure")
        self.assertEqual([x["mode"] for x in s["panels"][0]["series"]], [])
        self.assertEqual(s["panels"][0]["mixed_labelling"][0]["old"], [os.path.join(root, "old1")])
        self.assertIn("mix the old labelling", err)
        t = self.compare(root)["cartpole_swingup"]["rcac"]["diagnostics"]
        self.assertTrue(t["mixed_labelling"])
        self.assertIsNone(t["rcure_cure"])
        self.assertAlmostEqual(t["coverage"], 0.4)  # the other columns mean the same in both: averaged
        self.assertIn("mix the older labelling", self.text(root))

    def test_a_curve_that_starts_above_its_threshold_has_no_step_count(self):
        # rcac's untrained policy (50) is above 0.8 × the best final mean (5): a step count of 0 would mean nothing.
        make_run(self.root, "r1", "cartpole_swingup", "rcac", 1, [0, 1000, 2000], [50, 10, 5])
        make_run(self.root, "s1", "cartpole_swingup", "sac_ae", 1, [0, 1000, 2000], [0, 2, 4])
        t = self.compare(self.root)["cartpole_swingup"]
        self.assertAlmostEqual(t["rcac"]["threshold"], 4)
        self.assertIsNone(t["rcac"]["steps_to_threshold"])
        self.assertEqual(t["rcac"]["threshold_reach"], "starts above")
        self.assertEqual(t["sac_ae"]["steps_to_threshold"], 2000)
        self.assertEqual(t["sac_ae"]["threshold_reach"], "reached")
        t = self.compare(self.root, "--threshold", "100")["cartpole_swingup"]
        self.assertEqual(t["rcac"]["threshold_reach"], "never")
        text = self.text(self.root)
        self.assertIn("| rcac | 1 | 2,000 | 5.0 | 0.0 | 50.0 (0) | 18.8 | — |", text)
        self.assertIn("already starts at or above 4.0", text)

    def write_diag(self, d, head, rows):
        with open(os.path.join(d, "diagnostics.csv"), "w") as f:
            f.write(head + "\n")
            for row in rows:
                f.write(",".join(str(v) for v in row) + "\n")

    def test_diagnostics_files_older_than_their_newest_columns(self):
        old = os.path.join(self.root, "old")
        for name, mode, seed in (("r1", "rcac", 1), ("s1", "sac_ae", 1)):
            d = make_run(old, name, "cartpole_swingup", mode, seed, [0, 1000], [10, 20])
            self.write_diag(d, DIAG_OLD, [[0, 0, 0, 0, 0.1, 0.05, 0, 0.05, 0.3, 0.1, 0.2, 1, 2, 0],
                                          [1000, 125, 125, 125, 0.4, 0.2, 0.1, 0.02, 0.3, 0.1, 0.2, 1, 2, 3]])
        t = self.compare(old)["cartpole_swingup"]
        self.assertAlmostEqual(t["rcac"]["diagnostics"]["coverage"], 0.4)
        for k in ("rcure_reset", "coverage_cure_only", "coverage_task_matched", "states_matched", "cure_acted"):
            self.assertIsNone(t["rcac"]["diagnostics"][k], k)
        text = self.text(old)
        self.assertIn("| rcac | 1,000 | 0.400 | 0.200 | 0.100 | 0.02000 | 0.10000 | 0.20000 | 0.30000 | — |", text)
        self.assertNotIn("coverage only π_cure", text)  # no column of that table in these files
        s, err = self.plot(old, "--metric", "coverage_cure_only")
        self.assertEqual(s["panels"][0]["series"], [])  # no line, not a line at 0
        self.assertEqual(len(s["panels"][0]["missing"]), 2)
        self.assertIn("written before that column existed", err)

        new = os.path.join(self.root, "new")
        # rcac: π_cure's transitions are in the replay (states_cure 200) though none was sampled since the last row
        # (n_cure 0): the learner's cure_acted says it acted, and that is what counts. sac_ae: cure_acted 0.
        for name, mode, seed, acted in (("r1", "rcac", 1, 1), ("s1", "sac_ae", 1, 0)):
            d = make_run(new, name, "cartpole_swingup", mode, seed, [0, 1000], [10, 20])
            self.write_diag(d, DIAG_NEW, [
                [0, 0, 0, 0, 0.1, 0.05, 0, 0.05, 0.3, 0.1, 0.2, 1, 2, 0, 0.4, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0.001],
                [1000, 125, 125, 800, 0.4, 0.2, 0.1 * acted, 0.02, 0.3, 0.1, 0.2, 1, 2, 0, 0.5, 3, 600, 200 * acted,
                 0.15, 0.05 * acted, 0.1 * acted, 0.12 * acted, 200 * acted, acted, 0.001]])
        t = self.compare(new)["cartpole_swingup"]
        rc, sa = t["rcac"]["diagnostics"], t["sac_ae"]["diagnostics"]
        self.assertAlmostEqual(rc["coverage_cure_only"], 0.05)
        self.assertAlmostEqual(rc["coverage_cure_matched"], 0.12)
        self.assertAlmostEqual(rc["rcure_reset"], 0.5)
        self.assertIsNone(sa["coverage_cure_only"])
        self.assertIsNone(sa["coverage_task_matched"])
        self.assertIsNone(sa["coverage_task_only"])  # without π_cure, "only π_task" is just its coverage
        text = self.text(new)
        self.assertIn("| rcac | 1,000 | 600 | 200 | 0.150 | 0.050 | 200 | 0.100 | 0.120 |", text)
        self.assertIn("| sac_ae | 1,000 | 600 | — | — | — | — | — | — |", text)
        self.assertNotIn("r_cure newest frame", text)  # files without those columns: no such table
        s, _ = self.plot(new, "--metric", "coverage_cure_only")
        self.assertEqual([x["mode"] for x in s["panels"][0]["series"]], ["rcac"])
        self.assertEqual(s["panels"][0]["series"][0]["mean"], [0, 0.05])

    def test_the_newest_frame_split_where_the_files_have_it(self):
        root = os.path.join(self.root, "newest")
        for name, mode, seed, acted in (("r1", "rcac", 1, 1), ("s1", "sac_ae", 1, 0)):
            d = make_run(root, name, "cartpole_swingup", mode, seed, [0, 1000], [10, 20])
            self.write_diag(d, DIAG_NEWEST, [
                [0, 0, 0, 0, 0.1, 0.05, 0, 0.05, 0.3, 0.1, 0.2, 1, 2, 0, 0.4, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0.001,
                 0.31, 0.11, 0, 0.41],
                [1000, 125, 125, 800, 0.4, 0.2, 0.1 * acted, 0.02, 0.3, 0.1, 0.2, 1, 2, 2 * acted, 0.5, 3, 600,
                 200 * acted, 0.15, 0.05 * acted, 0.1 * acted, 0.12 * acted, 200 * acted, acted, 0.001,
                 0.32, 0.12, 0.25 * acted, 0.52]])
        t = self.compare(root)["cartpole_swingup"]
        rc, sa = t["rcac"]["diagnostics"], t["sac_ae"]["diagnostics"]
        self.assertAlmostEqual(rc["rcure_new_cure"], 0.25)
        self.assertAlmostEqual(rc["rcure_new_task"], 0.12)
        self.assertIsNone(sa["rcure_new_cure"])
        self.assertAlmostEqual(sa["rcure_new_reset"], 0.52)
        text = self.text(root)
        self.assertIn("| rcac | 1,000 | 0.12000 | 0.25000 | 0.32000 | 0.52000 |", text)
        self.assertIn("| sac_ae | 1,000 | 0.12000 | — | 0.32000 | 0.52000 |", text)
        s, _ = self.plot(root, "--metric", "rcure_new_cure")
        self.assertEqual([x["mode"] for x in s["panels"][0]["series"]], ["rcac"])
        self.assertEqual(s["panels"][0]["series"][0]["mean"], [0, 0.25])

    def test_the_exclusive_test_and_the_standard_errors_where_the_files_have_them(self):
        root = os.path.join(self.root, "se")
        base = [1000, 125, 125, 800, 0.4, 0.2, 0.1, 0.02, 0.3, 0.1, 0.2, 1, 2, 2, 0.5, 3, 600, 200, 0.15, 0.05, 0.1,
                0.12, 200, 1, 0.001, 0.32, 0.12, 0.25, 0.52]
        for name, mode, seed, acted in (("r1", "rcac", 1, 1), ("s1", "sac_ae", 1, 0)):
            d = make_run(root, name, "cartpole_swingup", mode, seed, [0, 1000], [10, 20])
            row = [v * acted if k in (6, 13, 17, 19, 20, 21, 22, 23, 27) else v for k, v in enumerate(base)]
            self.write_diag(d, DIAG_SE, [row + [0.21 * acted, 0.0425 * acted, 0.0031 * acted, 0.05 * acted,
                                                0.619 if acted else 1, 1, 700, 250 * acted, 40, "nan", 0.0001,
                                                0.0002 if acted else "nan", 0.0003, "nan", 0.00011,
                                                0.00021 if acted else "nan", 0.00031]])
        t = self.compare(root)["cartpole_swingup"]
        self.assertEqual(t["rcac"]["diagnostics"]["excl_cure_p"], [0.619])  # per run, never averaged
        self.assertIsNone(t["sac_ae"]["diagnostics"]["excl_cure_p"])
        self.assertIsNone(t["sac_ae"]["diagnostics"]["distinct_cure"])
        text = self.text(root)
        self.assertIn("| rcac | 1,000 | 200 | 0.2100 | 0.0425 (0.0031) | 0.0500 | 0.619 |", text)
        self.assertIn("| sac_ae | 1,000 | — | — | — | — | — |", text)
        self.assertIn("| 0.10000 ± 0.00010 (700) | 0.20000 ± 0.00020 (250) | 0.30000 | 0.50000 ± 0.00030 (40) |",
                      text)  # random: one state, no standard error (nan): the mean alone
        self.assertIn("| 0.10000 ± 0.00010 (700) | — | 0.30000 | 0.50000 ± 0.00030 (40) |", text)  # sac_ae
        self.assertIn("| rcac | 1,000 | 0.12000 ± 0.00011 (700) | 0.25000 ± 0.00021 (250) |", text)
        self.assertIn("read from this table only", text)
        # A second rcac seed: p-values listed per seed, never averaged; standard errors as the error of the mean of
        # the seeds' means, sqrt(Σ se²) / 2.
        src = os.path.join(root, "r1")
        dst = make_run(root, "r2", "cartpole_swingup", "rcac", 2, [0, 1000], [10, 20])
        with open(os.path.join(src, "diagnostics.csv")) as f:
            lines = f.read().splitlines()
        cells = lines[1].split(",")
        cells[DIAG_SE.split(",").index("excl_cure_p")] = "0.0476"
        with open(os.path.join(dst, "diagnostics.csv"), "w") as f:
            f.write(lines[0] + "\n" + ",".join(cells) + "\n")
        t = self.compare(root)["cartpole_swingup"]["rcac"]["diagnostics"]
        self.assertEqual(t["excl_cure_p"], [0.619, 0.0476])
        self.assertAlmostEqual(t["rcure_se_cure"], (2 * 0.0002 ** 2) ** 0.5 / 2)
        self.assertIn("| 0.0500 | 0.619, 0.048 |", self.text(root))

    def test_a_train_csv_metric_of_seeds_logged_at_different_env_steps(self):
        # Seed 1 logs every 800 env steps from 8 000, seed 2 every 808 from 8 004 (launched runs: no two rows at one
        # env step). Values linear in the env steps, so interpolation is exact: x / 1 000 and x / 1 000 + 1.
        for seed, start, step, offset in ((1, 8000, 800, 0.0), (2, 8004, 808, 1.0)):
            d = make_run(self.root, f"r{seed}", "cartpole_swingup", "rcac", seed, [0, 1000], [10, 20])
            with open(os.path.join(d, "train.csv"), "w") as f:
                f.write("update,env_steps,agent_steps,critic_loss\n")
                for k in range(50):
                    x = start + step * k
                    f.write(f"{100 * (k + 1)},{x},{x // 8},{x / 1000 + offset}\n")
        s, _ = self.plot(self.root, "--metric", "critic_loss")
        series = s["panels"][0]["series"][0]
        # The range both cover is 8 004 … 47 200; the step the larger median spacing, 808: its multiples 8 080 …
        # 46 864, 49 points.
        self.assertEqual(series["env_steps"], [808 * k for k in range(10, 59)])
        for x, m in zip(series["env_steps"], series["mean"]):
            self.assertAlmostEqual(m, x / 1000 + 0.5)


if __name__ == "__main__":
    unittest.main(verbosity=2)
