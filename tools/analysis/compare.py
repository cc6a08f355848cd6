# compare.py — the body of rcac-compare, run through its entry point tools/rcac-compare (never on its own).
"""rcac-compare — the numbers behind the paper's claims, one table per task and one row per mode: final and best
mean evaluation return (over seeds), the std over seeds of the final return, the area under the mean curve (divided
by its env-step span: the mean return over training), and the env steps at which the mean curve first reaches a
threshold; then the statistics of Agarwal et al. (NeurIPS 2021) per task and over all the tasks: the interquartile
mean (IQM) over runs of the final return, the AUC, the best evaluation mean and the best evaluation episode, each
with a 95 % stratified-bootstrap interval from 5 runs on (below, the runs' range, labelled as such), and the
probability of improvement P(X > Y) of one mode over another.

  rcac-compare RUN_OR_FOLDER... [--threshold R | --threshold-frac F] [--at STEPS] [--json] [--allow-duplicates]
--at STEPS: only the evaluations up to STEPS env steps (an unfinished grid's modes compared at one point).
A (task, mode, seed) found twice (a run and its longer continuation, one folder named twice) is refused, naming
both folders, unless --allow-duplicates. Bad input (no run, a duplicate, an unreadable file) exits 2.

--threshold R: an absolute return; --threshold-frac F (default 0.8): F × the best final mean of the task's modes.
Every number of a task is taken on one evaluation grid, the points every run of the task (all modes) has
(rcac_runs.py). Across tasks, scores are divided by the task's maximum return (1 000 for every DMC task). Never
writes into a run."""

import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
import rcac_runs  # noqa: E402

ORDER = ("rcac", "sac_ae", "state")  # P(X > Y) is printed for X before Y in this order
SCORE_NAMES = {"final": "final", "auc": "AUC / span", "max_eval_mean": "max eval mean", "max_episode": "max episode"}


def rank(mode):
    return (ORDER.index(mode), "") if mode in ORDER else (len(ORDER), mode)


def improvement(a, b, tasks):
    """P(a > b) of every score over the given tasks' runs ({task: {mode: summary}}), with the runs it rests on.
    interval: whether its bootstrap interval is shown (every task has MIN_RUNS_FOR_CI runs of both modes)."""
    entry = {"tasks": list(tasks), "runs": [sum(t[a]["runs"] for t in tasks.values()),
                                            sum(t[b]["runs"] for t in tasks.values())],
             "interval": all(min(t[a]["runs"], t[b]["runs"]) >= rcac_runs.MIN_RUNS_FOR_CI for t in tasks.values())}
    for k in rcac_runs.SCORES:
        if any(t[a]["scores"][k] is None or t[b]["scores"][k] is None for t in tasks.values()):
            entry[k] = None
            continue
        p, ci = rcac_runs.probability_of_improvement(
            [(t[a]["scores"][k]["values"], t[b]["scores"][k]["values"]) for t in tasks.values()])
        entry[k] = {"p": p, "ci": ci}
    return entry


def aggregate(result):
    """Over the tasks: per mode the IQM (with its stratified-bootstrap interval) of the normalised scores of all its
    runs on every task it ran, and P(X > Y) for every pair of modes over the tasks both ran."""
    modes = sorted({m for t in result.values() for m in t}, key=rank)
    out = {"normalised_by": {task: rcac_runs.max_return(task) for task in result},
           "bootstrap": {"resamples": rcac_runs.BOOTSTRAP_RESAMPLES, "seed": rcac_runs.BOOTSTRAP_SEED,
                         "confidence": rcac_runs.CONFIDENCE},
           "modes": {}, "probability_of_improvement": {}}
    for m in modes:
        tasks = [task for task in result if m in result[task]]
        entry = {"tasks": tasks, "runs": sum(result[task][m]["runs"] for task in tasks)}
        for k in rcac_runs.SCORES:
            stats = [result[task][m]["scores"][k] for task in tasks]
            if any(s is None for s in stats):
                entry[k] = None
                continue
            strata = [[v / rcac_runs.max_return(task) for v in s["values"]] for task, s in zip(tasks, stats)]
            point, ci = rcac_runs.stratified_iqm(strata)
            # The bootstrap interval only where every task has MIN_RUNS_FOR_CI runs (a stratified resample of 3 runs
            # per task is no better than 3 runs), as for P(X > Y); else the pooled scores' range.
            entry[k] = dict({"iqm": point, "ci": ci},
                            **rcac_runs.shown_interval(min(len(st) for st in strata), ci, [v for st in strata for v in st]))
        out["modes"][m] = entry
    for a in modes:
        for b in modes:
            both = {task: t for task, t in result.items() if a in t and b in t}
            if a != b and both:
                out["probability_of_improvement"][f"{a}>{b}"] = improvement(a, b, both)
    return out


def compare(paths, threshold=None, threshold_frac=0.8, at=None, allow_duplicates=False):
    runs = rcac_runs.find_runs(paths)
    if not allow_duplicates:
        rcac_runs.refuse_duplicates(runs)
    groups = rcac_runs.group(runs)
    out = {}
    for task in sorted({t for t, _ in groups}):
        members = {mode: runs for (t, mode), runs in sorted(groups.items(), key=lambda kv: rank(kv[0][1]))
                   if t == task}
        everyone = [r for runs in members.values() for r in runs]
        # One grid for the whole task: the evaluation points every run of every mode has.
        grid = rcac_runs.common_grid([rcac_runs.points(r, "return") for r in everyone], at)
        if not grid:
            raise rcac_runs.RunError(f"the runs of {task} share no evaluation point" +
                                     (f" up to {at:,} env steps" if at is not None else "") + ": " +
                                     ", ".join(r.path for r in everyone))
        finals = {mode: rcac_runs.mean_std([rcac_runs.points(r, "return")[grid[-1]] for r in runs])[0]
                  for mode, runs in members.items()}
        thr = threshold if threshold is not None else threshold_frac * max(finals.values())
        modes = {mode: rcac_runs.summarize(runs, grid, thr) for mode, runs in members.items()}
        for a in modes:
            modes[a]["probability_of_improvement"] = {b: improvement(a, b, {task: modes})
                                                      for b in modes if b != a}
        # The diagnostics at the last point of that grid that every pixel run has a diagnostics row for.
        pixel = [r for r in everyone if rcac_runs.has_diagnostics(r)]
        diag_grid = []
        if pixel:
            diag_grid = [g for g in rcac_runs.common_grid([rcac_runs.points(r, "coverage") for r in pixel])
                         if g in grid]
        for mode, runs in members.items():
            ok = diag_grid and all(rcac_runs.has_diagnostics(r) for r in runs)
            modes[mode]["diagnostics"] = rcac_runs.diagnostics_at(runs, diag_grid[-1]) if ok else None
        out[task] = modes
    return out, aggregate(out)


def fmt_steps(v, why=None):
    if v is not None:
        return f"{v:,}"
    return "—" if why == "starts above" else "never"


def or_dash(v, digits):
    """A number, or — where there is none (π_cure's columns of sac_ae, a column an older file lacks, a standard
    error of fewer than two states: nan)."""
    return "—" if v is None or v != v else f"{v:.{digits}f}"


def with_se(d, mean, se, distinct):
    """r_cure ± its standard error over distinct states (n states), where the file has them."""
    if d[mean] is None:
        return "—"
    if d.get(se) is None or d[se] != d[se]:
        return or_dash(d[mean], 5)
    return f"{d[mean]:.5f} ± {d[se]:.5f} ({count(d[distinct])})"


def count(v):
    return "—" if v is None else f"{v:,.0f}"


def fmt_ci(s, digits):
    """IQM [lo, hi] of one score (its 95 % bootstrap interval), or IQM (range lo–hi) below MIN_RUNS_FOR_CI runs
    (one run: its score alone)."""
    if s is None:
        return "—"
    lo, hi = s["interval"]
    if s["interval_kind"] == "range" and s.get("runs") == 1:
        return f"{s['iqm']:.{digits}f} (one run)"
    if s["interval_kind"] == "range":
        return f"{s['iqm']:.{digits}f} (range {lo:.{digits}f}–{hi:.{digits}f})"
    return f"{s['iqm']:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def fmt_p(s, interval=True):
    """P(X > Y) to 3 decimals, with its bootstrap interval where both modes have MIN_RUNS_FOR_CI runs per task."""
    if s is None:
        return "—"
    return f"{s['p']:.3f}" + (f" [{s['ci'][0]:.3f}, {s['ci'][1]:.3f}]" if interval else "")


def few_runs_note(counts):
    """A line under a statistics table that says what few runs do to the IQM and its interval (None: from
    MIN_RUNS_FOR_CI runs on)."""
    lo, hi = min(counts), max(counts)
    if lo >= rcac_runs.MIN_RUNS_FOR_CI:
        return None
    what = {1: "the IQM of 1 run is its score",
            2: "the IQM of 2 runs is their mean",
            3: "the IQM of 3 runs is their mean (trim_mean 0.25 cuts ⌊3/4⌋ = 0 runs from each end)",
            4: "the IQM of 4 runs is the mean of the middle two"}
    said = "; ".join(what[n] for n in sorted(set(counts)) if n < rcac_runs.MIN_RUNS_FOR_CI)
    few = sorted({n for n in counts if n < rcac_runs.MIN_RUNS_FOR_CI})
    who = "per mode" if hi < rcac_runs.MIN_RUNS_FOR_CI else "for some modes"
    return (f"Only {few[0]}{'' if len(few) == 1 else f'–{few[-1]}'} run{'' if few[-1] == 1 else 's'} {who}: {said}. Below "
            f"{rcac_runs.MIN_RUNS_FOR_CI} runs a mode's interval is the range of its runs, labelled (range lo–hi), "
            "not a 95 % interval: the range of n runs covers the median of their distribution with probability "
            "1 − 2^(1−n) (50 % at 2, 75 % at 3, 88 % at 4), and a bootstrap of so few runs is no wider; P(X > Y) is "
            "given without an interval there (1.000 only says that every run of X beat every run of Y).")


def print_statistics(rows, digits, lead, pois):
    """The IQM table (rows: (label, runs, scores, extra cells)) and the P(X > Y) lines under it."""
    print(f"\n| {lead} | runs | " + " | ".join(f"{SCORE_NAMES[k]}: IQM [95 % CI] or (range)" for k in rcac_runs.SCORES) + " |")
    print("|---|---|" + "---|" * len(rcac_runs.SCORES))
    for label, runs, scores in rows:
        print(f"| {label} | {runs} | " + " | ".join(fmt_ci(scores[k], digits) for k in rcac_runs.SCORES) + " |")
    for (a, b), e in pois:
        print(f"P({a} > {b}), {e['runs'][0]} vs {e['runs'][1]} runs" +
              (f" over {len(e['tasks'])} tasks" if len(e["tasks"]) > 1 else "") + ": " +
              " · ".join(f"{SCORE_NAMES[k]} {fmt_p(e[k], e['interval'])}" for k in rcac_runs.SCORES) +
              ("" if e["interval"] else f" (no interval: fewer than {rcac_runs.MIN_RUNS_FOR_CI} runs of a mode)"))


def floor_note(d):
    """ (floor 8.1e-05) beside a probe error whose file states the dither floor of J (docs/diagnostics.md)."""
    f = d.get("probe_floor")
    return f" (floor {f:.1e})" if f is not None else ""


def print_task(task, modes):
    first = next(iter(modes.values()))
    thr, grid = first["threshold"], first["grid"]
    print(f"\n{task}  (one evaluation grid for every mode: {len(grid)} point{'s' if len(grid) > 1 else ''}, "
          f"{grid[0]:,} … {grid[-1]:,} env steps)")
    print(f"| mode | seeds | final env steps | final mean | std over seeds | best mean (at) | AUC / span | env steps to {thr:.1f} |")
    print("|---|---|---|---|---|---|---|---|")
    for mode, s in modes.items():
        print(f"| {mode} | {len(s['seeds'])} | {s['final_env_steps']:,} | {s['final_mean']:.1f} | {s['final_std']:.1f} | "
              f"{s['best_mean']:.1f} ({s['best_env_steps']:,}) | {s['auc']:.1f} | "
              f"{fmt_steps(s['steps_to_threshold'], s['threshold_reach'])} |")
    if any(s["threshold_reach"] == "starts above" for s in modes.values()):
        print(f"— : the mean curve already starts at or above {thr:.1f} (its first point, the untrained policy), so "
              "the env steps to reach it mean nothing.")
    ordered = [m for m in modes]
    pois = [((a, b), modes[a]["probability_of_improvement"][b]) for i, a in enumerate(ordered) for b in ordered[i + 1:]]
    print_statistics([(m, s["runs"], s["scores"]) for m, s in modes.items()], 1, "mode", pois)
    print("IQM: the mean of the runs' scores with ⌊n/4⌋ cut from each end (rliable's trim_mean 0.25); [95 % CI]: percentile "
          f"interval of {rcac_runs.BOOTSTRAP_RESAMPLES:,} bootstrap resamples of the runs (seed "
          f"{rcac_runs.BOOTSTRAP_SEED}), from {rcac_runs.MIN_RUNS_FOR_CI} runs on; (range): the runs' lowest and "
          "highest score, below that; P(X > Y): the share of run pairs where X scores higher, ties ½.")
    note = few_runs_note([s["runs"] for s in modes.values()])
    if note:
        print(note)
    diag = {mode: s["diagnostics"] for mode, s in modes.items() if s["diagnostics"]}
    if diag:
        print("\n| mode | at env steps | coverage | coverage π_task | coverage π_cure | probe error | "
              "r_cure π_task | r_cure π_cure | r_cure random | r_cure reset |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for mode, d in diag.items():
            print(f"| {mode} | {d['env_steps']:,} | {or_dash(d['coverage'], 3)} | {or_dash(d['coverage_task'], 3)} | "
                  f"{or_dash(d['coverage_cure'], 3)} | {or_dash(d['probe_error'], 5)}{floor_note(d)} | "
                  f"{with_se(d, 'rcure_task', 'rcure_se_task', 'distinct_task')} | "
                  f"{with_se(d, 'rcure_cure', 'rcure_se_cure', 'distinct_cure')} | "
                  f"{with_se(d, 'rcure_random', 'rcure_se_random', 'distinct_random')} | "
                  f"{with_se(d, 'rcure_reset', 'rcure_se_reset', 'distinct_reset')} |")
        if any(d["rcure_new_task"] is not None for d in diag.values()):
            print("\n| mode | at env steps | r_cure newest frame π_task | π_cure | random | reset |")
            print("|---|---|---|---|---|---|")
            for mode, d in diag.items():
                print(f"| {mode} | {d['env_steps']:,} | {with_se(d, 'rcure_new_task', 'rcure_new_se_task', 'distinct_task')} | "
                      f"{with_se(d, 'rcure_new_cure', 'rcure_new_se_cure', 'distinct_cure')} | "
                      f"{with_se(d, 'rcure_new_random', 'rcure_new_se_random', 'distinct_random')} | "
                      f"{with_se(d, 'rcure_new_reset', 'rcure_new_se_reset', 'distinct_reset')} |")
            print("r_cure on the newest frame: J over o's newest frame alone (the frame the action that led to o "
                  "produced), booked the same way; the whole-stack split above mixes in two older frames that earlier "
                  "actions, drawn by coins of their own, produced.")
        if any(d.get("rcure_se_task") is not None for d in diag.values()):
            print("r_cure m ± se (k): the mean over the sampled transitions since the previous row, its standard error "
                  "with the k distinct states behind it as the units (a state sampled many times counts once); over "
                  "seeds the mean of the seeds' means, sqrt(Σ se²) / seeds and the mean k (within-window errors only: "
                  "the spread between seeds is not in them), docs/diagnostics.md.")
        if any(d["mixed_labelling"] for d in diag.values()):
            print("A mode whose runs mix the older labelling (files without the r_cure reset column) with the newer "
                  "shows no π_task / π_cure / random r_cure: a mean of two different measures; compare them apart.")
        if any(d["rcure_reset"] is None and not d["mixed_labelling"] for d in diag.values()):
            print("r_cure by source of files without the r_cure reset column was booked under the action taken at o "
                  "(the older labelling, a coin independent of o): its π_task / π_cure split measures nothing "
                  "(docs/diagnostics.md).")
        if any(d["excl_cure_p"] is not None for d in diag.values()):
            print("\n| mode | at env steps | matched states | only π_task matched | only π_cure matched (sd) | "
                  "only π_cure, shuffled labels | p |")
            print("|---|---|---|---|---|---|---|")
            for mode, d in diag.items():
                sd = "" if d["excl_cure_matched_sd"] is None else f" ({d['excl_cure_matched_sd']:.4f})"
                p = "—" if d["excl_cure_p"] is None else ", ".join(f"{v:.3f}" for v in d["excl_cure_p"])
                print(f"| {mode} | {d['env_steps']:,} | {count(d['states_matched'])} | "
                      f"{or_dash(d['excl_task_matched'], 4)} | {or_dash(d['excl_cure_matched'], 4)}"
                      f"{sd if d['excl_cure_matched'] is not None else ''} | {or_dash(d['excl_cure_null'], 4)} | "
                      f"{p} |")
            print("\"π_cure goes where π_task does not\" is read from this table only: the share of the grid's cells "
                  "only π_cure visited with both policies subsampled to the same count (mean over 20 draws), against "
                  "the same statistic with the policy labels shuffled among the pooled transitions (20 shuffles); p: "
                  "each run's permutation p-value, (1 + shuffles at or above) / 21, never below 0.048, in seed order "
                  "(never averaged); the shares are means over seeds (docs/diagnostics.md).")
        detail = ("states_task", "states_cure", "coverage_task_only", "coverage_cure_only", "states_matched",
                  "coverage_task_matched", "coverage_cure_matched")
        if not any(d[k] is not None for d in diag.values() for k in detail):
            return  # diagnostics.csv files written before these columns: nothing to show
        print("\n| mode | at env steps | states π_task | states π_cure | coverage only π_task | coverage only π_cure | "
              "matched states | coverage π_task matched | coverage π_cure matched |")
        print("|---|---|---|---|---|---|---|---|---|")
        for mode, d in diag.items():
            print(f"| {mode} | {d['env_steps']:,} | {count(d['states_task'])} | {count(d['states_cure'])} | "
                  f"{or_dash(d['coverage_task_only'], 3)} | {or_dash(d['coverage_cure_only'], 3)} | "
                  f"{count(d['states_matched'])} | {or_dash(d['coverage_task_matched'], 3)} | "
                  f"{or_dash(d['coverage_cure_matched'], 3)} |")


def print_aggregate(agg, result):
    modes = agg["modes"]
    tasks = sorted({t for e in modes.values() for t in e["tasks"]})
    print(f"\nall {len(tasks)} tasks (scores / each task's maximum return, 1 000 for the DMC tasks; every mode over "
          "the tasks it ran)")
    pois = [(tuple(k.split(">")), e) for k, e in agg["probability_of_improvement"].items()
            if rank(k.split(">")[0]) < rank(k.split(">")[1])]
    print_statistics([(f"{m} ({len(e['tasks'])} task{'' if len(e['tasks']) == 1 else 's'})", e["runs"], e) for m, e in modes.items()], 3, "mode", pois)
    print("Intervals: stratified bootstrap (each task's runs resampled within the task; the pooled scores' range "
          f"below {rcac_runs.MIN_RUNS_FOR_CI} runs), "
          f"{agg['bootstrap']['resamples']:,} resamples, seed {agg['bootstrap']['seed']}; P(X > Y) averaged over the "
          "tasks both ran.")
    note = few_runs_note([s["runs"] for t in result.values() for s in t.values()])
    if note:
        print("Per task: " + note[0].lower() + note[1:])
    if len({tuple(e["tasks"]) for e in modes.values()}) > 1:
        print("The modes ran different tasks: their aggregate IQMs are over different tasks and do not compare.")


def main():
    rcac_runs.end_quietly_on_a_closed_pipe()
    p = argparse.ArgumentParser(prog="rcac-compare", description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", help="run directories, or folders holding them")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--threshold", type=float, help="return threshold for 'env steps to reach'")
    g.add_argument("--threshold-frac", type=float, default=0.8,
                   help="threshold as a fraction of the task's best final mean (default 0.8)")
    p.add_argument("--at", type=int, help="use only the evaluations up to this many env steps")
    p.add_argument("--json", action="store_true", help="print JSON instead of tables")
    p.add_argument("--allow-duplicates", action="store_true",
                   help="pool runs that share a (task, mode, seed) instead of refusing them")
    args = p.parse_args()
    try:
        result, agg = compare(args.runs, args.threshold, args.threshold_frac, args.at, args.allow_duplicates)
    except rcac_runs.RunError as e:
        print(f"rcac-compare: {e}", file=sys.stderr)
        sys.exit(2)
    if args.json:
        for task in result.values():
            for s in task.values():
                s.pop("grid"), s.pop("mean_curve")
        print(json.dumps(dict(result, aggregate=agg), indent=2))
        return
    for task, modes in result.items():
        print_task(task, modes)
    if len(result) > 1:
        print_aggregate(agg, result)


if __name__ == "__main__":
    main()
