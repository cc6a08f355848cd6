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

import os
import shlex
import shutil
import signal
import subprocess
import sys
import time

import cpu_check
import grid_cells

LEAVE = 120  # seconds of warning before the time limit (Slurm may send it up to a minute early)


class SlurmError(grid_cells.GridError):
    """Slurm is missing or refused the submission (exit status 2)."""


def slurm_dir(out):
    return os.path.join(out, "slurm")


def need(tool):
    path = shutil.which(tool)
    if not path:
        raise SlurmError(f"{tool} is not on the PATH: --slurm needs Slurm's client commands (Debian: slurm-client)")
    return path


def read_maps(out):
    """Every submission's (job id, {array index: cell}, its script's absolute path), oldest first."""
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
        maps.append((job, cells, os.path.abspath(stem + ".sh")))
    return maps


HELD_STATES = ("REQUEUE_HOLD", "SPECIAL_EXIT", "REQUEUE_FED")  # Slurm's own holds after a failed launch or requeue
ENDED_BADLY = ("FAILED", "NODE_FAIL", "OUT_OF_MEMORY", "TIMEOUT", "CANCELLED", "BOOT_FAIL", "DEADLINE", "PREEMPTED")


def queued(out):
    """{cell: (Slurm state, "job_index", reason)} for the cells whose array task squeue still lists (pending,
    running, held, ...). A task is this folder's when its job id is one this folder's submissions got AND its
    command is that submission's script: never by job name, which SBATCH_JOB_NAME or --sbatch-arg may change, and
    never by id alone, which a Slurm whose state was reset (or whose ids wrapped) gives to another job. A squeue that
    fails raises SlurmError."""
    maps = read_maps(out)
    if not maps:
        return {}
    # This user's jobs, every array task on its own line; ids a purged job had are simply absent.
    r = subprocess.run([need("squeue"), "--me", "-h", "-r", "-o", "%i|%T|%r|%o"], capture_output=True, text=True)
    if r.returncode != 0:
        raise SlurmError(f"squeue failed ({r.stderr.strip() or r.stdout.strip()}): cannot tell which cells are queued")
    live = {}
    for line in r.stdout.splitlines():
        parts = line.strip().split("|", 3)
        if len(parts) == 4 and "_" in parts[0]:
            live[parts[0]] = (parts[1], parts[2], parts[3])
    out_map = {}
    for job, cells, script in maps:
        for idx, cell in cells.items():
            key = f"{job}_{idx}"
            if key in live and os.path.abspath(live[key][2]) == script:
                out_map[cell] = (live[key][0], key, live[key][1])
    return out_map


def hold_kind(state, reason):
    """None for a task Slurm will start by itself; "slurm" for one Slurm holds after a failed launch or requeue
    (it would wait forever: rcac-sweep --slurm cancels and resubmits it); "user" for a user's or an admin's hold
    (left alone: someone asked for it)."""
    if state in HELD_STATES or "launch failed" in reason.lower() or "requeued in held" in reason.lower():
        return "slurm"
    if state == "PENDING" and "held" in reason.lower():
        return "user"
    return None


def newest_file(c):
    """The newest modification time among the cell folder's files (0 without any)."""
    newest = 0.0
    if os.path.isdir(c.run_dir):
        for name in os.listdir(c.run_dir):
            if name != "run.lock":
                try:
                    newest = max(newest, os.path.getmtime(os.path.join(c.run_dir, name)))
                except OSError:
                    pass
    return newest


def moved_on_since(c, end, grace=120):
    """Whether the cell's files changed more than `grace` seconds after a task's end (Slurm's "2026-12-24T23:10:02";
    a killed task's rcac-train still writes its stop checkpoint within KillWait)."""
    try:
        return newest_file(c) > time.mktime(time.strptime(end, "%Y-%m-%dT%H:%M:%S")) + grace
    except (ValueError, OverflowError):
        return False


def record_is_current(out, c):
    """Whether the cell's task record is at least as new as the cell's own files (its logs, CSVs, checkpoints): a
    record a task wrote before a local sweep (or a later task) moved the cell on no longer describes it."""
    try:
        return os.path.getmtime(state_file(out, c.name)) >= newest_file(c)
    except OSError:
        return False


def tracked(out, c):
    """Whether a Slurm task has recorded a state for the cell."""
    return read_state(out, c.name) is not None


def accounting(job_ids):
    """{raw job id: (State, ExitCode, End)} from Slurm's accounting (sacct), or from its job completion records (sacct
    --completion) where there is no accounting database; {} where neither answers."""
    if not job_ids or not shutil.which("sacct"):
        return {}
    ids = ",".join(sorted(job_ids))
    for cmd in (["sacct", "-X", "-n", "-P", "-j", ids, "-o", "JobIDRaw,State,ExitCode,End"],
                ["sacct", "--completion", "-n", "-P", "-j", ids, "-o", "JobID,State,ExitCode,End"]):
        try:
            r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.TimeoutExpired):
            continue
        if r.returncode != 0:
            continue
        found = {}
        for line in r.stdout.splitlines():
            parts = line.strip().split("|")
            if len(parts) == 4 and parts[0] in job_ids and parts[1]:
                found[parts[0]] = (parts[1].split()[0], parts[2], parts[3])  # "CANCELLED by 0" → CANCELLED
        if found:
            return found
    return {}


def state_file(out, cell):
    return os.path.join(slurm_dir(out), "state", cell)


def read_state(out, cell):
    """(state, detail, raw job id) a cell's task last wrote, or None."""
    try:
        with open(state_file(out, cell), encoding="utf-8") as f:
            parts = f.read().rstrip("\n").split("\t")
        return parts[0], parts[1].strip() if len(parts) > 1 else "", parts[2].strip() if len(parts) > 2 else ""
    except OSError:
        return None


def write_state(out, cell, state, detail, raw_id=None):
    path = state_file(out, cell)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".tmp"
    raw = raw_id if raw_id is not None else os.environ.get("SLURM_JOB_ID", "")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(f"{state}\t{detail}\t{raw}\n")
    os.replace(tmp, path)


def submitted(out):
    """Whether any array was submitted from this folder (a .job file beside its script)."""
    return bool(read_maps(out))


def overlay(cells, out):
    """The cells' states (classify() first) with Slurm's view on top: a task squeue lists as queued, running or held
    (with its reason); one that failed as failed with its log's path; one whose state says it was running but that
    left the queue without recording its end (SIGKILL, a node failure) as Slurm's accounting says it ended, where
    there is accounting. Where squeue fails the folders' states stand and a note says the queue is unknown.
    Returns the notes (a list of lines)."""
    if not submitted(out):
        return []
    notes = []
    try:
        q = queued(out)
    except SlurmError as e:
        q = None
        notes.append(f"the Slurm queue is unknown — {e}; the states shown are the cell folders' own")
    lost = {}
    for c in cells:
        if c.state == "done":
            continue
        if q and c.name in q:
            st, key, reason = q[c.name]
            if c.holder:
                continue  # running: its lock says so, whatever squeue's view
            if hold_kind(st, reason):
                c.state, c.detail = "held", f"{key} {reason or st}"
            else:
                c.state = "running" if st in ("RUNNING", "COMPLETING") else "queued"
                c.detail = f"{key} {st.lower()}" + (f" ({reason})" if reason and reason != "None" else "")
            continue
        s = read_state(out, c.name)
        if not s or c.holder:
            continue
        if s[0] == "failed" and record_is_current(out, c):  # else another runner has moved the cell on since
            c.state, c.detail = "failed", s[1]
        if s[0] in ("running", "requeued", "submitted") and q is not None:
            lost[c.name] = (c, s)
    if lost:
        verdict = accounting({s[2] for _, s in lost.values() if s[2]})
        for c, s in lost.values():
            task, log = s[1], os.path.join(slurm_dir(out), "logs", s[1] + ".out")
            if s[2] in verdict and moved_on_since(c, verdict[s[2]][2]):
                continue  # the cell's files are newer than the task's end: another runner went on with it
            if s[2] in verdict and verdict[s[2]][0] in ENDED_BADLY:
                st, code, _ = verdict[s[2]]
                c.state, c.detail = "failed", f"Slurm: task {task} ended {st} (exit {code}); see {log}"
            elif s[2] in verdict:
                notes.append(f"{c.name}: task {task} left the queue without recording its end (Slurm says "
                             f"{verdict[s[2]][0]}, exit {verdict[s[2]][1]}); see {log}")
            elif s[0] != "submitted":
                notes.append(f"{c.name}: task {task} left the queue while it ran without recording its end "
                             f"(killed outright, or its node failed; no accounting says which); see {log}")
    return notes


UNLIMITED = ("UNLIMITED", "INFINITE")


def seconds(spec):
    """sbatch's --time as seconds, in every form sbatch takes: minutes, minutes:seconds, hours:minutes:seconds,
    days-hours, days-hours:minutes, days-hours:minutes:seconds; 0 for UNLIMITED / INFINITE (no limit); None if it
    does not parse."""
    spec = (spec or "").strip()
    if spec.upper() in UNLIMITED:
        return 0
    try:
        days, dash, rest = spec.partition("-")
        if not dash:
            days, rest = "0", spec
        parts = [int(p) for p in rest.split(":")]
        if any(p < 0 for p in parts) or int(days) < 0:
            return None
        if dash:  # days-hours[:minutes[:seconds]]
            if len(parts) > 3:
                return None
            h, m, sec = (parts + [0, 0])[:3]
        elif len(parts) == 1:  # minutes
            h, m, sec = 0, parts[0], 0
        elif len(parts) == 2:  # minutes:seconds
            h, m, sec = 0, parts[0], parts[1]
        elif len(parts) == 3:
            h, m, sec = parts
        else:
            return None
        return int(days) * 86400 + h * 3600 + m * 60 + sec
    except ValueError:
        return None


def warning_seconds(time_limit):
    """How long before the limit Slurm warns: LEAVE, or half of a short limit (a 1-minute test job: 30 s)."""
    t = seconds(time_limit) if time_limit else None
    return LEAVE if not t else max(10, min(LEAVE, t // 2))


def job_name(out):
    return f"rcac-{os.path.basename(os.path.abspath(out).rstrip('/'))}"


def sbatch_options(args, out, n_tasks, ranks, threads):
    """The options of one submission, given on sbatch's command line: there they win over SBATCH_* variables in the
    user's shell (which would otherwise override the script's own lines). The user's --sbatch-arg come last."""
    array = f"0-{n_tasks - 1}" + (f"%{args.max_running}" if args.max_running else "")
    opts = [f"--job-name={job_name(out)}", f"--array={array}", f"--cpus-per-task={threads}", f"--ntasks={ranks}",
            f"--output={os.path.join(slurm_dir(out), 'logs', '%A_%a.out')}",
            f"--signal=B:USR1@{warning_seconds(args.time)}", "--requeue", "--open-mode=append"]
    if ranks > 1:  # one rank per node: left to itself Slurm may pack every rank onto one node
        opts += [f"--nodes={ranks}", "--ntasks-per-node=1"]
    if args.partition:
        opts.append(f"--partition={args.partition}")
    if args.time:
        opts.append(f"--time={args.time}")
    return opts + list(args.sbatch_arg or [])


def sbatch_script(opts, grid_copy, cells_file, out, ranks, threads):
    tools = grid_cells.HERE
    command = " ".join(shlex.quote(o) for o in ["sbatch", "--parsable"] + opts)
    lines = ["#!/bin/bash",
             "# Written by rcac-sweep --slurm: one array task per cell of " + cells_file + " (index → cell).",
             "# Submitted with its options on sbatch's command line (there they win over SBATCH_* variables):",
             f"#   {command} {shlex.quote(os.path.join(slurm_dir(out), '<this script>'))}"]
    # The same options as #SBATCH lines (a script submitted again by hand gets them), but for one holding a space,
    # which an #SBATCH line would split: sbatch's command line gives those.
    lines += [f"#SBATCH {o}" for o in opts if " " not in o]
    run = [sys.executable, os.path.join(tools, "rcac-sweep"), grid_copy, "--out", out, "--run-cell-from", cells_file,
           "--threads", str(threads), "--ranks", str(ranks)]
    bin_dir = os.path.dirname(grid_cells.find_binary("rcac-train"))
    lines += ["set -u",
              "# The binaries found at submission; each task first checks that its node's CPU has the instructions",
              "# they were built for (cpu-needs.txt beside them), so a -march=native build meets no SIGILL (docs/cluster.md).",
              f"export RCAC_BIN_DIR={shlex.quote(bin_dir)}",
              "# exec: the warning signal reaches rcac-sweep itself, which stops the cell cleanly and requeues it",
              "exec " + " ".join(shlex.quote(a) for a in run) + ' --index "$SLURM_ARRAY_TASK_ID"']
    return "\n".join(lines) + "\n"


def submit(args, grid_path, grid, sweep, out):
    """Writes (and unless dry_run submits) one array of the cells not done, not queued and not running elsewhere;
    a cell whose task Slurm holds is cancelled there and submitted again. Returns 0."""
    if args.time and seconds(args.time) is None:
        raise SlurmError(f"--time {args.time}: not a time sbatch takes (minutes, MM:SS, HH:MM:SS, D-HH, D-HH:MM, "
                         "D-HH:MM:SS or UNLIMITED)")
    if args.max_running is not None and args.max_running < 1:
        raise SlurmError("--max-running must be at least 1")
    sbatch = need("sbatch") if not args.dry_run else shutil.which("sbatch")
    os.makedirs(out, exist_ok=True)
    lock = grid_cells.lock_sweep_folder(out, "submitting", os.path.join("slurm", "submit.lock"))  # one at a time
    try:
        return submit_locked(args, grid_path, sweep, out, sbatch)
    finally:
        lock.close()


def submit_locked(args, grid_path, sweep, out, sbatch):
    sweep.classify()
    q = queued(out)
    for name, (st, key, reason) in list(q.items()):
        kind = hold_kind(st, reason)
        if kind == "user":
            grid_cells.say(f"rcac-sweep: {name}'s task {key} is held ({reason}): not submitted again; release it "
                           f"(scontrol release {key}) or cancel it (scancel {key}) to submit the cell anew")
        elif kind == "slurm":  # Slurm would hold it forever: cancelled (ours: its id and script match) and resubmitted
            r = subprocess.run(["scancel", key], capture_output=True, text=True)
            if r.returncode == 0:
                grid_cells.say(f"rcac-sweep: {name}'s task {key} is held by Slurm ({reason or st}): cancelled there "
                               "and submitted again")
                del q[name]
            else:
                grid_cells.say(f"rcac-sweep: {name}'s task {key} is held by Slurm ({reason or st}) and scancel "
                               f"failed ({r.stderr.strip()}): not submitted again")
    todo = [c for c in sweep.run_order() if c.name not in q and c.state != "running"]
    for c in sweep.cells:
        if c.name in q:
            grid_cells.say(f"rcac-sweep: {c.name} is {q[c.name][0].lower()} in Slurm ({q[c.name][1]}): not submitted "
                           "again")
        elif c.state == "running":
            grid_cells.say(f"rcac-sweep: {c.name} is being run by {c.holder}: not submitted")
    if not todo:
        grid_cells.say(f"rcac-sweep: nothing to submit ({sum(c.state == 'done' for c in sweep.cells)} cells done, "
                       f"{len(q)} in Slurm, {sum(c.state == 'running' and c.name not in q for c in sweep.cells)} "
                       "running elsewhere)")
        return 0
    threads = args.cpus_per_task or 1
    for c in todo:
        saved = c.saved_threads() if c.checkpoints() else None
        if saved is not None and saved != threads:
            grid_cells.say(f"rcac-sweep: warning: {c.name} resumes with the {saved} thread(s) it started with (a run "
                           f"is bit-reproducible for one thread count), not --cpus-per-task {threads}")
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
    opts = sbatch_options(args, os.path.abspath(out), len(todo), args.ranks, threads)
    with open(stem + ".sh", "w", encoding="utf-8") as f:
        f.write(sbatch_script(opts, os.path.abspath(grid_copy), os.path.abspath(stem + ".cells"), os.path.abspath(out),
                              args.ranks, threads))
    os.chmod(stem + ".sh", 0o755)
    grid_cells.say(f"rcac-sweep: {len(todo)} cells in {stem}.sh (index → cell: {stem}.cells)")
    if args.dry_run or not sbatch:
        grid_cells.say("rcac-sweep: --dry-run: not submitted" if args.dry_run else "rcac-sweep: sbatch not found")
        return 0
    r = subprocess.run([sbatch, "--parsable"] + opts + [stem + ".sh"], capture_output=True, text=True)
    if r.returncode != 0:  # the cells' earlier task records stay as they were
        raise SlurmError(f"sbatch refused {stem}.sh: {r.stderr.strip() or r.stdout.strip()}")
    job = r.stdout.strip().split(";")[0]
    with open(stem + ".job", "w", encoding="utf-8") as f:
        f.write(job + "\n")
    for i, c in enumerate(todo):  # a submitted cell's record: its new task (unless that task has written already)
        s = read_state(out, c.name)
        if not (s and s[1] == f"{job}_{i}"):
            write_state(out, c.name, "submitted", f"{job}_{i}", "")
    grid_cells.say(f"rcac-sweep: submitted job array {job} ({len(todo)} tasks); rcac-sweep {grid_path} --out {out} "
                   "--status shows them")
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


def leave_to_holder(out, c, task, holder):
    """The task's end where another process runs its cell: recorded, said, exit 0."""
    write_state(out, c.name, "elsewhere", f"{task}: run by {holder}")
    grid_cells.say(f"rcac-sweep: {c.name} is being run by {holder}: this task leaves it to that process")
    return 0


def run_one_cell(grid, out, cells_file, index, threads, ranks, task):
    """One array task: its cell started or resumed in the foreground. Returns the exit status."""
    cell_name = cell_of(cells_file, index)
    cells = [c for c in grid_cells.cells_of(grid, out) if c.name == cell_name]
    if not cells:
        raise grid_cells.GridError(f"array index {index} names no cell of the grid ({cells_file})")
    c = cells[0]
    log = os.path.join(slurm_dir(out), "logs", task + ".out")
    grid_cells.classify(cells)
    if c.state == "done":
        write_state(out, c.name, "done", task)
        grid_cells.say(f"rcac-sweep: {c.name} is done already")
        return 0
    if c.holder:  # another process runs it (a local sweep, a second submission's task): left to it
        return leave_to_holder(out, c, task, c.holder)
    start_ckpt = newest_checkpoint(c)
    binary = grid_cells.find_binary("rcac-train" if grid["runner"] == "train" else "rcac-launch")
    missing = cpu_check.missing_instructions(os.path.dirname(binary))
    if missing:
        raise cpu_check.CpuMismatch(missing)
    if ranks > 1:  # the other ranks' nodes too: one check per rank, wherever srun places them
        missing = cpu_check.missing_on_ranks(os.path.dirname(binary), ranks, threads)
        if missing:
            raise cpu_check.CpuMismatch(missing)
    if os.path.isdir(c.run_dir) and not c.checkpoints() and not grid_cells.clear_unstarted(c.run_dir):
        return leave_to_holder(out, c, task, grid_cells.folder_holder(c.run_dir) or "another process")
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
    grid_cells.say(f"rcac-sweep: {c.name} ({'resumed' if c.checkpoints() else 'started'}) in task {task}: {' '.join(cmd)}")
    sys.stdout.flush()
    env = dict(os.environ, OMP_NUM_THREADS=str(c.threads(threads)))
    old = signal.pthread_sigmask(signal.SIG_BLOCK, (signal.SIGUSR1, signal.SIGTERM, signal.SIGINT, signal.SIGHUP))
    try:
        # The child stops cleanly (its checkpoint) if this task's process dies, even by SIGKILL: no rcac-train goes
        # on unsupervised in a task Slurm thinks ended (rcac-train takes SIGINT, srun forwards SIGTERM to its ranks).
        child["p"] = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, env=env,
                                      preexec_fn=lambda: grid_cells.stop_with_parent(
                                          signal.SIGTERM if ranks > 1 else signal.SIGINT, old))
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
    holder = grid_cells.folder_holder(c.run_dir) if code == 2 else None
    if holder:  # refused: another process took the folder between our look and the child's start
        return leave_to_holder(out, c, task, holder)
    if c.finished():
        write_state(out, c.name, "done", task)
        grid_cells.say(f"rcac-sweep: {c.name} done at {c.env_steps:,} env steps")
        return 0
    stopped_cleanly = code in (0, -signal.SIGINT, -signal.SIGTERM, -signal.SIGHUP, -signal.SIGUSR1)
    if stop["sig"] == signal.SIGUSR1 and stopped_cleanly and newest_checkpoint(c) <= start_ckpt:
        # Warned before any progress (a time limit too short for Slurm's early warning): a requeue would repeat it
        write_state(out, c.name, "failed", f"warned of the time limit before any progress; give it a longer --time "
                                           f"(see {log})")
        grid_cells.say(f"rcac-sweep: {c.name} made no progress before the time-limit warning; not requeued")
        return 1
    if stop["sig"] == signal.SIGUSR1 and stopped_cleanly:  # the limit is near: requeue, which resumes the cell
        write_state(out, c.name, "requeued", task)
        grid_cells.say(f"rcac-sweep: {c.name} stopped at {c.env_steps:,} env steps before the time limit; requeueing {task}")
        sys.stdout.flush()
        r = subprocess.run(["scontrol", "requeue", task], capture_output=True, text=True)
        if r.returncode != 0:
            grid_cells.say(f"rcac-sweep: scontrol requeue {task} failed: {r.stderr.strip()}; submit again to resume it")
        return 0
    if stop["sig"] and stopped_cleanly:
        write_state(out, c.name, "interrupted", task)
        grid_cells.say(f"rcac-sweep: {c.name} stopped at {c.env_steps:,} env steps ({signal.Signals(stop['sig']).name}); "
               "submit again to resume it")
        return 0
    write_state(out, c.name, "failed", f"exit {code}; see {log}")
    grid_cells.say(f"rcac-sweep: {c.name} failed (exit {code})")
    return 1
