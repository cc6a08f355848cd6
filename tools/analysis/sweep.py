# sweep.py — the body of rcac-sweep, run through its entry point tools/rcac-sweep (never on its own).
"""rcac-sweep — a grid of rcac runs under one folder: one run directory per cell (task × mode × seed), started
through rcac-train or rcac-launch, J at a time with the machine's threads split between them. A cell that finished
is skipped, an interrupted one resumes from its newest checkpoint, Ctrl-C (SIGINT, SIGTERM, SIGHUP) stops every
child cleanly (each writes its checkpoint; the exit status is 1 if a cell failed, else 0) and the next call goes
on. One progress line for the whole grid; an index, sweep.csv (cell, run_dir, state, env_steps, last_eval), kept
up to date in the folder.

  rcac-sweep GRID.yaml [--out DIR] [--jobs J] [--dry-run] [--status] [--export DIR]
  rcac-sweep GRID.yaml --out DIR --slurm [--partition P] [--time T] [--cpus-per-task C] [--ranks N] [--max-running K]
             [--sbatch-arg ARG ...] [--dry-run]

--export DIR copies what a result needs and nothing more — sweep.csv (its run_dir naming the cell folders beside
it) and each cell's config.yaml, eval.csv, train.csv and diagnostics.csv, never checkpoints, replay files or logs —
into DIR/<cell>/ (e.g. docs/results/<grid> to commit), while the sweep runs or after it; it runs nothing.

The grid file's keys: tasks, modes, seeds (lists), num_env_steps, runner (train | launch; default train), actors
(launch only), set (a map of config keys to values, applied to every cell). A grid with an unknown key, task or
mode, or a `set` key or value the binaries refuse, is refused before anything starts, naming it; so is a grid
whose `set` (or `actors`) differs from the config.yaml of a cell already in the folder, per cell and key. rcac-plot and
rcac-compare read the folder as it is. Never touches a run directory outside the folder."""

import argparse
import os
import shutil
import signal
import subprocess
import sys
import time

import yaml

import slurm  # the cluster runner; it imports grid_cells, never this module
from grid_cells import (COLUMNS, STOPS, GridError, classify, cells_of, clear_unstarted, find_binary, fmt_duration, folder_holder,
                        load_grid, lock_sweep_folder, read_rows, say, stop_with_parent, write_csv, write_index, yaml_value)

def check_with_binary(grid, cells, binary):
    """The binary's own validation of every `set` key and value (and each task/mode pairing), via --print-config."""
    for c in cells:
        cmd = c.command(binary, 1)
        if "--resume" in cmd:
            continue
        r = subprocess.run(cmd[:-1] + ["--print-config"], capture_output=True, text=True)
        if r.returncode != 0:
            raise GridError(f"cell {c.name}: {r.stderr.strip() or r.stdout.strip()}")


# Keys the sweep itself sets per call, not the grid's content: a cell started with other values is the same cell.
SWEEP_SET_KEYS = {"num_env_steps", "threads"}


def same_value(a, b):
    """Config values equal as a run would read them (1 and 1.0, 1e-3 and 0.001 are one value)."""
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return float(a) == float(b)
    return str(a) == str(b)


def check_cells_match_grid(grid, cells, binary):
    """Every started cell (its config.yaml exists) against the grid: the configuration the grid gives that cell,
    resolved by the binary as a fresh cell's would be (`--print-config`: defaults, task files, `set`, kernel names
    such as auto), compared key by key with the cell's own config.yaml (keys an older rcac did not write are left
    out; num_env_steps and threads are the sweep's to set), and the runner that made the cell (its launch.log or
    train.log). A changed grid run into the same folder would otherwise skip its "done" cells, or resume cells of
    another configuration, saying nothing. GridError naming each cell and key."""
    wrong = []
    for c in cells:
        path = os.path.join(c.run_dir, "config.yaml")
        if not os.path.exists(path):
            continue
        try:
            with open(path, encoding="utf-8") as f:
                saved = yaml.safe_load(f) or {}
        except (OSError, yaml.YAMLError) as e:
            raise GridError(f"cell {c.name}: {path} cannot be read ({e})")
        fresh_cmd = [binary, "--task", c.task, "--mode", c.mode, "--seed", str(c.seed), "--run-dir", c.run_dir,
                     "--set", f"num_env_steps={grid['num_env_steps']}"]
        for k, v in grid["set"].items():
            fresh_cmd += ["--set", f"{k}={yaml_value(v)}"]
        if grid["runner"] == "launch" and "actors" in grid:
            fresh_cmd += ["--actors", str(grid["actors"])]
        r = subprocess.run(fresh_cmd + ["--print-config"], capture_output=True, text=True)
        if r.returncode != 0:
            raise GridError(f"cell {c.name}: {r.stderr.strip() or r.stdout.strip()}")
        want = yaml.safe_load(r.stdout) or {}
        diffs = [f"{k}: the grid gives {yaml_value(want[k])}, the cell ran {yaml_value(saved[k])}"
                 for k in want if k in saved and k not in SWEEP_SET_KEYS and not same_value(want[k], saved[k])]
        made_by = ("launch" if os.path.exists(os.path.join(c.run_dir, "launch.log")) else
                   "train" if os.path.exists(os.path.join(c.run_dir, "train.log")) else None)
        if made_by and made_by != grid["runner"]:
            diffs.append(f"runner: the grid gives {grid['runner']}, the cell was run by rcac-{made_by}")
        if diffs:
            wrong.append(f"  {c.name}: " + "; ".join(diffs))
    if wrong:
        raise GridError("the grid differs from the cells already in this folder, which would be skipped as done or "
                        "resumed as they are:\n" + "\n".join(wrong) +
                        "\nrun the changed grid into another folder (--out DIR), or restore the grid's values")


class Sweep:
    def __init__(self, grid, out, jobs):
        self.grid, self.out, self.jobs = grid, out, jobs
        self.cells = cells_of(grid, out)
        self.stop_signal = 0
        self.threads = max(1, (os.cpu_count() or 1) // jobs)

    def run_order(self):
        """The cells left to run, in the order they start: interrupted ones first (a grid continued on a later day
        finishes what it began before it starts new cells), then the pending ones in grid order. Call classify()."""
        left = [c for c in self.cells if c.state != "done"]
        return [c for c in left if c.state == "interrupted"] + [c for c in left if c.state != "interrupted"]

    def classify(self):
        classify(self.cells)

    def start(self, c, binary):
        if os.path.isdir(c.run_dir) and not c.checkpoints() and not clear_unstarted(c.run_dir):
            # Started before and stopped before its first checkpoint: nothing to resume, so it starts afresh — unless
            # another process has just taken it, which then runs it.
            c.holder, c.state = folder_holder(c.run_dir) or "another process", "running"
            self.say_elsewhere(c, sys.stdout.isatty())
            return True
        os.makedirs(os.path.dirname(c.log), exist_ok=True)
        cmd = c.command(binary, self.threads)
        env = dict(os.environ, OMP_NUM_THREADS=str(c.threads(self.threads)))
        # A stop that arrives while the child is being started (after the fork, before c.proc holds it) would find
        # no child to forward to: the stop signals are blocked until c.proc is set, and the handler, run when they
        # are unblocked, forwards to it. A stop handled before the block starts nothing.
        old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, STOPS)
        try:
            if self.stop_signal:
                return False
            with open(c.log, "a", encoding="utf-8") as log:
                log.write(f"$ {' '.join(cmd)}\n")
                log.flush()
                c.proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                          env=env, start_new_session=True,  # our signal handler forwards stops, once
                                          preexec_fn=stop_with_parent)
            c.state, c.stop_sent = "running", False
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
        if self.stop_signal:  # belt and braces: the handler ran before c.proc was set, by whatever path
            self.forward_stop(c)
        return True

    def progress(self):
        done = sum(c.state == "done" for c in self.cells)
        running = sum(c.state == "running" for c in self.cells)
        left = len(self.cells) - done - running
        total = self.grid["num_env_steps"] * len(self.cells)
        steps = sum(min(c.env_steps, self.grid["num_env_steps"]) for c in self.cells)
        elapsed = time.monotonic() - self.t0
        gained = steps - self.steps0
        eta = (total - steps) / (gained / elapsed) if gained > 0 and elapsed > 0 else None
        return (f"cells done {done} / running {running} / left {left} | env steps {steps:,}/{total:,} | "
                f"ETA {fmt_duration(eta)}")

    def run(self, binary):
        self.classify()
        self.t0, self.steps0 = time.monotonic(), sum(c.env_steps for c in self.cells)
        todo = self.run_order()
        if not todo:
            say(f"rcac-sweep: every cell of {self.out} is done ({len(self.cells)} cells); nothing to run")
            write_index(self.out, self.cells)
            return 0
        say(f"rcac-sweep: {len(self.cells)} cells in {self.out}, {len(todo)} to run ({sum(c.state == 'interrupted' for c in todo)}"
            f" to resume), {self.jobs} at a time with {self.threads} thread(s) each; logs in {self.out}/logs")
        tty, last_line, last_probe = sys.stdout.isatty(), 0.0, time.monotonic()
        failed = 0
        for c in self.cells:
            if c.holder:
                self.say_elsewhere(c, tty)
        while True:
            for c in todo:
                if self.stop_signal or sum(x.proc is not None for x in self.cells) >= self.jobs:
                    break
                if c.state in ("pending", "interrupted"):
                    c.holder = folder_holder(c.run_dir) if os.path.isdir(c.run_dir) else None
                    if c.holder:  # taken since classify() by another runner (a Slurm task, a second sweep)
                        c.state = "running"
                        self.say_elsewhere(c, tty)
                    elif not self.start(c, binary):
                        break
            for c in self.cells:
                if c.proc is None or c.proc.poll() is None:
                    continue
                code, c.proc = c.proc.returncode, None
                c.read_progress()
                c.holder = folder_holder(c.run_dir) if code == 2 else None
                if code == 0 and c.finished():
                    c.state = "done"
                elif c.holder:  # refused: another process took the folder between our look and the child's start
                    c.state = "running"
                    self.say_elsewhere(c, tty)
                elif (c.stop_sent or self.stop_signal) and code in (0, -signal.SIGINT, -signal.SIGTERM, -signal.SIGHUP):
                    # stopped by us, or by the same signal reaching it directly (a cgroup-wide SIGTERM, a hangup);
                    # killed by it if it came before the child set up its handler: nothing was written yet, so the
                    # cell resumes or starts afresh next time
                    c.state = "interrupted"
                elif code == 0:
                    # It ended by itself short of num_env_steps: started again it would end the same way, forever.
                    c.state, failed = "failed", failed + 1
                    last = c.last_evaluation()
                    say(("\n" if tty else "") + f"rcac-sweep: cell {c.name} exited 0 but its last evaluation is at "
                        f"{'no' if last is None else f'{last:,}'} env steps, short of num_env_steps "
                        f"{self.grid['num_env_steps']:,} (a binary that does not evaluate at the end of a run?); "
                        f"not restarted — see {c.log} and {c.run_dir}")
                else:
                    c.state, failed = "failed", failed + 1
                    say(("\n" if tty else "") + f"rcac-sweep: cell {c.name} failed (exit {code}); see {c.log} and "
                        f"{c.run_dir}")
            now = time.monotonic()
            for c in self.cells:
                if c.state == "running":
                    c.read_progress()
                if c.holder and c.proc is None and now - last_probe >= 30:
                    # Run elsewhere: once its holder lets go, the cell is done, or this sweep may resume it.
                    c.holder = folder_holder(c.run_dir)
                    if not c.holder:
                        c.state = "done" if c.finished() else "interrupted" if c.checkpoints() else "pending"
            if now - last_probe >= 30:
                last_probe = now
            write_index(self.out, self.cells)
            running = any(c.proc is not None for c in self.cells)
            if not running and (self.stop_signal or not any(c.state in ("pending", "interrupted") for c in todo)):
                break
            if tty:
                say("\r\033[K" + self.progress() + (" | stopping" if self.stop_signal else ""), end="")
            elif now - last_line >= 30:
                say(self.progress())
                last_line = now
            time.sleep(0.5)
        if tty:
            say("")
        say("rcac-sweep: " + self.progress().split(" | ETA")[0])
        held = [c for c in self.cells if c.holder and c.proc is None]
        if held:
            say(f"rcac-sweep: {len(held)} cell{'s are' if len(held) > 1 else ' is'} run by another process, not by "
                "this sweep: " + "; ".join(f"{c.name} by {c.holder}" for c in held) +
                " — run the same command again once it has stopped to go on with it")
        if self.stop_signal:
            say(f"rcac-sweep: stopped by {signal.Signals(self.stop_signal).name}; every running cell wrote its "
                f"checkpoint — run the same command again to go on" +
                (f"; {failed} cell{'s' if failed > 1 else ''} failed (exit status 1)" if failed else ""))
        return 1 if failed else 0

    def say_elsewhere(self, c, tty):
        say(("\n" if tty else "") + f"rcac-sweep: {c.name} is run by another process ({c.holder}): left to it")

    def forward_stop(self, c):
        """SIGINT to a running child (it stops cleanly: checkpoint, exit 0), once."""
        if c.proc is not None and not c.stop_sent and c.proc.poll() is None:
            try:
                c.proc.send_signal(signal.SIGINT)
                c.stop_sent = True
            except ProcessLookupError:
                pass

    def on_signal(self, sig, _frame):
        if self.stop_signal:
            return
        self.stop_signal = sig
        for c in self.cells:
            self.forward_stop(c)


EXPORTED = ("config.yaml", "eval.csv", "train.csv", "diagnostics.csv")


def current_index(grid, out):
    """The grid's cells with their states as their own files say now, so that --status and --export never read a
    stale index: done / interrupted / pending from each folder, running where a live rcac-train or rcac-launch holds
    it (on any host sharing the folder), Slurm's view on top where the grid was submitted there (slurm.overlay), and
    a local sweep's failures from its sweep.csv. Returns (cells, notes)."""
    if not os.path.isdir(out):
        raise GridError(f"{out} holds no sweep (no such folder: nothing has run there)")
    cells = cells_of(grid, out)
    classify(cells)
    notes = slurm.overlay(cells, out)
    before = {r.get("cell"): r for r in read_rows(os.path.join(out, "sweep.csv"))}
    for c in cells:
        r = before.get(c.name)
        if r and r.get("state") == "failed" and c.state in ("pending", "interrupted") and not slurm.tracked(out, c):
            c.state = "failed"  # the local runner's record: nothing in the folder itself says so
        if c.holder:
            notes.append(f"{c.name} is run by {c.holder}")
    return cells, notes


EXPORTED = ("config.yaml", "eval.csv", "train.csv", "diagnostics.csv")


def export(grid, out, dest):
    cells, notes = current_index(grid, out)
    for n in notes:
        say(f"rcac-sweep: {n}")
    os.makedirs(dest, exist_ok=True)
    # The copy's index names each cell's folder as it sits beside it, not this machine's run directory.
    write_csv(os.path.join(dest, "sweep.csv"), [[c.name, c.name, c.state, c.env_steps, c.last_eval] for c in cells])
    copied = 0
    for c in cells:
        if not os.path.isdir(c.run_dir):
            continue
        os.makedirs(os.path.join(dest, c.name), exist_ok=True)
        for name in EXPORTED:
            if os.path.exists(os.path.join(c.run_dir, name)):
                shutil.copyfile(os.path.join(c.run_dir, name), os.path.join(dest, c.name, name))
                copied += 1
    say(f"rcac-sweep: {copied} files of {len(cells)} cells copied into {dest} (no checkpoints, no logs)")
    return 0


def status(grid, out):
    cells, notes = current_index(grid, out)
    write_index(out, cells)
    header = COLUMNS + ("slurm",) if any(c.detail for c in cells) else COLUMNS
    rows = [[c.name, c.run_dir, c.state, str(c.env_steps), c.last_eval, c.detail][:len(header)] for c in cells]
    widths = [max(len(k), *(len(r[i]) for r in rows)) for i, k in enumerate(header)]
    say("  ".join(k.ljust(w) for k, w in zip(header, widths)).rstrip())
    for r in rows:
        say("  ".join(v.ljust(w) for v, w in zip(r, widths)).rstrip())
    counts = {}
    for c in cells:
        counts[c.state] = counts.get(c.state, 0) + 1
    say(", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
    for n in notes:
        say(f"note: {n}")
    return 0


def main():
    ap = argparse.ArgumentParser(prog="rcac-sweep", description="a grid of rcac runs under one folder, resumable")
    ap.add_argument("grid", help="the grid file (YAML)")
    ap.add_argument("--out", help="the sweep folder (default: the grid file's name, without .yaml)")
    ap.add_argument("--jobs", type=int, default=1,
                    help="cells run at a time, the threads split between them (default: %(default)s)")
    ap.add_argument("--dry-run", action="store_true", help="print each cell's state and command; run nothing")
    ap.add_argument("--status", action="store_true", help="print each cell's state as its folder (and Slurm) says "
                    "now, and write the folder's sweep.csv index; run nothing")
    ap.add_argument("--export", metavar="DIR", help="copy an index of the cells' states and each cell's small result "
                    "files into DIR (e.g. docs/results/<grid>); run nothing")
    sl = ap.add_argument_group("a cluster: one Slurm job array, one task per cell (docs/rcac-sweep.md)")
    sl.add_argument("--slurm", action="store_true", help="write an sbatch array script for the cells not done and "
                    "submit it (with --dry-run: only write it)")
    sl.add_argument("--partition", help="sbatch --partition")
    sl.add_argument("--time", help="sbatch --time (HH:MM:SS): a task stopped by it is requeued and resumes its cell")
    sl.add_argument("--cpus-per-task", type=int, help="sbatch --cpus-per-task: each cell's threads (default 1)")
    sl.add_argument("--ranks", type=int, default=1, help="each cell as one run over N ranks (srun --mpi=pmix)")
    sl.add_argument("--max-running", type=int, metavar="K", help="at most K of the array's tasks at a time "
                    "(sbatch --array=...%%K)")
    sl.add_argument("--sbatch-arg", action="append", metavar="ARG", help="one more sbatch option, e.g. "
                    "--sbatch-arg=--constraint=avx512 (repeatable; given after rcac-sweep's own, so it wins)")
    ap.add_argument("--run-cell-from", help=argparse.SUPPRESS)  # an array task: the index → cell file
    ap.add_argument("--index", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--threads", type=int, default=1, help=argparse.SUPPRESS)
    args = ap.parse_args()
    out = args.out or os.path.splitext(os.path.basename(args.grid))[0]
    try:
        if args.status:
            return status(load_grid(args.grid), out)
        if args.export:
            return export(load_grid(args.grid), out, args.export)
        if args.run_cell_from is not None:
            return slurm.run_cell(load_grid(args.grid), out, args.run_cell_from, args.index, args.threads, args.ranks)
        if args.ranks < 1 or (args.cpus_per_task is not None and args.cpus_per_task < 1):
            raise GridError("--ranks and --cpus-per-task must be at least 1")
        if args.jobs < 1:
            raise GridError("--jobs must be at least 1")
        grid = load_grid(args.grid)
        binary = find_binary("rcac-train" if grid["runner"] == "train" else "rcac-launch")
        sweep = Sweep(grid, out, args.jobs)
        check_with_binary(grid, sweep.cells, binary)
        check_cells_match_grid(grid, sweep.cells, binary)
        if args.slurm:
            os.makedirs(out, exist_ok=True)
            return slurm.submit(args, args.grid, grid, sweep, out)
        if args.dry_run:
            sweep.classify()  # in the order they would start, then the finished ones
            for c in sweep.run_order() + [c for c in sweep.cells if c.state == "done"]:
                say(f"{c.name:40s} {c.state:12s} {' '.join(c.command(binary, sweep.threads))}")
            return 0
        os.makedirs(out, exist_ok=True)
        lock = lock_sweep_folder(out, "running")  # held while this sweep runs; never two on one folder
        for s in STOPS:
            signal.signal(s, sweep.on_signal)
        try:
            return sweep.run(binary)
        finally:
            lock.close()
    except GridError as e:
        print(f"rcac-sweep: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
