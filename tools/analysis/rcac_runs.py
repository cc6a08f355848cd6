"""rcac_runs.py — reads rcac run directories for rcac-plot and rcac-compare: config.yaml (task, mode, seed,
eval_every) and eval.csv (env steps and mean return of every evaluation), groups runs by (task, mode) and computes
the numbers behind the paper's claims. Reads only: it never writes into a run directory.

Curves of several seeds are aligned on the evaluation grid: an evaluation at env step s counts for the grid point
round(s / eval_every) * eval_every (multi-process runs evaluate a few steps after the nominal point), and only
grid points every seed of the group reached are kept. Statistics over seeds use the population std (numpy's
default, as eval.csv's std column)."""

import csv
import math
import os
import re


class RunError(Exception):
    """A run directory that cannot be read, with the reason."""


class Run:
    def __init__(self, path, task, mode, seed, eval_every, steps, means, cfg=None):
        self.path, self.task, self.mode, self.seed = path, task, mode, seed
        self.eval_every, self.steps, self.means = eval_every, steps, means
        self.cfg = cfg or {}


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
    steps, means = [], []
    with open(csv_path, newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            try:
                steps.append(int(row["env_steps"]))
                means.append(float(row["mean"]))
            except (KeyError, TypeError, ValueError):
                continue  # a torn last line of a crashed run
    if not steps:
        raise RunError(f"{csv_path}: no evaluation rows")
    return Run(path, cfg["task"], cfg["mode"], int(cfg["seed"]), int(cfg["eval_every"]), steps, means, cfg)


DIAGNOSTICS = ("coverage", "coverage_task", "coverage_cure", "probe_error", "rcure_random", "rcure_task",
               "rcure_cure")


def csv_series(path, metric, what):
    """(env steps, values) of one column of a run file; RunError naming the columns if it has no such column."""
    steps, values = [], []
    with open(path, newline="", encoding="utf-8") as f:
        reader = csv.DictReader(f)
        if metric not in (reader.fieldnames or []):
            raise RunError(f"{path}: no column '{metric}' (columns: return, " +
                           ", ".join(c for c in reader.fieldnames or [] if c not in ("update", "env_steps")) +
                           (", " + ", ".join(DIAGNOSTICS) if what == "train.csv" else "") + ")")
        for row in reader:
            try:
                steps.append(int(row["env_steps"]))
                values.append(float(row[metric]))
            except (KeyError, TypeError, ValueError):
                continue  # a torn last line
    return steps, values


def metric_series(run, metric):
    """(env steps, values) of one metric of a run: "return" is eval.csv's mean; a curiosity diagnostic (DIAGNOSTICS:
    coverage, probe_error, r_cure by source) is a column of diagnostics.csv, one row per evaluation (pixel runs);
    any other name is a column of train.csv (one row per train_log_every updates: critic_loss, rcure_mean, ...)."""
    if metric == "return":
        return run.steps, run.means
    if metric in DIAGNOSTICS:
        path = os.path.join(run.path, "diagnostics.csv")
        if not os.path.exists(path):
            raise RunError(f"{run.path}: no diagnostics.csv for the metric '{metric}' (state runs and runs made "
                           "before rcac logged diagnostics have none)")
        return csv_series(path, metric, "diagnostics.csv")
    path = os.path.join(run.path, "train.csv")
    if not os.path.exists(path):
        raise RunError(f"{run.path}: no train.csv for the metric '{metric}'")
    return csv_series(path, metric, "train.csv")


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
    """The evaluation-grid point an evaluation counts at: the nearest multiple of eval_every."""
    return int(round(env_steps / every)) * every


def aligned(runs, metric="return", at=None):
    """(grid, curves): the grid points every run reached and each run's value of the metric there (the last value
    of a run that falls on a grid point counts). Returns sit on the evaluation grid; train.csv metrics on the env
    steps of their rows."""
    every = runs[0].eval_every if metric == "return" or metric in DIAGNOSTICS else 1
    per_run = []
    for r in runs:
        d = {}
        for s, m in zip(*metric_series(r, metric)):
            d[grid_point(s, every)] = m
        per_run.append(d)
    grid = sorted(g for g in set.intersection(*(set(d) for d in per_run)) if at is None or g <= at)
    return grid, [[d[g] for g in grid] for d in per_run]


def mean_std(values):
    n = len(values)
    m = sum(values) / n
    return m, math.sqrt(sum((v - m) ** 2 for v in values) / n)


CURE_COLUMNS = ("coverage_cure", "rcure_cure")  # about π_cure's transitions: empty for a mode without π_cure


def sampled_cure(runs, at=None):
    """Whether any of the runs sampled a π_cure transition (diagnostics.csv's n_cure) up to `at` env steps; True
    for files older than the counts. sac_ae has no curious policy: its π_cure columns are 0, meaning none."""
    for r in runs:
        try:
            steps, counts = csv_series(os.path.join(r.path, "diagnostics.csv"), "n_cure", "diagnostics.csv")
        except RunError:
            return True
        if any(n > 0 for s, n in zip(steps, counts) if at is None or grid_point(s, r.eval_every) <= at):
            return True
    return False


def diagnostics_summary(runs, at=None):
    """The curiosity diagnostics of a group at the last evaluation every run has a diagnostics row for: the mean over
    seeds of each column of DIAGNOSTICS, with the env steps; None when a run has no diagnostics.csv. π_cure's
    columns are None for a group that sampled no π_cure transition (sac_ae), not 0."""
    if not all(os.path.exists(os.path.join(r.path, "diagnostics.csv")) for r in runs):
        return None
    out = {}
    for m in DIAGNOSTICS:
        grid, curves = aligned(runs, m, at)
        if not grid:
            return None
        out[m] = mean_std([c[-1] for c in curves])[0]
        out["env_steps"] = grid[-1]
    if not sampled_cure(runs, out["env_steps"]):
        for m in CURE_COLUMNS:
            out[m] = None
    return out


def summarize(runs, threshold=None, at=None):
    """The comparison numbers of one (task, mode) group (with `at`: only the evaluations up to that many env
    steps, so that the modes of an unfinished grid are compared at the same point)."""
    grid, curves = aligned(runs, "return", at)
    if not grid:
        raise RunError("runs " + ", ".join(r.path for r in runs) + " share no evaluation point")
    mean_curve = [mean_std([c[i] for c in curves])[0] for i in range(len(grid))]
    final_mean, final_std = mean_std([c[-1] for c in curves])
    if len(grid) > 1:
        area = sum((grid[i + 1] - grid[i]) * (mean_curve[i] + mean_curve[i + 1]) / 2 for i in range(len(grid) - 1))
        auc = area / (grid[-1] - grid[0])
    else:
        auc = mean_curve[0]
    reach = None
    if threshold is not None:
        reach = next((g for g, m in zip(grid, mean_curve) if m >= threshold), None)
    return {
        "seeds": [r.seed for r in runs],
        "final_env_steps": grid[-1],
        "final_mean": final_mean,
        "final_std": final_std,
        "best_mean": max(mean_curve),
        "best_env_steps": grid[mean_curve.index(max(mean_curve))],
        "auc": auc,
        "threshold": threshold,
        "steps_to_threshold": reach,
        "grid": grid,
        "mean_curve": mean_curve,
        "diagnostics": diagnostics_summary(runs, at),
    }
