# compare.py — the body of rcac-compare, run through its entry point tools/rcac-compare (the docstring below is its --help).
"""rcac-compare — the numbers behind the paper's claims, one table per task and one row per mode: final and best
mean evaluation return (over seeds), the std over seeds of the final return, the area under the mean curve (divided
by its env-step span: the mean return over training), and the env steps at which the mean curve first reaches a
threshold.

  rcac-compare RUN_OR_FOLDER... [--threshold R | --threshold-frac F] [--at STEPS] [--json]
--at STEPS: only the evaluations up to STEPS env steps (an unfinished grid's modes compared at one point).

--threshold R: an absolute return; --threshold-frac F (default 0.8): F × the best final mean of the task's modes.
Curves of several seeds are aligned on the evaluation grid (rcac_runs.py). Never writes into a run."""

import argparse
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
import rcac_runs  # noqa: E402


def compare(paths, threshold=None, threshold_frac=0.8, at=None):
    groups = rcac_runs.group(rcac_runs.find_runs(paths))
    out = {}
    for task in sorted({t for t, _ in groups}):
        members = {mode: runs for (t, mode), runs in groups.items() if t == task}
        finals = {mode: rcac_runs.summarize(runs, at=at)["final_mean"] for mode, runs in members.items()}
        thr = threshold if threshold is not None else threshold_frac * max(finals.values())
        out[task] = {mode: rcac_runs.summarize(runs, thr, at) for mode, runs in sorted(members.items())}
    return out


def fmt_steps(v):
    return "never" if v is None else f"{v:,}"


def or_dash(v, digits):
    """A diagnostic, or — where the mode has none (π_cure's columns of sac_ae)."""
    return "—" if v is None else f"{v:.{digits}f}"


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("runs", nargs="+", help="run directories, or folders holding them")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--threshold", type=float, help="return threshold for 'env steps to reach'")
    g.add_argument("--threshold-frac", type=float, default=0.8,
                   help="threshold as a fraction of the task's best final mean (default 0.8)")
    p.add_argument("--at", type=int, help="use only the evaluations up to this many env steps")
    p.add_argument("--json", action="store_true", help="print JSON instead of tables")
    args = p.parse_args()
    try:
        result = compare(args.runs, args.threshold, args.threshold_frac, args.at)
    except rcac_runs.RunError as e:
        sys.exit(f"rcac-compare: {e}")
    if args.json:
        for task in result.values():
            for s in task.values():
                s.pop("grid"), s.pop("mean_curve")
        print(json.dumps(result, indent=2))
        return
    for task, modes in result.items():
        thr = next(iter(modes.values()))["threshold"]
        print(f"\n{task}")
        print(f"| mode | seeds | final env steps | final mean | std over seeds | best mean (at) | AUC / span | env steps to {thr:.1f} |")
        print("|---|---|---|---|---|---|---|---|")
        for mode, s in modes.items():
            print(f"| {mode} | {len(s['seeds'])} | {s['final_env_steps']:,} | {s['final_mean']:.1f} | {s['final_std']:.1f} | "
                  f"{s['best_mean']:.1f} ({s['best_env_steps']:,}) | {s['auc']:.1f} | {fmt_steps(s['steps_to_threshold'])} |")
        diag = {mode: s["diagnostics"] for mode, s in modes.items() if s["diagnostics"]}
        if diag:
            print("\n| mode | at env steps | coverage | coverage π_task | coverage π_cure | probe error | "
                  "r_cure π_task | r_cure π_cure | r_cure random |")
            print("|---|---|---|---|---|---|---|---|---|")
            for mode, d in diag.items():
                print(f"| {mode} | {d['env_steps']:,} | {d['coverage']:.3f} | {d['coverage_task']:.3f} | "
                      f"{or_dash(d['coverage_cure'], 3)} | {d['probe_error']:.5f} | {d['rcure_task']:.5f} | "
                      f"{or_dash(d['rcure_cure'], 5)} | {d['rcure_random']:.5f} |")


if __name__ == "__main__":
    main()
