"""LIGGGHTS as a process: one run fed commands through its standard input.

`Liggghts(work, binary, ranks)` starts `binary` (through `mpirun -np ranks`
for ranks > 1) in the directory `work`, in a process group of its own, so
that closing it (or a signal to this Python process) ends every rank and
mpirun and its ranks with it (they share its session): nothing is left running. Every batch of commands (`submit`)
ends with `print ... file mark_<k>.txt`; `wait(k)` returns once that file
is written, so the next batch can run while the last one's dumps are read.
"""
import os
import re
import shutil
import signal
import subprocess
import tempfile
import time
from pathlib import Path

SETUP_TIMEOUT = 120.0         # s of wall time for LIGGGHTS to start and answer
CHUNK_TIMEOUT = 600.0         # s of wall time for one chunk
EXIT_TIMEOUT = 30.0
MPI_STOP_TIMEOUT = 5.0      # s for mpirun to end its ranks after SIGTERM
MPIRUN = "mpirun"
SCRATCH_PREFIX = "cascade-mpi-"  # + pid: OpenMPI's session files of one run (Liggghts)
# LIGGGHTS's fatal error when atoms leave the box (boundary f): the integration blew up
LOST = re.compile(r"Lost atoms", re.I)


class LiggghtsError(RuntimeError):
    """LIGGGHTS failed, timed out or did something the conversion cannot follow."""


class LostAtoms(LiggghtsError):
    """LIGGGHTS lost atoms (they left the box): a numerical blow-up, not a LIGGGHTS failure."""


def mpi_command(binary, ranks, environ=os.environ):
    """The argv that starts `binary` on `ranks` MPI ranks (just the binary for 1).

    As root, OpenMPI's mpirun refuses to start without --allow-run-as-root;
    --oversubscribe lets a 2-rank run start on a machine with fewer free slots.
    """
    if ranks <= 1:
        return [str(binary)]
    mpirun = shutil.which(MPIRUN, path=environ.get("PATH"))
    if mpirun is None:
        raise LiggghtsError(f"{MPIRUN} not found (valid: apt-get install openmpi-bin)")
    argv = [mpirun, "-np", str(ranks), "--oversubscribe"]
    if os.geteuid() == 0:
        argv.append("--allow-run-as-root")
    return argv + [str(binary)]


def mpi_environment(scratch, ranks, environ=os.environ):
    """The environment of a LIGGGHTS process: OpenMPI's session directory and shared-memory
    files in `scratch` (removed with it: a killed run leaves nothing in /tmp or /dev/shm;
    even a one-rank run leaves a session directory behind otherwise); for ranks > 1 shared
    memory on one machine, without the single-copy mechanism containers often lack."""
    env = dict(environ)
    env.update(TMPDIR=str(scratch), OMPI_MCA_orte_tmpdir_base=str(scratch))
    if ranks > 1:
        env.update(OMPI_MCA_btl_vader_backing_directory=str(scratch))
        env.setdefault("OMPI_MCA_btl_vader_single_copy_mechanism", "none")
        env.setdefault("OMPI_MCA_rmaps_base_oversubscribe", "1")
        env.setdefault("OMPI_MCA_btl", "self,vader")
        env.setdefault("OMPI_MCA_mpi_yield_when_idle", "1")  # 2 ranks may share a core
    return env


def session_members(sid):
    """PIDs of the processes whose session id is `sid` (from /proc; [] where unreadable)."""
    found = []
    try:
        entries = os.listdir("/proc")
    except OSError:
        return found
    for name in entries:
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat", "rb") as f:
                fields = f.read().rsplit(b")", 1)[1].split()
        except (OSError, IndexError):
            continue
        if len(fields) > 3 and int(fields[3]) == sid:  # state ppid pgrp session
            found.append(int(name))
    return found


def clean_scratch(base=None):
    """Remove the scratch directories of LIGGGHTS runs whose Python process is dead."""
    base = Path(base or tempfile.gettempdir())
    for path in base.glob(f"{SCRATCH_PREFIX}*"):
        try:
            pid = int(path.name[len(SCRATCH_PREFIX):].split("-", 1)[0])
        except ValueError:
            continue
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            shutil.rmtree(path, ignore_errors=True)
        except PermissionError:
            pass


def _die_with_parent():
    """In the child before exec: SIGKILL it when the Python process that started it dies,
    even by kill -9 (Linux prctl PR_SET_PDEATHSIG), so that no LIGGGHTS outlives its run."""
    try:
        import ctypes
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


class Liggghts:
    """One LIGGGHTS run in `work`, fed through its standard input (module docstring)."""

    def __init__(self, work, binary, ranks=1):
        self.work = Path(work)
        self.work.mkdir(parents=True, exist_ok=True)
        self.log = self.work / "log.liggghts"
        self.err = open(self.work / "stderr.txt", "w")
        self.marks = 0
        self.started = time.perf_counter()
        self.ranks = ranks
        # short (UNIX socket paths), private, removed by close(); named by our pid, so that
        # the scratch of a run killed with -9 is removed by the next run (clean_scratch)
        clean_scratch()
        self.scratch = tempfile.mkdtemp(prefix=f"{SCRATCH_PREFIX}{os.getpid()}-")
        try:
            argv = mpi_command(binary, ranks) + ["-echo", "none", "-screen", "none",
                                                 "-log", str(self.log), "-nocite"]
            self.proc = subprocess.Popen(
                argv, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=self.err,
                cwd=self.work, text=True, env=mpi_environment(self.scratch, ranks),
                start_new_session=True, preexec_fn=_die_with_parent)
        except (OSError, LiggghtsError) as exc:
            self.err.close()
            shutil.rmtree(self.scratch, ignore_errors=True)
            if isinstance(exc, LiggghtsError):
                raise
            raise LiggghtsError(f"cannot start {argv[0]}: {exc.strerror or exc}") from None

    def failure(self):
        """The last ERROR line of LIGGGHTS's log (or of its stderr), else a description."""
        for path in (self.work / "log.run", self.log, self.work / "stderr.txt"):
            try:
                lines = path.read_text(errors="replace").splitlines()
            except OSError:
                continue
            errs = [ln.strip() for ln in lines if "ERROR" in ln]
            if errs:
                return errs[-1]
        code = self.proc.poll()
        return f"LIGGGHTS exited with status {code}" if code is not None else "no answer"

    def _error(self, what):
        why = self.failure()
        cls = LostAtoms if LOST.search(why) else LiggghtsError
        return cls(f"{what}: {why}")

    def submit(self, text, what):
        """Send `text` and a marker; returns the marker's number for wait()."""
        k = self.marks
        self.marks += 1
        try:
            self.proc.stdin.write(text + f'print "mark {k}" file mark_{k}.txt\n')
            self.proc.stdin.flush()
        except (BrokenPipeError, OSError):
            raise self._error(what) from None
        return k

    def wait(self, k, timeout, what):
        """Wait until LIGGGHTS has done batch k (LiggghtsError if it fails or times out)."""
        mark = self.work / f"mark_{k}.txt"
        deadline = time.monotonic() + timeout
        pause = 0.0005
        while True:
            try:
                if mark.read_text().strip():
                    mark.unlink()
                    return
            except OSError:
                pass
            if self.proc.poll() is not None:
                raise self._error(what)
            if time.monotonic() > deadline:
                raise LiggghtsError(f"{what}: no answer from LIGGGHTS within {timeout:g} s")
            time.sleep(pause)
            pause = min(2 * pause, 0.005)

    def send(self, text, timeout, what):
        """submit() and wait()."""
        self.wait(self.submit(text, what), timeout, what)

    def version(self):
        """LIGGGHTS's version string from the head of its log (None if unreadable)."""
        try:
            head = self.log.read_text(errors="replace").splitlines()[0]
        except (OSError, IndexError):
            return None
        m = re.search(r"Version\s+([^,)]+)", head)
        return m.group(1).strip() if m else head.strip()

    def banner(self):
        """The first line of LIGGGHTS's log (the full version banner), or None."""
        try:
            return self.log.read_text(errors="replace").splitlines()[0].strip()
        except (OSError, IndexError):
            return None

    def _kill(self):
        """SIGKILL every process of LIGGGHTS's session: the binary, or mpirun and its ranks
        (OpenMPI puts each rank in a process group of its own, in mpirun's session)."""
        for pid in session_members(self.proc.pid):
            try:
                os.kill(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass

    def _stop(self):
        """Stop a run that is not finished: mpirun is asked first (SIGTERM: it ends its ranks
        and removes its files), then everything left in the session is killed."""
        if self.ranks > 1:
            try:
                self.proc.terminate()
                self.proc.wait(timeout=MPI_STOP_TIMEOUT)
            except (subprocess.TimeoutExpired, OSError):
                pass
        self._kill()

    def close(self, finish=False):
        """End LIGGGHTS: with `finish`, EOF on its input and wait; else (or if it lingers)
        stop it. Never raises; nothing of it is left running, its scratch is removed."""
        try:
            if self.proc.poll() is None:
                try:
                    self.proc.stdin.close()
                except OSError:
                    pass
                if not finish:
                    self._stop()
                try:
                    self.proc.wait(timeout=EXIT_TIMEOUT)
                except subprocess.TimeoutExpired:
                    self._stop()
                    self.proc.wait()
            self._kill()  # an MPI rank that outlived mpirun
        finally:
            self.err.close()
            shutil.rmtree(self.scratch, ignore_errors=True)
