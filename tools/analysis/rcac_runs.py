"""rcac_runs.py — reads rcac run directories for rcac-plot and rcac-compare: config.yaml (task, mode, seed,
eval_every, num_env_steps), eval.csv (env steps, mean and best episode of every evaluation), diagnostics.csv and
train.csv; groups runs by (task, mode) and computes the numbers behind the paper's claims, with the statistics of
Agarwal et al. (NeurIPS 2021): interquartile mean, stratified-bootstrap intervals, probability of improvement.
Reads only: it never writes into a run directory.

The evaluation grid (eval.csv and diagnostics.csv rows). An evaluation is never early: it runs at the first episode
boundary at or after its nominal point (in a launched run a little later still), so a row at env step s counts for
the grid point floor(s / eval_every) · eval_every, and the first row of a point is the one that counts. A run whose
num_env_steps is not a multiple of eval_every ends with an off-grid evaluation at or after num_env_steps: that row
counts for an end point keyed num_env_steps, never for the grid point before it. Any other row whose point already
has a row is left out. Several runs are compared on the points every one of them has (so the end point only where
every run has it). train.csv rows are not on that grid: see resampled(). Statistics over runs use the population
std (numpy's default, as eval.csv's std column)."""

import csv
import math
import os
import re
import signal
import statistics

try:
    import numpy as np
except ImportError:  # rcac-plot (matplotlib) and rcac-compare's statistics need it; tools/setup.sh installs it
    np = None



def end_quietly_on_a_closed_pipe():
    """A reader that stops early (rcac-compare … | head) ends this process as it ends ls or grep: silently, by
    SIGPIPE, instead of a BrokenPipeError traceback. For the read-only report tools, never for rcac-sweep (which
    must outlive its console)."""
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)


class RunError(Exception):
    """A run directory that cannot be read, with the reason."""


def need_numpy():
    if np is None:
        raise RunError("numpy is missing: run tools/setup.sh (it installs python3-numpy)")


class Run:
    def __init__(self, path, task, mode, seed, eval_every, steps, means, cfg=None, maxes=None):
        self.path, self.task, self.mode, self.seed = path, task, mode, seed
        self.eval_every, self.steps, self.means = eval_every, steps, means
        self.maxes = maxes  # each evaluation's best episode (eval.csv's max column); None where a row lacks it
        self.cfg = cfg or {}
        try:
            self.num_env_steps = int(self.cfg["num_env_steps"])
        except (KeyError, ValueError):
            self.num_env_steps = None
        self.tables = {}  # file name → (columns, rows), read once


_LINE = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*):\s*(.*?)\s*(#.*)?$")


def read_config(path):
    """The top-level `key: value` pairs of an rcac config.yaml (the format rcac writes: flat, one key per line)."""
    out = {}
    with open(path, encoding="utf-8") as f:
        for line in f:
            m = _LINE.match(line.rstrip("\n"))
            if m:
                out[m.group(1)] = m.group(2).strip("'\"")
    return out


def load_run(path):
    cfg_path, csv_path = os.path.join(path, "config.yaml"), os.path.join(path, "eval.csv")
    if not os.path.exists(cfg_path):
        raise RunError(f"{path}: no config.yaml (not an rcac run directory)")
    if not os.path.exists(csv_path):
        raise RunError(f"{path}: no eval.csv (the run has not evaluated yet)")
    cfg = read_config(cfg_path)
    for key in ("task", "mode", "seed", "eval_every"):
        if key not in cfg:
            raise RunError(f"{cfg_path}: no '{key}' key")
    steps, means, maxes = [], [], []
    with open(csv_path, newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            try:
                s, m = int(row["env_steps"]), float(row["mean"])
            except (KeyError, TypeError, ValueError):
                continue  # a torn last line of a crashed run
            try:
                best = float(row["max"])
            except (KeyError, TypeError, ValueError):
                best = None
            steps.append(s), means.append(m), maxes.append(best)
    if not steps:
        raise RunError(f"{csv_path}: no evaluation rows")
    return Run(path, cfg["task"], cfg["mode"], int(cfg["seed"]), int(cfg["eval_every"]), steps, means, cfg,
               None if None in maxes else maxes)


# Columns of diagnostics.csv (docs/diagnostics.md), one row per evaluation point. Files written before a column
# existed lack it: the tools show it as missing (— / null / no line), never as 0.
DIAGNOSTICS = ("coverage", "coverage_task", "coverage_cure", "probe_error", "rcure_random", "rcure_task",
               "rcure_cure", "rcure_reset", "n_reset", "states_task", "states_cure", "coverage_task_only",
               "coverage_cure_only", "coverage_task_matched", "coverage_cure_matched", "states_matched",
               "cure_acted", "probe_floor", "rcure_new_random", "rcure_new_task", "rcure_new_cure",
               "rcure_new_reset", "excl_task_matched", "excl_cure_matched", "excl_cure_matched_sd", "excl_cure_null",
               "excl_cure_p", "distinct_random", "distinct_task", "distinct_cure", "distinct_reset",
               "rcure_se_random", "rcure_se_task", "rcure_se_cure", "rcure_se_reset", "rcure_new_se_random",
               "rcure_new_se_task", "rcure_new_se_cure", "rcure_new_se_reset")
# About π_cure's transitions (or, for the matched and the exclusive columns, set by them: without π_cure "only π_task"
# is just π_task's coverage): empty for a mode without π_cure.
CURE_COLUMNS = ("coverage_cure", "rcure_cure", "rcure_new_cure", "states_cure", "coverage_cure_only",
                "coverage_task_only", "coverage_task_matched", "coverage_cure_matched", "states_matched",
                "excl_task_matched", "excl_cure_matched", "excl_cure_matched_sd", "excl_cure_null", "excl_cure_p",
                "distinct_cure", "rcure_se_cure", "rcure_new_se_cure")
# Standard errors of one run's r_cure means: over seeds they combine as the error of the mean of the seeds' means,
# sqrt(Σ se²) / k (each seed's within-window error; the spread between seeds is not in it).
SE_COLUMNS = tuple(c for c in DIAGNOSTICS if c.startswith(("rcure_se_", "rcure_new_se_")))
# A p-value is never averaged over seeds: the list of the runs' own, in seed order.
PER_RUN_COLUMNS = ("excl_cure_p",)
# The columns whose meaning changed with the booking by who led to o (files without rcure_reset booked under the
# action taken at o): a group mixing both labellings shows none of them.
RELABELLED = ("rcure_task", "rcure_cure", "rcure_random")
# eval.csv's series by metric name: "return" the mean over the episodes, "max_episode" the best one.
EVAL_METRICS = ("return", "max_episode")


def on_eval_grid(metric):
    return metric in EVAL_METRICS or metric in DIAGNOSTICS


def table(run, name):
    """(columns, rows as dicts) of one CSV of a run, read once; RunError if the run has no such file."""
    if name not in run.tables:
        path = os.path.join(run.path, name)
        if not os.path.exists(path):
            if name == "diagnostics.csv":
                raise RunError(f"{run.path}: no diagnostics.csv (state runs and runs made before rcac logged "
                               "diagnostics have none)")
            raise RunError(f"{run.path}: no {name}")
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            run.tables[name] = (list(reader.fieldnames or []), list(reader))
    return run.tables[name]


def has_diagnostics(run):
    return os.path.exists(os.path.join(run.path, "diagnostics.csv"))


def has_column(run, metric):
    """Whether the run's file for `metric` holds that column (False for a diagnostic an older file lacks)."""
    if metric in EVAL_METRICS:
        return metric == "return" or run.maxes is not None
    name = "diagnostics.csv" if metric in DIAGNOSTICS else "train.csv"
    if not os.path.exists(os.path.join(run.path, name)):
        return False
    return metric in table(run, name)[0]


def column_series(run, name, metric):
    """(env steps, values) of one column of a run file; RunError naming the columns if it has no such column."""
    columns, rows = table(run, name)
    if metric not in columns:
        raise RunError(f"{os.path.join(run.path, name)}: no column '{metric}' (columns: return, " +
                       ", ".join(c for c in columns if c not in ("update", "env_steps")) +
                       (", " + ", ".join(DIAGNOSTICS) if name == "train.csv" else "") + ")")
    steps, values = [], []
    for row in rows:
        try:
            s, v = int(row["env_steps"]), float(row[metric])
        except (KeyError, TypeError, ValueError):
            continue  # a torn last line
        steps.append(s), values.append(v)
    return steps, values


def metric_series(run, metric):
    """(env steps, values) of one metric of a run: "return" is eval.csv's mean, "max_episode" its best episode; a
    curiosity diagnostic (DIAGNOSTICS: coverage, probe_error, r_cure by source, ...) is a column of diagnostics.csv,
    one row per evaluation (pixel runs); any other name is a column of train.csv (one row per train_log_every
    updates: critic_loss, rcure_mean, ...)."""
    if metric == "return":
        return run.steps, run.means
    if metric == "max_episode":
        if run.maxes is None:
            raise RunError(f"{run.path}/eval.csv: no max column")
        return run.steps, run.maxes
    if metric in DIAGNOSTICS:
        try:
            table(run, "diagnostics.csv")
        except RunError as e:
            raise RunError(f"{e} — needed for the metric '{metric}'")
        return column_series(run, "diagnostics.csv", metric)
    try:
        table(run, "train.csv")
    except RunError:
        raise RunError(f"{run.path}: no train.csv for the metric '{metric}'")
    return column_series(run, "train.csv", metric)


def find_runs(paths):
    """Run directories among `paths`: each path is a run, or a folder whose subfolders (any depth) hold runs."""
    runs = []
    for p in paths:
        if os.path.exists(os.path.join(p, "config.yaml")):
            runs.append(load_run(p))
            continue
        if not os.path.isdir(p):
            raise RunError(f"{p}: no such run directory")
        found = []
        for root, _dirs, files in os.walk(p):
            if "config.yaml" in files and "eval.csv" in files:
                found.append(load_run(root))
        if not found:
            if os.path.exists(os.path.join(p, "gallery.csv")):  # what rcac-inspect --frames writes
                raise RunError(f"{p}: a folder of frames (rcac-inspect --frames), not a run: draw it with "
                               f"rcac-plot --gallery {p}")
            raise RunError(f"{p}: holds no rcac run (no config.yaml with an eval.csv)")
        runs.extend(sorted(found, key=lambda r: r.path))
    return runs


def group(runs, by="mode"):
    """{(task, value of the config key `by`): [runs sorted by seed]} (by default the mode)."""
    groups = {}
    for r in runs:
        if by not in r.cfg and by != "mode":
            raise RunError(f"{r.path}/config.yaml: no '{by}' key to group by")
        groups.setdefault((r.task, r.mode if by == "mode" else r.cfg[by]), []).append(r)
    return {k: sorted(v, key=lambda r: r.seed) for k, v in sorted(groups.items())}


def grid_point(env_steps, every):
    """The evaluation-grid point an evaluation counts for: the multiple of eval_every at or before it (an
    evaluation is never early, so it belongs to the point it was due at)."""
    return env_steps // every * every


def on_grid(run, steps, values):
    """{point: value} of one evaluation-grid series of a run (eval.csv, diagnostics.csv), by the rule of the module's
    docstring: floor to the grid, the first row of a point counts, an off-grid end-of-run row counts for the end
    point num_env_steps and nothing else."""
    every, end = run.eval_every, run.num_env_steps
    off_grid_end = end is not None and end % every != 0
    out = {}
    for s, v in zip(steps, values):
        key = end if off_grid_end and s >= end else grid_point(s, every)
        out.setdefault(key, v)
    return out


def points(run, metric):
    """{x: value} of one metric of a run: evaluation-grid points (on_grid) for eval.csv and diagnostics.csv,
    the rows' own env steps for train.csv (rows at one env step, as in the init burst: the last one counts)."""
    steps, values = metric_series(run, metric)
    if on_eval_grid(metric):
        return on_grid(run, steps, values)
    return dict(zip(steps, values))


def common_grid(maps, at=None):
    """The points every one of the {point: value} maps has (up to `at` env steps), sorted."""
    keys = set.intersection(*(set(d) for d in maps)) if maps else set()
    return sorted(k for k in keys if at is None or k <= at)


def resampled(maps, at=None):
    """(x, curves) of train.csv rows of several runs on one x. Runs whose rows sit at the same env steps keep them
    as they are. Otherwise (launched seeds log at different env steps) each run is linearly interpolated, within its
    own range only, onto the multiples of one step inside the range every run covers; the step is the largest of the
    runs' median spacing between rows (rounded up to an integer env step), so no run is drawn finer than it was
    logged."""
    runs = []
    for d in maps:
        xs = sorted(x for x in d if at is None or x <= at)
        runs.append((xs, [d[x] for x in xs]))
    if not runs or any(not xs for xs, _ in runs):
        return [], [[] for _ in runs]
    if all(xs == runs[0][0] for xs, _ in runs):
        return runs[0][0], [ys for _, ys in runs]
    lo, hi = max(xs[0] for xs, _ in runs), min(xs[-1] for xs, _ in runs)
    if lo > hi:
        return [], [[] for _ in runs]
    spacings = [statistics.median(b - a for a, b in zip(xs, xs[1:])) for xs, _ in runs if len(xs) > 1]
    step = max(1, math.ceil(max(spacings))) if spacings else 1
    grid = list(range(-(-lo // step) * step, hi + 1, step)) or sorted({lo, hi})
    need_numpy()
    return grid, [[float(v) for v in np.interp(grid, xs, ys)] for xs, ys in runs]


def aligned(runs, metric="return", at=None, grid=None):
    """(x, curves): each run's value of the metric at common points. Evaluation-grid metrics on the points every run
    has (or on `grid`, which every run must have); train.csv metrics through resampled()."""
    maps = [points(r, metric) for r in runs]
    if not on_eval_grid(metric):
        return resampled(maps, at)
    if grid is None:
        grid = common_grid(maps, at)
    return grid, [[d[g] for g in grid] for d in maps]


def mean_std(values):
    n = len(values)
    m = sum(values) / n
    return m, math.sqrt(sum((v - m) ** 2 for v in values) / n)


def cure_acted(runs, at=None):
    """Whether π_cure acted in any of the runs up to `at` env steps. The learner decides it and writes it in
    diagnostics.csv's cure_acted column (0/1 per row); files written before that column count a row with n_cure > 0,
    and files older than n_cure (or a run without diagnostics.csv) count as acted. sac_ae has no curious policy: its
    π_cure columns are 0, meaning none."""
    for r in runs:
        if not has_diagnostics(r):
            return True
        columns = table(r, "diagnostics.csv")[0]
        col = "cure_acted" if "cure_acted" in columns else "n_cure" if "n_cure" in columns else None
        if col is None:
            return True
        acted = on_grid(r, *column_series(r, "diagnostics.csv", col))
        if any(v > 0 for k, v in acted.items() if at is None or k <= at):
            return True
    return False


def diagnostics_at(runs, point):
    """The curiosity diagnostics of a group at one evaluation point: the mean over runs of each column of
    DIAGNOSTICS (standard errors combined as SE_COLUMNS says, p-values listed per run), with the env steps. A column is None where a run's file lacks it (written before it existed), holds
    nan there (not measured) or has no row for the point; π_cure's columns are None for a group whose π_cure never acted up to it (sac_ae)."""
    out = {"env_steps": point}
    for m in DIAGNOSTICS:
        values = []
        for r in runs:
            d = points(r, m) if has_column(r, m) else {}
            if point not in d:
                values = None
                break
            values.append(d[point])
        if values is None or any(math.isnan(v) for v in values):
            # nan: not measured (a standard error of < 2 states, a row written before its column existed and padded
            # when a newer rcac resumed the run)
            out[m] = None
        elif m in PER_RUN_COLUMNS:
            out[m] = list(values)
        elif m in SE_COLUMNS:
            out[m] = math.sqrt(sum(v * v for v in values)) / len(values)
        else:
            out[m] = mean_std(values)[0]
    if not cure_acted(runs, point):
        for m in CURE_COLUMNS:
            out[m] = None
    old = [old_labelling(r) for r in runs]
    out["mixed_labelling"] = any(old) and not all(old)
    if out["mixed_labelling"]:
        for m in RELABELLED:
            out[m] = None
    return out


def old_labelling(run):
    """Whether a run's r_cure by source was booked under the action taken at o (a diagnostics.csv without the
    rcure_reset column): its π_task / π_cure split measures nothing (docs/diagnostics.md)."""
    return has_diagnostics(run) and not has_column(run, "rcure_reset")


def auc(grid, curve):
    """The area under a curve (trapezoids) divided by its env-step span: the mean over training; a one-point
    curve's value."""
    if len(grid) < 2:
        return curve[0]
    area = sum((grid[i + 1] - grid[i]) * (curve[i] + curve[i + 1]) / 2 for i in range(len(grid) - 1))
    return area / (grid[-1] - grid[0])


# --- the statistics of Agarwal et al. (NeurIPS 2021) ----------------------------------------------------------------

BOOTSTRAP_RESAMPLES = 2000
BOOTSTRAP_SEED = 0
CONFIDENCE = 0.95
MAX_RETURN = 1000.0  # every DMC task: a reward of at most 1 per env step over 1 000-env-step episodes
SCORES = ("final", "auc", "max_eval_mean", "max_episode")  # the per-run scores that get IQMs and PoIs


def max_return(task):
    """The score a task is normalised by across tasks: its maximum possible return."""
    return MAX_RETURN


def iqm_weights(n):
    """The weight of each of n sorted scores in their interquartile mean, as Agarwal et al.'s rliable computes it
    (scipy's trim_mean(x, 0.25)): floor(n/4) scores cut from each end, the rest weighted equally. n = 1, 2, 3: the
    mean of all; n = 4: the middle two; n = 5: the middle three; n = 8: the middle four."""
    need_numpy()
    cut = n // 4
    w = np.zeros(n)
    w[cut:n - cut] = 1.0 / (n - 2 * cut)
    return w


def iqm(values):
    """The interquartile mean of the scores (iqm_weights)."""
    x = np.sort(np.asarray(values, dtype=float))
    return float(x @ iqm_weights(len(x)))


def percentile_interval(samples):
    tail = (1 - CONFIDENCE) / 2 * 100
    lo, hi = np.percentile(samples, [tail, 100 - tail])
    return [float(lo), float(hi)]


def stratified_iqm(strata, resamples=BOOTSTRAP_RESAMPLES, seed=BOOTSTRAP_SEED):
    """(IQM, [lo, hi]) of the scores of several strata (tasks; one for a single task) pooled. The point is the IQM
    of all the scores; the interval is the 95 % percentile interval of the IQMs of `resamples` stratified bootstrap
    draws: each stratum's runs resampled with replacement, as many as it has, then pooled. A fresh generator from
    `seed` per call, so each interval is reproducible on its own."""
    need_numpy()
    strata = [np.asarray(s, dtype=float) for s in strata]
    rng = np.random.default_rng(seed)
    draws = np.concatenate([s[rng.integers(0, len(s), size=(resamples, len(s)))] for s in strata], axis=1)
    estimates = np.sort(draws, axis=1) @ iqm_weights(draws.shape[1])
    return iqm(np.concatenate(strata)), percentile_interval(estimates)


def _improvement(x, y):
    """P(X > Y) over the last axes: the share of (x, y) pairs with x > y, a tie counting 1/2."""
    gt = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
    eq = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
    return gt + 0.5 * eq


def probability_of_improvement(pairs, resamples=BOOTSTRAP_RESAMPLES, seed=BOOTSTRAP_SEED):
    """(P, [lo, hi]) that a run of X scores higher than a run of Y, from [(X's scores, Y's scores) per task]: per
    task the Mann–Whitney share of run pairs with x > y (ties 1/2), averaged over the tasks. The interval is the
    95 % percentile interval of `resamples` stratified bootstrap draws (each task's X runs and Y runs resampled with
    replacement, independently), from a fresh generator from `seed`."""
    need_numpy()
    pairs = [(np.asarray(x, dtype=float), np.asarray(y, dtype=float)) for x, y in pairs]
    rng = np.random.default_rng(seed)
    point, boot = 0.0, np.zeros(resamples)
    for x, y in pairs:
        point += float(_improvement(x, y))
        xb = x[rng.integers(0, len(x), size=(resamples, len(x)))]
        yb = y[rng.integers(0, len(y), size=(resamples, len(y)))]
        boot += _improvement(xb, yb)
    return point / len(pairs), percentile_interval(boot / len(pairs))


# Below this many runs a group's interval is the range of its runs, not a bootstrap interval: the range of n runs
# covers the median of their distribution with probability 1 − 2^(1−n) (50 % at 2, 75 % at 3, 88 % at 4, 94 % at 5),
# and the percentile bootstrap of so few runs is that range or narrower, whatever CONFIDENCE says.
MIN_RUNS_FOR_CI = 5


def shown_interval(runs, ci, values):
    """The interval a table shows beside an IQM: {"interval": [lo, hi], "interval_kind": "95 % CI" | "range"}. From
    MIN_RUNS_FOR_CI runs on, the bootstrap interval `ci`; below, the range [min, max] of `values`."""
    if runs >= MIN_RUNS_FOR_CI:
        return {"interval": list(ci), "interval_kind": f"{CONFIDENCE * 100:.0f} % CI"}
    return {"interval": [float(min(values)), float(max(values))], "interval_kind": "range"}


def score_stats(values):
    """A score over the runs of one group: the values, their IQM with its bootstrap interval (ci), the interval a
    table shows (shown_interval: the range below MIN_RUNS_FOR_CI runs), mean and std."""
    if any(v is None for v in values):
        return None
    point, ci = stratified_iqm([values])
    m, s = mean_std(values)
    return dict({"runs": len(values), "iqm": point, "ci": ci, "mean": m, "std": s, "values": list(values)},
                **shown_interval(len(values), ci, values))


def refuse_duplicates(runs, by="mode"):
    """RunError naming both folders when one (task, mode, seed) appears twice in one group (group's `by`) among the
    runs: the same trajectory (a run and its longer continuation, or one folder given twice) pooled as two runs."""
    seen = {}
    for r in runs:
        key = (r.task, r.mode, r.seed, None if by == "mode" else r.cfg.get(by))
        if key in seen:
            what = f"{r.task} {r.mode}" + ("" if by == "mode" else f" {by} {key[3]}")
            raise RunError(f"{what} seed {r.seed} appears twice: {seen[key].path} and {r.path} — the "
                           "same run would count twice in every statistic; name one of them (or pass "
                           "--allow-duplicates if they are different runs that share a seed)")
        seen[key] = r


def run_scores(run, grid):
    """One run's scores on a grid of evaluation points: its return at the last point (final), the AUC / span of its
    curve, its best evaluation mean and its best single evaluation episode over the points."""
    curve = [points(run, "return")[g] for g in grid]
    best = None
    if run.maxes is not None:
        m = points(run, "max_episode")
        best = max(m[g] for g in grid)
    return {"final": curve[-1], "auc": auc(grid, curve), "max_eval_mean": max(curve), "max_episode": best}


def summarize(runs, grid, threshold=None):
    """The comparison numbers of one (task, mode) group on `grid` (evaluation points every run has: the task's
    common grid in rcac-compare). steps_to_threshold is the first point where the mean curve is at or above the
    threshold; threshold_reach says why it is None: "never", or "starts above" when the curve's first point (the
    untrained policy where the grid starts at 0) is already at or above it, which makes a step count meaningless."""
    _, curves = aligned(runs, "return", grid=grid)
    mean_curve = [mean_std([c[i] for c in curves])[0] for i in range(len(grid))]
    final_mean, final_std = mean_std([c[-1] for c in curves])
    reach, why = None, None
    if threshold is not None:
        if mean_curve[0] >= threshold:
            why = "starts above"
        else:
            reach = next((g for g, m in zip(grid, mean_curve) if m >= threshold), None)
            why = "reached" if reach is not None else "never"
    per_run = [run_scores(r, grid) for r in runs]
    return {
        "seeds": [r.seed for r in runs],
        "runs": len(runs),
        "final_env_steps": grid[-1],
        "final_mean": final_mean,
        "final_std": final_std,
        "best_mean": max(mean_curve),
        "best_env_steps": grid[mean_curve.index(max(mean_curve))],
        "auc": auc(grid, mean_curve),
        "threshold": threshold,
        "steps_to_threshold": reach,
        "threshold_reach": why,
        "scores": {k: score_stats([s[k] for s in per_run]) for k in SCORES},
        "grid": grid,
        "mean_curve": mean_curve,
    }
