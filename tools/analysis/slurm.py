"""slurm.py — rcac-sweep's cluster runner: a grid's cells as one Slurm job array, one cell per array task.

submit() writes <out>/slurm/array-<n>.sh (an sbatch script), array-<n>.cells (array index → cell, written at
submission) and a frozen copy of the grid, then submits it with sbatch (not with --dry-run); cells that are done,
or whose task is pending or running in Slurm, are left out. Each array task runs `rcac-sweep --run-cell`, which
starts or resumes its one cell exactly as the local runner does (Cell.command) and writes only its own state file
<out>/slurm/state/<cell>. Slurm's warning signal before the time limit (--signal=B:USR1@W) stops the cell cleanly
(its checkpoint) and requeues its task; scancel stops it cleanly too, without a requeue. overlay() reads the cells'
state files and squeue (no accounting daemon is needed). Never writes into a cell's run directory (rcac-train or
rcac-launch do; a folder left without any checkpoint is removed so the cell starts afresh, as the local runner does)
and never touches a job it did not submit."""

import fcntl
import os
import shlex
import shutil
import signal
import subprocess
import sys
import time

import sweep as sw

LEAVE = 120  # seconds of warning before the time limit (Slurm may send it up to a minute early)


class SlurmError(sw.GridError):
    """Slurm is missing or refused the submission (exit status 2)."""


def slurm_dir(out):
    return os.path.join(out, "slurm")


def need(tool):
    path = shutil.which(tool)
    if not path:
        raise SlurmError(f"{tool} is not on the PATH: --slurm needs Slurm's client commands (Debian: slurm-client)")
    return path


def read_maps(out):
    """Every submission's (job id, {array index: cell}), oldest first."""
    d = slurm_dir(out)
    maps = []
    if not os.path.isdir(d):
        return maps
    for name in sorted(os.listdir(d), key=lambda n: (len(n), n)):
        if not (name.startswith("array-") and name.endswith(".cells")):
            continue
        stem = os.path.join(d, name[:-len(".cells")])
        try:
            with open(stem + ".job", encoding="utf-8") as f:
                job = f.read().strip()
        except OSError:
            continue  # written with --dry-run, never submitted
        cells = {}
        with open(os.path.join(d, name), encoding="utf-8") as f:
            for line in f:
                if line.strip() and not line.startswith("#"):
                    idx, cell = line.split("\t", 1)
                    cells[int(idx)] = cell.strip()
        maps.append((job, cells))
    return maps


def queued(out):
    """{cell: (Slurm state, "job_index")} for the cells whose array task squeue still lists (pending, running, ...)."""
    maps = read_maps(out)
    if not maps:
        return {}
    # This user's jobs, every array task on its own line; ids a purged job had are simply absent. A squeue that
    # fails (a busy or failed-over controller) is an error: taken as "nothing queued" it would submit running
    # cells a second time.
    r = subprocess.run([need("squeue"), "--me", "-h", "-r", "-o", "%i %T %j"], capture_output=True, text=True)
    if r.returncode != 0:
        raise SlurmError(f"squeue failed ({r.stderr.strip() or r.stdout.strip()}): cannot tell which cells are queued")
    name = job_name(out)
    live = {}
    for line in r.stdout.splitlines():
        parts = line.split()
        if len(parts) == 3 and "_" in parts[0] and parts[2] == name:
            live[parts[0]] = parts[1]
    out_map = {}
    for job, cells in maps:
        for idx, cell in cells.items():
            key = f"{job}_{idx}"
            if key in live:
                out_map[cell] = (live[key], key)
    return out_map


def state_file(out, cell):
    return os.path.join(slurm_dir(out), "state", cell)


def read_state(out, cell):
    """(state, detail) a cell's task last wrote, or None."""
    try:
        with open(state_file(out, cell), encoding="utf-8") as f:
            parts = f.read().split("\t")
        return parts[0], parts[1].strip() if len(parts) > 1 else ""
    except OSError:
        return None


def write_state(out, cell, state, detail):
    path = state_file(out, cell)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(f"{state}\t{detail}\n")
    os.replace(tmp, path)


def overlay(sweep, out):
    """The cells' states with Slurm's view: queued tasks as pending/running (slurm), a task that failed as failed
    with its log's path. Call sweep.classify() first."""
    q = queued(out)
    for c in sweep.cells:
        if c.state == "done":
            continue
        if c.name in q:
            st, key = q[c.name]
            c.state = "running" if st in ("RUNNING", "COMPLETING") else "queued"
            c.last_eval = c.last_eval or key
            continue
        s = read_state(out, c.name)
        if s and s[0] == "failed":
            c.state = "failed"
            c.last_eval = s[1]


def seconds(hms):
    """sbatch's --time as seconds ([D-]HH:MM:SS, MM:SS or MM); None if it does not parse."""
    try:
        days, _, rest = hms.rpartition("-")
        parts = [int(p) for p in rest.split(":")]
        if len(parts) == 1:
            parts = [0, parts[0], 0]
        elif len(parts) == 2:
            parts = [0] + parts
        h, m, s = parts
        return (int(days) if days else 0) * 86400 + h * 3600 + m * 60 + s
    except ValueError:
        return None


def warning_seconds(time_limit):
    """How long before the limit Slurm warns: LEAVE, or half of a short limit (a 1-minute test job: 30 s)."""
    t = seconds(time_limit) if time_limit else None
    return LEAVE if t is None else max(10, min(LEAVE, t // 2))


def job_name(out):
    return f"rcac-{os.path.basename(os.path.abspath(out).rstrip('/'))}"


def sbatch_script(args, grid_copy, cells_file, out, n_tasks, ranks, threads):
    tools = sw.HERE
    lines = ["#!/bin/bash",
             "# Written by rcac-sweep --slurm: one array task per cell of " + cells_file + " (index → cell).",
             f"#SBATCH --job-name={job_name(out)}",
             f"#SBATCH --array=0-{n_tasks - 1}",
             f"#SBATCH --cpus-per-task={threads}",
             f"#SBATCH --ntasks={ranks}",
             f"#SBATCH --output={os.path.join(slurm_dir(out), 'logs', '%A_%a.out')}",
             f"#SBATCH --signal=B:USR1@{warning_seconds(args.time)}",
             "#SBATCH --requeue",
             "#SBATCH --open-mode=append"]
    if args.partition:
        lines.append(f"#SBATCH --partition={args.partition}")
    if args.time:
        lines.append(f"#SBATCH --time={args.time}")
    for extra in args.sbatch_arg or []:
        lines.append(f"#SBATCH {extra}")
    run = [sys.executable, os.path.join(tools, "rcac-sweep"), grid_copy, "--out", out, "--run-cell-from", cells_file,
           "--threads", str(threads), "--ranks", str(ranks)]
    bin_dir = os.path.dirname(sw.find_binary("rcac-train"))
    lines += ["set -u",
              f"export RCAC_BIN_DIR={shlex.quote(bin_dir)}",
              "# exec: the warning signal reaches rcac-sweep itself, which stops the cell cleanly and requeues it",
              "exec " + " ".join(shlex.quote(a) for a in run) + ' --index "$SLURM_ARRAY_TASK_ID"']
    return "\n".join(lines) + "\n"


def submit(args, grid_path, grid, sweep, out):
    """Writes (and unless dry_run submits) one array of the cells not done and not queued. Returns 0."""
    if args.time and seconds(args.time) is None:
        raise SlurmError(f"--time {args.time}: not a time sbatch takes (HH:MM:SS, D-HH:MM:SS, MM:SS or MM)")
    sbatch = need("sbatch") if not args.dry_run else shutil.which("sbatch")
    os.makedirs(out, exist_ok=True)
    lock = open(os.path.join(out, "sweep.lock"), "w")  # one submission (or local sweep) at a time on this folder
    try:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        raise SlurmError(f"another rcac-sweep is running or submitting in {out}")
    sweep.classify()
    q = queued(out)
    todo = [c for c in sweep.run_order() if c.name not in q]
    skipped = [c for c in sweep.cells if c.name in q]
    for c in skipped:
        sw.say(f"rcac-sweep: {c.name} is {q[c.name][0].lower()} in Slurm ({q[c.name][1]}): not submitted again")
    if not todo:
        sw.say(f"rcac-sweep: nothing to submit ({sum(c.state == 'done' for c in sweep.cells)} cells done, "
               f"{len(skipped)} queued)")
        return 0
    d = slurm_dir(out)
    os.makedirs(os.path.join(d, "logs"), exist_ok=True)
    n = 1
    while os.path.exists(os.path.join(d, f"array-{n}.sh")):
        n += 1
    stem = os.path.join(d, f"array-{n}")
    grid_copy = stem + ".grid.yaml"
    shutil.copyfile(grid_path, grid_copy)
    with open(stem + ".cells", "w", encoding="utf-8") as f:
        f.write(f"# array index\tcell (rcac-sweep --slurm, {time.strftime('%Y-%m-%d %H:%M:%S')})\n")
        for i, c in enumerate(todo):
            f.write(f"{i}\t{c.name}\n")
    threads = args.cpus_per_task or 1
    with open(stem + ".sh", "w", encoding="utf-8") as f:
        f.write(sbatch_script(args, os.path.abspath(grid_copy), os.path.abspath(stem + ".cells"), os.path.abspath(out),
                              len(todo), args.ranks, threads))
    os.chmod(stem + ".sh", 0o755)
    sw.say(f"rcac-sweep: {len(todo)} cells in {stem}.sh (index → cell: {stem}.cells)")
    if args.dry_run or not sbatch:
        sw.say("rcac-sweep: --dry-run: not submitted" if args.dry_run else "rcac-sweep: sbatch not found")
        return 0
    for c in todo:  # a submitted cell starts with no task state
        try:
            os.remove(state_file(out, c.name))
        except OSError:
            pass
    r = subprocess.run([sbatch, "--parsable", stem + ".sh"], capture_output=True, text=True)
    if r.returncode != 0:
        raise SlurmError(f"sbatch refused {stem}.sh: {r.stderr.strip() or r.stdout.strip()}")
    job = r.stdout.strip().split(";")[0]
    with open(stem + ".job", "w", encoding="utf-8") as f:
        f.write(job + "\n")
    sw.say(f"rcac-sweep: submitted job array {job} ({len(todo)} tasks); rcac-sweep {grid_path} --out {out} --status "
           "shows them")
    return 0


def newest_checkpoint(c):
    """The update of the cell's newest checkpoint, -1 without one (progress that survives a resume)."""
    names = c.checkpoints()
    try:
        return int(names[-1][5:-5]) if names else -1
    except ValueError:
        return -1


def run_cell(grid, out, cells_file, index, threads, ranks):
    """One array task (see run_one_cell). Whatever goes wrong before the cell ends is written as the cell's state
    (failed, with the task's log), so --status never shows a dead task as pending."""
    task = f"{os.environ.get('SLURM_ARRAY_JOB_ID', '?')}_{os.environ.get('SLURM_ARRAY_TASK_ID', index)}"
    try:
        return run_one_cell(grid, out, cells_file, index, threads, ranks, task)
    except BaseException as e:  # noqa: B902 — recorded, then passed on
        name = cell_of(cells_file, index)
        if name:
            write_state(out, name, "failed", f"{type(e).__name__}: {e}; see "
                                             f"{os.path.join(slurm_dir(out), 'logs', task + '.out')}")
        raise


def cell_of(cells_file, index):
    try:
        with open(cells_file, encoding="utf-8") as f:
            for line in f:
                if line.strip() and not line.startswith("#"):
                    i, c = line.split("\t", 1)
                    if int(i) == index:
                        return c.strip()
    except (OSError, ValueError):
        pass
    return None


def run_one_cell(grid, out, cells_file, index, threads, ranks, task):
    """One array task: its cell started or resumed in the foreground. Returns the exit status."""
    cell_name = None
    with open(cells_file, encoding="utf-8") as f:
        for line in f:
            if line.strip() and not line.startswith("#"):
                i, c = line.split("\t", 1)
                if int(i) == index:
                    cell_name = c.strip()
    sweep = sw.Sweep(grid, out, 1)
    cells = [c for c in sweep.cells if c.name == cell_name]
    if not cells:
        raise sw.GridError(f"array index {index} names no cell of the grid ({cells_file})")
    c = cells[0]
    log = os.path.join(slurm_dir(out), "logs", task + ".out")
    sweep.classify()
    if c.state == "done":
        write_state(out, c.name, "done", task)
        sw.say(f"rcac-sweep: {c.name} is done already")
        return 0
    start_ckpt = newest_checkpoint(c)
    binary = sw.find_binary("rcac-train" if grid["runner"] == "train" else "rcac-launch")
    if os.path.isdir(c.run_dir) and not c.checkpoints():
        shutil.rmtree(c.run_dir)  # started before and stopped before its first checkpoint: it starts afresh
    cmd = c.command(binary, threads)
    if ranks > 1:
        cmd = ["srun", "--mpi=pmix", "--kill-on-bad-exit=1", f"--ntasks={ranks}",
               f"--cpus-per-task={threads}"] + cmd
    stop = {"sig": 0}
    child = {"p": None}

    sent = {"done": False}

    def on_signal(sig, _frame):
        if not stop["sig"]:
            stop["sig"] = sig
        if child["p"] is not None and child["p"].poll() is None and not sent["done"]:
            # A clean stop, once: SIGINT to rcac-train / rcac-launch (checkpoint, then exit 0); to srun SIGUSR1,
            # which srun forwards to every rank (its own SIGINT only prints the tasks' status).
            try:
                child["p"].send_signal(signal.SIGUSR1 if ranks > 1 else signal.SIGINT)
                sent["done"] = True
            except ProcessLookupError:
                pass

    for s in (signal.SIGUSR1, signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(s, on_signal)
    write_state(out, c.name, "running", task)
    sw.say(f"rcac-sweep: {c.name} ({'resumed' if c.checkpoints() else 'started'}) in task {task}: {' '.join(cmd)}")
    sys.stdout.flush()
    env = dict(os.environ, OMP_NUM_THREADS=str(c.threads(threads)))
    old = signal.pthread_sigmask(signal.SIG_BLOCK, (signal.SIGUSR1, signal.SIGTERM, signal.SIGINT, signal.SIGHUP))
    try:
        child["p"] = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env,
                                      preexec_fn=lambda: signal.pthread_sigmask(signal.SIG_SETMASK, old))
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
    if stop["sig"]:
        on_signal(stop["sig"], None)
    while True:
        try:
            code = child["p"].wait()
            break
        except InterruptedError:
            continue
    c.read_progress()
    if c.finished():
        write_state(out, c.name, "done", task)
        sw.say(f"rcac-sweep: {c.name} done at {c.env_steps:,} env steps")
        return 0
    stopped_cleanly = code in (0, -signal.SIGINT, -signal.SIGTERM, -signal.SIGHUP, -signal.SIGUSR1)
    if stop["sig"] == signal.SIGUSR1 and stopped_cleanly and newest_checkpoint(c) <= start_ckpt:
        # Warned before any progress (a time limit too short for Slurm's early warning): a requeue would repeat it
        write_state(out, c.name, "failed", f"warned of the time limit before any progress; give it a longer --time "
                                           f"(see {log})")
        sw.say(f"rcac-sweep: {c.name} made no progress before the time-limit warning; not requeued")
        return 1
    if stop["sig"] == signal.SIGUSR1 and stopped_cleanly:  # the limit is near: requeue, which resumes the cell
        write_state(out, c.name, "requeued", task)
        sw.say(f"rcac-sweep: {c.name} stopped at {c.env_steps:,} env steps before the time limit; requeueing {task}")
        sys.stdout.flush()
        r = subprocess.run(["scontrol", "requeue", task], capture_output=True, text=True)
        if r.returncode != 0:
            sw.say(f"rcac-sweep: scontrol requeue {task} failed: {r.stderr.strip()}; submit again to resume it")
        return 0
    if stop["sig"] and stopped_cleanly:
        write_state(out, c.name, "interrupted", task)
        sw.say(f"rcac-sweep: {c.name} stopped at {c.env_steps:,} env steps ({signal.Signals(stop['sig']).name}); "
               "submit again to resume it")
        return 0
    write_state(out, c.name, "failed", f"exit {code}; see {log}")
    sw.say(f"rcac-sweep: {c.name} failed (exit {code})")
    return 1
