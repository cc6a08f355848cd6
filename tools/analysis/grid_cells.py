# grid_cells.py — a grid's cells as rcac-sweep's runners see them (the local one, sweep.py; the Slurm one, slurm.py).
"""A grid file read and checked (load_grid), its cells (task × mode × seed: run directory, command, progress, state
from the folder's own files, and whether a live rcac-train / rcac-launch holds the folder's lock), the binaries found,
the index written. Imports neither runner; never starts a run and never writes into a cell's run directory."""

import csv
import fcntl
import os
import shutil
import signal
import sys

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
        self.holder = None  # who holds the folder's lock, where another process runs it (classify)
        self.detail = ""  # what Slurm says of the cell's task (slurm.overlay): its key, a hold's reason, a failure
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


def stop_with_parent(sig=signal.SIGINT, mask=None):
    """In a child before exec: `sig` (SIGINT: a clean stop with a checkpoint) if its parent dies, even by SIGKILL, so
    no run goes on unsupervised; and the signal mask set back (`mask`, or the stop signals unblocked: the sweep blocks
    them while it starts a child, and a child inherits the mask)."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, sig)  # PR_SET_PDEATHSIG
    except OSError:
        pass
    if mask is not None:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)
    else:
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

def write_csv(path, rows):
    """An index (COLUMNS, one list per cell), written whole then renamed into place."""
    tmp = f"{path}.{os.getpid()}.tmp"  # --status and a running sweep may both write it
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



def folder_holder(run_dir):
    """Who holds the cell folder's lock — rcac-train and rcac-launch hold <run_dir>/run.lock for their whole life,
    on this host or another sharing the folder ("pid P on host H (rcac-train, since T)") — or None. The probe takes a
    shared lock for a moment and lets go (a binary starting meanwhile waits for it, common/run_folder_lock.h)."""
    try:
        fd = os.open(os.path.join(run_dir, "run.lock"), os.O_RDONLY | os.O_CLOEXEC)
    except OSError:
        return None
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return os.pread(fd, 512, 0).decode("utf-8", "replace").strip() or "a process starting up"
        except OSError:
            return None  # a file system without flock: the binaries refuse to run there, saying so
        fcntl.flock(fd, fcntl.LOCK_UN)
        return None
    finally:
        os.close(fd)


def cells_of(grid, out):
    """The grid's cells in run order's base: seed first, then task, then mode (the first cells to finish are the
    modes side by side on one seed)."""
    return [Cell(grid, t, m, s, out) for s in grid["seeds"] for t in grid["tasks"] for m in grid["modes"]]


def classify(cells):
    """Each cell's state from its folder: done (its last evaluation at num_env_steps), running (a live process holds
    its folder: c.holder names it), interrupted (a checkpoint to resume), else pending."""
    for c in cells:
        c.read_progress()
        c.holder = folder_holder(c.run_dir) if os.path.isdir(c.run_dir) else None
        if c.finished():
            c.state = "done"
        elif c.holder:
            c.state = "running"
        elif c.checkpoints():
            c.state = "interrupted"
        else:
            c.state = "pending"


def mount_of(path):
    """The mount point and file system type that hold path ("/home (nfs4)"), from /proc/self/mountinfo."""
    p = os.path.realpath(path)
    best, kind = "?", "?"
    try:
        with open("/proc/self/mountinfo", encoding="utf-8") as f:
            for line in f:
                fields, _, rest = line.partition(" - ")
                point = fields.split()[4]
                inside = p == point or point == "/" or p.startswith(point.rstrip("/") + "/")
                if inside and (best == "?" or len(point) >= len(best)):
                    best, kind = point, rest.split()[0]
    except (OSError, IndexError):
        pass
    return f"{best} ({kind})"


def lock_sweep_folder(out, doing, name="sweep.lock"):
    """One of the sweep folder's own locks, held by one rcac-sweep at a time: sweep.lock while a local sweep runs,
    slurm/submit.lock while one submits (the two may run side by side: each cell is guarded by its own folder's
    lock); the open file, to keep. GridError when another holds it, or when the file system cannot lock (its mount
    named)."""
    os.makedirs(os.path.dirname(os.path.join(out, name)), exist_ok=True)
    lock = open(os.path.join(out, name), "w")
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        lock.close()
        raise GridError(f"another rcac-sweep is {doing} in {out} (rcac-sweep GRID --out {out} --status shows its cells)")
    except OSError as e:
        lock.close()
        raise GridError(f"cannot lock {os.path.join(out, name)} ({e.strerror}): the file system of mount "
                        f"{mount_of(out)} does not carry flock; put the sweep folder on one that does (a local "
                        "disk, or NFS with its lock daemon running)")
    return lock


def clear_unstarted(run_dir):
    """Empties a cell folder that started before but stopped before its first checkpoint, so that the cell starts
    afresh — under the folder's own lock, so that a process taking the folder meanwhile never loses it under itself
    (the lock file stays: removing it is how two holders happen). False, touching nothing, where a process holds it."""
    fd = os.open(os.path.join(run_dir, "run.lock"), os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        except OSError:
            pass  # a file system without flock: the binaries refuse to run there, saying so
        for name in os.listdir(run_dir):
            if name == "run.lock":
                continue
            path = os.path.join(run_dir, name)
            if os.path.isdir(path) and not os.path.islink(path):
                shutil.rmtree(path)
            else:
                os.remove(path)
        return True
    finally:
        os.close(fd)
