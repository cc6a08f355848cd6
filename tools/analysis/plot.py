# plot.py — the body of rcac-plot, run through its entry point tools/rcac-plot (never on its own).
"""rcac-plot — evaluation return against env steps for rcac runs, one panel per task (like the paper's Figure 2),
one line per mode (rcac vs sac_ae vs state) with the mean over seeds and a shaded band of ± one std over seeds;
optional published reference points. Also draws a gallery grid (frames, reconstructions, r_cure) from a folder
written by `rcac-inspect --frames`.

  rcac-plot RUN_OR_FOLDER... [-o FILE.png] [--reference CSV] [--title T] [--summary FILE.json]
            [--metric return|COLUMN] [--by KEY]
  rcac-plot --gallery FRAMES_DIR [-o FILE.png]
  rcac-plot --video RUN/video/eval-N [--every K] [-o FILE.png]   (a strip of every K-th frame of an evaluation video)

--metric draws a curiosity diagnostic of diagnostics.csv (coverage, coverage_task, coverage_cure, coverage_task_only,
coverage_cure_only, coverage_task_matched, coverage_cure_matched, states_task, states_cure, states_matched,
probe_error, rcure_task, rcure_cure, rcure_random, rcure_reset, and the same on the newest frame alone:
rcure_new_task, rcure_new_cure, rcure_new_random, rcure_new_reset, ...) or a column of train.csv (critic_loss,
rcure_mean, q_mean, ...) instead of the evaluation return; π_cure's columns draw no line for a mode without π_cure
(sac_ae), and a column older files lack draws no line for their group. train.csv rows of seeds logged at different
env steps are interpolated onto one step grid (rcac_runs.resampled). --by groups the lines by another config key
(e.g. precision) instead of the mode. The reference CSV has the columns task,mode,env_steps,return
(a label column is optional). r_cure by source (rcure_task, rcure_cure, rcure_random) of files written before the
rcure_reset column was booked under the action taken at o, a coin independent of o: those lines are marked "old
labelling" and a warning says what they mean (rcure_random was then the states where the warm-up acted, not those
it led to). A (task, mode, seed) found twice is refused unless --allow-duplicates; bad input exits 2. Never writes into a run."""

import argparse
import csv
import json
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.realpath(__file__)))
import rcac_runs  # noqa: E402

COLORS = {"rcac": "#d62728", "sac_ae": "#1f77b4", "state": "#2ca02c"}


def load_reference(path):
    refs = {}
    with open(path, newline="", encoding="utf-8") as f:
        for row in csv.DictReader(f):
            try:
                refs.setdefault(row["task"], []).append(
                    (row.get("label") or row["mode"], row["mode"], int(float(row["env_steps"])), float(row["return"])))
            except (KeyError, ValueError) as e:
                raise rcac_runs.RunError(f"{path}: bad reference row {row} ({e})")
    return refs


def plot_curves(args, plt):
    runs = rcac_runs.find_runs(args.runs)
    groups = rcac_runs.group(runs, args.by)  # first: it names a --by key a run lacks
    if not args.allow_duplicates:
        rcac_runs.refuse_duplicates(runs, args.by)
    tasks = sorted({task for task, _ in groups})
    refs = load_reference(args.reference) if args.reference else {}
    cols = min(4, len(tasks))
    rows = (len(tasks) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.3 * rows), squeeze=False)
    summary = {"output": args.output, "panels": []}
    drawn = 0
    for k, task in enumerate(tasks):
        ax = axes[k // cols][k % cols]
        panel = {"task": task, "series": []}
        for (t, mode), members in groups.items():
            if t != task:
                continue
            if args.metric in rcac_runs.CURE_COLUMNS and not rcac_runs.cure_acted(members):
                continue  # no π_cure (sac_ae): a line at 0 would read as "covers nothing"
            if rcac_runs.on_eval_grid(args.metric) and args.metric != "return":
                lacking = [r for r in members if not rcac_runs.has_column(r, args.metric)]
                if lacking and all(rcac_runs.has_diagnostics(r) for r in lacking):
                    # written before the column existed: no line, not a line at 0
                    panel.setdefault("missing", []).append({args.by: mode, "runs": [r.path for r in lacking]})
                    continue
            grid, curves = rcac_runs.aligned(members, args.metric)
            if not grid:
                continue
            drawn += 1
            stats = [rcac_runs.mean_std([c[i] for c in curves]) for i in range(len(grid))]
            mean = [m for m, _ in stats]
            std = [s for _, s in stats]
            color = COLORS.get(mode) if args.by == "mode" else None
            name = mode if args.by == "mode" else f"{args.by}: {mode}"
            # A curve of one evaluation is a point: drawn as a marker (a line through one point draws nothing).
            marker = "o" if len(grid) == 1 else None
            old = args.metric in rcac_runs.RELABELLED and [r.path for r in members if rcac_runs.old_labelling(r)]
            if old and len(old) < len(members):  # both labellings in one group: a mean of two measures, no line
                panel.setdefault("mixed_labelling", []).append({args.by: mode, "old": old})
                print(f"rcac-plot: {task} {mode}: no line for '{args.metric}': its runs mix the old labelling ("
                      + ", ".join(old) + ") with the new; plot them apart", file=sys.stderr)
                continue
            if old:
                panel.setdefault("old_labelling", []).append({args.by: mode, "runs": old})
            ax.plot(grid, mean, label=f"{name} ({len(members)} seed{'s' if len(members) > 1 else ''})" +
                    (", old labelling" if old else ""), color=color, marker=marker, linestyle=":" if old else None)
            if len(members) > 1:
                ax.fill_between(grid, [m - s for m, s in zip(mean, std)], [m + s for m, s in zip(mean, std)],
                                alpha=0.25, color=color, linewidth=0)
            panel["series"].append({args.by: mode, "metric": args.metric, "seeds": [r.seed for r in members],
                                    "env_steps": grid, "mean": mean,
                                    "std": std, "marker": marker})
        for label, mode, steps, ret in refs.get(task, []):
            ax.scatter([steps], [ret], marker="*", s=90, color=COLORS.get(mode, "black"), edgecolor="black",
                       zorder=5, label=f"{label} (published)")
            panel.setdefault("reference", []).append({"label": label, "mode": mode, "env_steps": steps, "return": ret})
        ax.set_title(task)
        ax.set_xlabel("env steps")
        ax.set_ylabel("evaluation return" if args.metric == "return" else args.metric)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best")
        summary["panels"].append(panel)
    if not drawn:
        print(f"rcac-plot: no line for '{args.metric}': " +
              ("the runs' diagnostics.csv files were written before that column existed"
               if any(p.get("missing") for p in summary["panels"]) else
               "no group's runs share a point (or, for a π_cure column, no group's π_cure acted)"), file=sys.stderr)
    old = [r for p in summary["panels"] for o in p.get("old_labelling", []) for r in o["runs"]]
    if old:
        print(f"rcac-plot: {len(old)} run{'s' if len(old) > 1 else ''} booked r_cure by source under the action taken "
              "at o (diagnostics.csv without rcure_reset, dotted and marked 'old labelling'): that source is a coin "
              "drawn independently of o, so their π_task / π_cure split measures nothing, and their rcure_random "
              "is the states where the warm-up acted, not those it led to: " + ", ".join(old), file=sys.stderr)
    for k in range(len(tasks), rows * cols):
        fig.delaxes(axes[k // cols][k % cols])
    if args.title:
        fig.suptitle(args.title)
    fig.tight_layout()
    fig.savefig(args.output, dpi=args.dpi)
    summary["axes"] = [ax.get_title() for ax in fig.axes]
    return summary


def no_nan(x):
    """The summary with every nan (a point not measured) as null, so that it stays JSON."""
    if isinstance(x, float) and x != x:
        return None
    if isinstance(x, dict):
        return {k: no_nan(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [no_nan(v) for v in x]
    return x


def plot_gallery(args, plt):
    import matplotlib.image as mpimg

    d = args.gallery
    index = os.path.join(d, "gallery.csv")
    if not os.path.exists(index):
        raise rcac_runs.RunError(f"{d}: no gallery.csv (write one with rcac-inspect RUN --frames {d})")
    with open(index, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        raise rcac_runs.RunError(f"{index}: no items")
    fig, axes = plt.subplots(2, len(rows), figsize=(1.6 * len(rows), 3.6), squeeze=False)
    for i, row in enumerate(rows):
        frame = mpimg.imread(os.path.join(d, f"item-{int(row['row'])}-frame.png"))
        recon = mpimg.imread(os.path.join(d, f"item-{int(row['row'])}-reconstruction.png"))
        rank = int(row["rank"])
        axes[0][i].imshow(frame)
        axes[0][i].set_title(("sample" if rank == 0 else f"top r_cure #{rank}") + f"\nr_cure {float(row['r_cure']):.4f}",
                             fontsize=7)
        axes[1][i].imshow(recon)
        axes[1][i].set_title("reconstruction", fontsize=7)
        for ax in (axes[0][i], axes[1][i]):
            ax.set_xticks([])
            ax.set_yticks([])
    fig.suptitle(f"learner batch at update {rows[0]['update']}: observation (top) and decoder reconstruction (bottom)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(args.output, dpi=args.dpi)
    return {"output": args.output, "items": len(rows), "axes": len(fig.axes)}


def plot_video(args, plt):
    import matplotlib.image as mpimg

    d = args.video
    frames = sorted(f for f in os.listdir(d) if f.startswith("frame-") and f.endswith(".png")) if os.path.isdir(d) else []
    if not frames:
        raise rcac_runs.RunError(f"{d}: no frame-NNNNN.png files (an evaluation video folder of a run with eval_video: true)")
    picked = frames[:: max(1, args.every)]
    cols = min(10, len(picked))
    rows = (len(picked) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(1.3 * cols, 1.45 * rows), squeeze=False)
    for k, ax in enumerate(ax for row in axes for ax in row):
        ax.set_xticks([])
        ax.set_yticks([])
        if k < len(picked):
            ax.imshow(mpimg.imread(os.path.join(d, picked[k])))
            ax.set_title(f"step {int(picked[k][6:11])}", fontsize=7)
        else:
            ax.axis("off")
    fig.suptitle(f"{os.path.basename(os.path.normpath(d))}: episode 0, every {max(1, args.every)}th agent step", fontsize=9)
    fig.tight_layout()
    fig.savefig(args.output, dpi=args.dpi)
    return {"output": args.output, "frames": len(picked), "axes": len(fig.axes)}


def main():
    rcac_runs.end_quietly_on_a_closed_pipe()
    p = argparse.ArgumentParser(prog="rcac-plot", description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("runs", nargs="*", help="run directories, or folders holding them")
    p.add_argument("-o", "--output", default="rcac-plot.png", help="the PNG to write (default: %(default)s)")
    p.add_argument("--reference", help="CSV of published points: task,mode,env_steps,return[,label]")
    p.add_argument("--title", help="a title over the panels")
    p.add_argument("--metric", default="return", help="return (eval.csv), a diagnostic (coverage, probe_error, ...) or a "
                   "train.csv column, e.g. critic_loss (default: %(default)s)")
    p.add_argument("--by", default="mode", help="the config key whose values make the lines (default: mode)")
    p.add_argument("--summary", help="also write what was drawn (panels, series, numbers) as JSON to this file")
    p.add_argument("--gallery", help="draw the gallery grid of an `rcac-inspect --frames` folder instead")
    p.add_argument("--video", help="draw a strip of an evaluation video folder (<run>/video/eval-N) instead")
    p.add_argument("--every", type=int, default=10, help="with --video: every K-th frame (default 10)")
    p.add_argument("--dpi", type=int, default=110, help="the PNG's resolution (default: %(default)s)")
    p.add_argument("--allow-duplicates", action="store_true",
                   help="pool runs that share a (task, mode, seed) instead of refusing them")
    args = p.parse_args()
    if not args.runs and not args.gallery and not args.video:
        p.error("name at least one run directory (or --gallery DIR, or --video DIR)")
    try:
        import matplotlib
    except ImportError:
        sys.exit("rcac-plot: matplotlib is missing: run tools/setup.sh (it installs python3-matplotlib)")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    try:
        if args.gallery:
            summary = plot_gallery(args, plt)
        elif args.video:
            summary = plot_video(args, plt)
        else:
            summary = plot_curves(args, plt)
    except rcac_runs.RunError as e:
        print(f"rcac-plot: {e}", file=sys.stderr)
        sys.exit(2)
    if args.summary:
        with open(args.summary, "w", encoding="utf-8") as f:
            json.dump(no_nan(summary), f, indent=2)
    print(f"rcac-plot: wrote {args.output}")


if __name__ == "__main__":
    main()
