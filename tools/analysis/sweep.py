# sweep.py — the body of rcac-sweep, run through its entry point tools/rcac-sweep (never on its own).
"""rcac-sweep — a grid of rcac runs under one folder: one run directory per cell (task × mode × seed), started
through rcac-train or rcac-launch, J at a time with the machine's threads split between them. A cell that finished
is skipped, an interrupted one resumes from its newest checkpoint, Ctrl-C (SIGINT, SIGTERM, SIGHUP) stops every
child cleanly (each writes its checkpoint; the exit status is 1 if a cell failed, else 0) and the next call goes
on. One progress line for the whole grid; an index, sweep.csv (cell, run_dir, state, env_steps, last_eval), kept
up to date in the folder.

  rcac-sweep GRID.yaml [--out DIR] [--jobs J] [--dry-run] [--status] [--export DIR]
  rcac-sweep GRID.yaml --out DIR --slurm [--partition P] [--time HH:MM:SS] [--cpus-per-task C] [--ranks N]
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
import csv
import fcntl
import os
import shutil
import signal
import subprocess
import sys
import time

import yaml

HERE = os.path.dirname(os.path.dirname(os.path.realpath(__file__)))  # tools/, where the entry point is
SOURCE = os.path.dirname(HERE)
GRID_KEYS = {"tasks", "modes", "seeds", "num_env_steps", "runner", "actors", "set"}
MODES = ("rcac", "sac_ae", "state")
COLUMNS = ("cell", "run_dir", "state", "env_steps", "last_eval")


class GridError(Exception):
    """A grid file that cannot be run, with the reason (exit status 2)."""


def known_tasks():
    d = os.path.join(os.environ.get("RCAC_HOME", SOURCE), "configs", "tasks")
    return sorted(f[:-5] for f in os.listdir(d) if f.endswith(".yaml"))


def installed_bin():
    """PREFIX/bin where this entry point is an installed one (PREFIX/share/rcac/tools: cmake --install), else None."""
    share = os.path.dirname(SOURCE)
    return os.path.join(os.path.dirname(share), "bin") if os.path.basename(share) == "share" else None


def find_binary(name):
    """rcac-train / rcac-launch: $RCAC_BIN_DIR, the source tree's release build, tools/ (beside the entry point), an
    installed prefix's bin (beside the installed entry point's share/), PATH."""
    for d in (os.environ.get("RCAC_BIN_DIR"), os.path.join(SOURCE, "build", "release", "tools"), HERE,
              installed_bin()):
        if d and os.access(os.path.join(d, name), os.X_OK):
            return os.path.join(d, name)
    found = shutil.which(name)
    if not found:
        raise GridError(f"{name} is not built (cmake --build --preset release) and not on the PATH; "
                        "or set RCAC_BIN_DIR")
    return found


def as_list(grid, key, kind):
    v = grid.get(key)
    if not isinstance(v, list) or not v or not all(isinstance(x, kind) and not isinstance(x, bool) for x in v):
        raise GridError(f"'{key}' must be a non-empty list of {kind.__name__}s")
    if len(set(v)) != len(v):
        raise GridError(f"'{key}' lists a value twice")
    return v


def yaml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


class Cell:
    def __init__(self, grid, task, mode, seed, out):
        self.grid, self.task, self.mode, self.seed = grid, task, mode, seed
        self.name = f"{task}-{mode}-s{seed}"
        self.run_dir = os.path.join(out, self.name)
        self.state, self.env_steps, self.last_eval = "pending", 0, ""
        self.proc = None
        self.stop_sent = False  # this sweep forwarded a stop to the running child
        self.log = os.path.join(out, "logs", self.name + ".out")

    def checkpoints(self):
        if not os.path.isdir(self.run_dir):
            return []
        return sorted(f for f in os.listdir(self.run_dir) if f.startswith("ckpt-") and f.endswith(".rcac"))

    def read_progress(self):
        """env steps (the newest train.csv row, or eval.csv's) and the last evaluation's mean, from the run's files."""
        for name, col in (("train.csv", "env_steps"), ("eval.csv", "env_steps")):
            rows = read_rows(os.path.join(self.run_dir, name))
            if rows:
                try:
                    self.env_steps = max(self.env_steps, int(rows[-1][col]))
                except (KeyError, ValueError):
                    pass
        evals = read_rows(os.path.join(self.run_dir, "eval.csv"))
        if evals:
            try:
                self.last_eval = f"{float(evals[-1]['mean']):.1f}@{int(evals[-1]['env_steps'])}"
                self.env_steps = max(self.env_steps, int(evals[-1]["env_steps"]))
            except (KeyError, ValueError):
                pass

    def last_evaluation(self):
        """The env steps of the run's newest complete eval.csv row (a torn last line skipped); None without one."""
        for row in reversed(read_rows(os.path.join(self.run_dir, "eval.csv"))):
            try:
                float(row["mean"])
                return int(row["env_steps"])
            except (KeyError, TypeError, ValueError):
                continue
        return None

    def finished(self):
        """The run's last evaluation is at or past the grid's num_env_steps. rcac-train and rcac-launch both end
        every run with an evaluation at its end, whether or not num_env_steps is a multiple of eval_every."""
        last = self.last_evaluation()
        return last is not None and last >= self.grid["num_env_steps"]

    def saved_threads(self):
        """The threads of a started run (its config.yaml): a resumed cell keeps them, as a run is bit-reproducible
        for a given thread count."""
        try:
            with open(os.path.join(self.run_dir, "config.yaml"), encoding="utf-8") as f:
                for line in f:
                    if line.startswith("threads:"):
                        return int(line.split(":", 1)[1].split("#")[0])
        except (OSError, ValueError):
            pass
        return None

    def threads(self, default):
        """A resumed cell keeps its own thread count; a fresh one takes the sweep's share of the cores."""
        saved = self.saved_threads() if self.checkpoints() else None
        return saved if saved is not None else default

    def command(self, binary, threads):
        g = self.grid
        threads = self.threads(threads)
        sets = [f"num_env_steps={g['num_env_steps']}", f"threads={threads}"]
        sets += [f"{k}={yaml_value(v)}" for k, v in g["set"].items()]
        flags = []
        for s in sets:
            flags += ["--set", s]
        extra = ["--actors", str(g["actors"])] if g["runner"] == "launch" and "actors" in g else []
        if self.checkpoints():
            return [binary, "--resume", self.run_dir] + flags + ["--quiet"]
        return [binary, "--task", self.task, "--mode", self.mode, "--seed", str(self.seed), "--run-dir",
                self.run_dir] + extra + flags + ["--quiet"]


STOPS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def stop_with_parent():
    """In a child before exec: SIGINT (a clean stop with a checkpoint) if rcac-sweep itself dies, even by SIGKILL,
    so no run goes on unsupervised; and the stop signals unblocked again (the sweep blocks them while it starts a
    child, and a child inherits the mask)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGINT)  # PR_SET_PDEATHSIG
    except OSError:
        pass
    signal.pthread_sigmask(signal.SIG_UNBLOCK, STOPS)


def read_rows(path):
    try:
        with open(path, newline="", encoding="utf-8") as f:
            return list(csv.DictReader(f))
    except OSError:
        return []


def load_grid(path):
    try:
        with open(path, encoding="utf-8") as f:
            grid = yaml.safe_load(f)
    except OSError as e:
        raise GridError(f"cannot read {path}: {e.strerror}")
    except yaml.YAMLError as e:
        raise GridError(f"{path} is not YAML: {e}")
    if not isinstance(grid, dict):
        raise GridError(f"{path}: a grid file is a map of keys ({', '.join(sorted(GRID_KEYS))})")
    for k in grid:
        if k not in GRID_KEYS:
            raise GridError(f"{path}: unknown key '{k}' (a grid has {', '.join(sorted(GRID_KEYS))})")
    try:
        tasks, modes = as_list(grid, "tasks", str), as_list(grid, "modes", str)
        as_list(grid, "seeds", int)
    except GridError as e:
        raise GridError(f"{path}: {e}")
    known = known_tasks()
    for t in tasks:
        if t not in known:
            raise GridError(f"{path}: unknown task '{t}' (known: {', '.join(known)})")
    for m in modes:
        if m not in MODES:
            raise GridError(f"{path}: unknown mode '{m}' (modes: {', '.join(MODES)})")
    if not isinstance(grid.get("num_env_steps"), int) or isinstance(grid.get("num_env_steps"), bool) \
            or grid["num_env_steps"] < 1:
        raise GridError(f"{path}: 'num_env_steps' must be a positive integer")
    grid.setdefault("runner", "train")
    if grid["runner"] not in ("train", "launch"):
        raise GridError(f"{path}: 'runner' is train or launch, not '{grid['runner']}'")
    if "actors" in grid and (grid["runner"] != "launch" or not isinstance(grid["actors"], int)):
        raise GridError(f"{path}: 'actors' is an integer, and only for runner: launch")
    if grid.get("set") is None:
        grid["set"] = {}
    if not isinstance(grid["set"], dict):
        raise GridError(f"{path}: 'set' must be a map of config keys to values")
    for k in ("task", "mode", "seed", "num_env_steps", "threads"):
        if k in grid["set"]:
            raise GridError(f"{path}: 'set' may not hold '{k}' (the grid itself sets it)")
    return grid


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


def write_csv(path, rows):
    """An index (COLUMNS, one list per cell), written whole then renamed into place."""
    tmp = path + ".tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        w.writerows(rows)
    os.replace(tmp, path)


def write_index(out, cells):
    write_csv(os.path.join(out, "sweep.csv"), [[c.name, c.run_dir, c.state, c.env_steps, c.last_eval] for c in cells])


def fmt_duration(s):
    if s is None or s < 0:
        return "?"
    s = int(s)
    return f"{s // 3600}h{s % 3600 // 60:02d}m" if s >= 3600 else f"{s // 60}m{s % 60:02d}s"


def say(text, end="\n"):
    """Console output that a closed terminal or pipe never turns into a crash."""
    try:
        sys.stdout.write(text + end)
        sys.stdout.flush()
    except (BrokenPipeError, OSError):
        pass


class Sweep:
    def __init__(self, grid, out, jobs):
        self.grid, self.out, self.jobs = grid, out, jobs
        # Seed first, then task, then mode: the first cells to finish are the modes side by side on one seed.
        self.cells = [Cell(grid, t, m, s, out) for s in grid["seeds"] for t in grid["tasks"] for m in grid["modes"]]
        self.stop_signal = 0
        self.threads = max(1, (os.cpu_count() or 1) // jobs)

    def run_order(self):
        """The cells left to run, in the order they start: interrupted ones first (a grid continued on a later day
        finishes what it began before it starts new cells), then the pending ones in grid order. Call classify()."""
        left = [c for c in self.cells if c.state != "done"]
        return [c for c in left if c.state == "interrupted"] + [c for c in left if c.state != "interrupted"]

    def classify(self):
        for c in self.cells:
            c.read_progress()
            if c.finished():
                c.state = "done"
            elif c.checkpoints():
                c.state = "interrupted"
            else:
                c.state = "pending"

    def start(self, c, binary):
        if os.path.isdir(c.run_dir) and not c.checkpoints():
            # Started before and stopped before its first checkpoint: nothing to resume, so it starts afresh.
            shutil.rmtree(c.run_dir)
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
        tty, last_line = sys.stdout.isatty(), 0.0
        failed = 0
        while True:
            for c in todo:
                if self.stop_signal or sum(x.state == "running" for x in self.cells) >= self.jobs:
                    break
                if c.state in ("pending", "interrupted") and not self.start(c, binary):
                    break
            for c in self.cells:
                if c.proc is None or c.proc.poll() is None:
                    continue
                code, c.proc = c.proc.returncode, None
                c.read_progress()
                if code == 0 and c.finished():
                    c.state = "done"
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
            for c in self.cells:
                if c.state == "running":
                    c.read_progress()
            write_index(self.out, self.cells)
            running = any(c.state == "running" for c in self.cells)
            if not running and (self.stop_signal or not any(c.state in ("pending", "interrupted") for c in todo)):
                break
            now = time.monotonic()
            if tty:
                say("\r\033[K" + self.progress() + (" | stopping" if self.stop_signal else ""), end="")
            elif now - last_line >= 30:
                say(self.progress())
                last_line = now
            time.sleep(0.5)
        if tty:
            say("")
        say("rcac-sweep: " + self.progress().split(" | ETA")[0])
        if self.stop_signal:
            say(f"rcac-sweep: stopped by {signal.Signals(self.stop_signal).name}; every running cell wrote its "
                f"checkpoint — run the same command again to go on" +
                (f"; {failed} cell{'s' if failed > 1 else ''} failed (exit status 1)" if failed else ""))
        return 1 if failed else 0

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


def export(out, dest):
    rows = read_rows(os.path.join(out, "sweep.csv"))
    if not rows:
        raise GridError(f"{out} holds no sweep.csv (no sweep has run there)")
    os.makedirs(dest, exist_ok=True)
    # The copy's index names each cell's folder as it sits beside it, not this machine's run directory.
    write_csv(os.path.join(dest, "sweep.csv"), [[r["cell"] if k == "run_dir" else r.get(k, "") for k in COLUMNS]
                                                for r in rows])
    copied = 0
    for r in rows:
        src = os.path.join(out, r["cell"])
        if not os.path.isdir(src):
            continue
        os.makedirs(os.path.join(dest, r["cell"]), exist_ok=True)
        for name in EXPORTED:
            if os.path.exists(os.path.join(src, name)):
                shutil.copyfile(os.path.join(src, name), os.path.join(dest, r["cell"], name))
                copied += 1
    say(f"rcac-sweep: {copied} files of {len(rows)} cells copied into {dest} (no checkpoints, no logs)")
    return 0


def status(out):
    import slurm  # noqa: E402 — the cluster runner (slurm.py), only where a grid was submitted to Slurm
    d = slurm.slurm_dir(out)
    copies = sorted((f for f in os.listdir(d) if f.endswith(".grid.yaml")  # submitted ones (a .job beside them)
                     and os.path.exists(os.path.join(d, f[:-len(".grid.yaml")] + ".job"))),
                    key=lambda n: (len(n), n)) if os.path.isdir(slurm.slurm_dir(out)) else []
    if copies:  # cells run by Slurm: the index rebuilt from the cell folders, the tasks' states and squeue
        sweep = Sweep(load_grid(os.path.join(slurm.slurm_dir(out), copies[-1])), out, 1)
        sweep.classify()
        slurm.overlay(sweep, out)
        write_index(out, sweep.cells)
    rows = read_rows(os.path.join(out, "sweep.csv"))
    if not rows:
        raise GridError(f"{out} holds no sweep.csv (no sweep has run there)")
    widths = {k: max(len(k), *(len(r.get(k, "")) for r in rows)) for k in COLUMNS}
    say("  ".join(k.ljust(widths[k]) for k in COLUMNS))
    for r in rows:
        say("  ".join(r.get(k, "").ljust(widths[k]) for k in COLUMNS))
    counts = {}
    for r in rows:
        counts[r["state"]] = counts.get(r["state"], 0) + 1
    say(", ".join(f"{n} {s}" for s, n in sorted(counts.items())))
    return 0


def main():
    ap = argparse.ArgumentParser(prog="rcac-sweep", description="a grid of rcac runs under one folder, resumable")
    ap.add_argument("grid", help="the grid file (YAML)")
    ap.add_argument("--out", help="the sweep folder (default: the grid file's name, without .yaml)")
    ap.add_argument("--jobs", type=int, default=1,
                    help="cells run at a time, the threads split between them (default: %(default)s)")
    ap.add_argument("--dry-run", action="store_true", help="print each cell's state and command; run nothing")
    ap.add_argument("--status", action="store_true", help="print the sweep.csv index; run nothing")
    ap.add_argument("--export", metavar="DIR", help="copy sweep.csv and each cell's small result files into DIR")
    sl = ap.add_argument_group("a cluster: one Slurm job array, one task per cell (docs/rcac-sweep.md)")
    sl.add_argument("--slurm", action="store_true", help="write an sbatch array script for the cells not done and "
                    "submit it (with --dry-run: only write it)")
    sl.add_argument("--partition", help="sbatch --partition")
    sl.add_argument("--time", help="sbatch --time (HH:MM:SS): a task stopped by it is requeued and resumes its cell")
    sl.add_argument("--cpus-per-task", type=int, help="sbatch --cpus-per-task: each cell's threads (default 1)")
    sl.add_argument("--ranks", type=int, default=1, help="each cell as one run over N ranks (srun --mpi=pmix)")
    sl.add_argument("--sbatch-arg", action="append", metavar="ARG", help="one more #SBATCH line (repeatable)")
    ap.add_argument("--run-cell-from", help=argparse.SUPPRESS)  # an array task: the index → cell file
    ap.add_argument("--index", type=int, help=argparse.SUPPRESS)
    ap.add_argument("--threads", type=int, default=1, help=argparse.SUPPRESS)
    args = ap.parse_args()
    out = args.out or os.path.splitext(os.path.basename(args.grid))[0]
    try:
        if args.status:
            return status(out)
        if args.export:
            return export(out, args.export)
        if args.run_cell_from is not None:
            import slurm  # noqa: E402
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
            import slurm  # noqa: E402
            os.makedirs(out, exist_ok=True)
            return slurm.submit(args, args.grid, grid, sweep, out)
        if args.dry_run:
            sweep.classify()  # in the order they would start, then the finished ones
            for c in sweep.run_order() + [c for c in sweep.cells if c.state == "done"]:
                say(f"{c.name:40s} {c.state:12s} {' '.join(c.command(binary, sweep.threads))}")
            return 0
        os.makedirs(out, exist_ok=True)
        lock = open(os.path.join(out, "sweep.lock"), "w")  # held while this sweep runs; never two on one folder
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise GridError(f"another rcac-sweep is running in {out} (see its sweep.csv, or rcac-sweep --status)")
        for s in STOPS:
            signal.signal(s, sweep.on_signal)
        return sweep.run(binary)
    except GridError as e:
        print(f"rcac-sweep: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
