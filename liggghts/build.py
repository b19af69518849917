"""Build LIGGGHTS 3.8.0 with this project's contact models, cached outside the checkout.

    /usr/bin/python3 liggghts/build.py            # build if needed (progress shown); prints the binary
    /usr/bin/python3 liggghts/build.py --check    # exit 0 and print the binary if it is built, else 1
    /usr/bin/python3 liggghts/build.py --prune    # remove the cached builds of other inputs

Steps (docs/liggghts.md, "Building"): Debian's source of liggghts fetched
with apt-get through private apt directories (a deb-src entry for the archive
and suite of the machine's own sources; the system's apt configuration is
not touched), the orig tarball checked against its pinned SHA-256 and
unpacked, the project's fixes applied (FIXES: gcc 12, no VTK), the model
headers of liggghts/models/ and the short contact-model whitelist added,
`Make.sh style` and `Make.sh models`, cmake and make of the binary only.

The build lives in CACHE/liggghts-<hash> (CACHE = $CASCADE_CACHE, else
$XDG_CACHE_HOME/cascade-chain, else ~/.cache/cascade-chain); <hash> covers
this script (fixes, flags, whitelist), the model headers and the tarball, so
a build is reused until one of them changes. It is built in a hidden
temporary directory and renamed into place when complete; a half-built tree
never counts. Unchanged translation units come from ccache (CACHE/ccache),
so a new hash after editing a model header recompiles only what includes it.
Exit status: 0 built (or already built), 1 a step failed (one line
`error: liggghts-build: <step>: <what>`, the step's log kept in
CACHE/liggghts-<hash>.failed.log), 2 bad option, 128 + N on signal N.
"""
import argparse
import fcntl
import hashlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tarfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
MODELS = HERE / "models"               # this project's contact-model headers
TARBALL = "liggghts_3.8.0+repack1.orig.tar.xz"
TARBALL_SHA256 = "c18721d9a870c5170f03b91e4f1ffe13335c66ed1f0ff2c64ebd3be91c37867a"
TOP = "LIGGGHTS-PUBLIC-3.8.0"          # the tarball's top directory
# LIGGGHTS's own default flags (CMakeLists.txt drops them when CXXFLAGS is set, so they are
# always passed explicitly); no -march, no -ffast-math: IEEE doubles as numpy computes them
CXX_FLAGS = ("-O2 -funroll-loops -fstrict-aliasing -Wall -Wno-uninitialized -std=c++11 "
             "-Wno-literal-suffix -fPIC")
# the contact-model combinations compiled into the fast path (Make.sh models reads it):
# the chain, the 3D example with friction, and the dry contact (restitution tests)
WHITELIST = (
    "GRAN_MODEL(HERTZ_BRILLIANTOV, TANGENTIAL_NO_HISTORY, COHESION_BAGHERI, ROLLING_OFF, SURFACE_DEFAULT)",
    "GRAN_MODEL(HERTZ_BRILLIANTOV, TANGENTIAL_HISTORY, COHESION_BAGHERI, ROLLING_OFF, SURFACE_DEFAULT)",
    "GRAN_MODEL(HERTZ_BRILLIANTOV, TANGENTIAL_NO_HISTORY, COHESION_OFF, ROLLING_OFF, SURFACE_DEFAULT)",
)
# (file in src/, text, replacement, why): each text must occur exactly once
FIXES = (
    ("utils.h",
     "    return static_cast< std::ostringstream & >(( std::ostringstream() << std::dec << a ) ).str();",
     "    std::ostringstream oss;\n    oss << std::dec << a;\n    return oss.str();",
     "gcc 12: a temporary ostringstream cannot be bound to a non-const reference"),
    ("finish.cpp",
     "      if (neighbor->lists[m]->numneigh > 0) {",
     "      if (neighbor->lists[m]->numneigh != NULL) {",
     "gcc 12: ordered comparison of a pointer with 0"),
    ("CMakeLists.txt",
     "ADD_DEPENDENCIES(liggghts_obj GenerateHeaders)",
     "# ADD_DEPENDENCIES(liggghts_obj GenerateHeaders): the style headers are generated once, "
     "by liggghts/build.py",
     "the style headers and version_liggghts.h are generated once, reproducibly (no date)"),
)
REMOVE = ("dump_mesh_vtk.h", "dump_mesh_vtk.cpp")  # include VTK without a guard (not installed)
LOG_TAIL = 400  # lines of a failed step's output kept in the .failed.log


class BuildError(RuntimeError):
    """A build step failed: `step` and a one-line `what`."""

    def __init__(self, step, what):
        super().__init__(f"{step}: {what}")
        self.step, self.what = step, what


class Interrupted(BaseException):
    def __init__(self, signum):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


# --- where and what -----------------------------------------------------------------------

def cache_root(environ=os.environ):
    """The cache directory: $CASCADE_CACHE, else $XDG_CACHE_HOME/cascade-chain, else
    ~/.cache/cascade-chain."""
    if environ.get("CASCADE_CACHE"):
        return Path(environ["CASCADE_CACHE"]).expanduser()
    base = environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base).expanduser() / "cascade-chain"


def model_headers():
    """The project's model headers (sorted paths)."""
    return sorted(MODELS.glob("*_model_*.h"))


def inputs_hash():
    """16 hex digits of SHA-256 over this script, the model headers and the tarball's hash:
    everything the binary is made from."""
    h = hashlib.sha256()
    for path in [Path(__file__).resolve()] + model_headers():
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    h.update(TARBALL_SHA256.encode())
    return h.hexdigest()[:16]


def build_dir(cache=None, digest=None):
    return Path(cache or cache_root()) / f"liggghts-{digest or inputs_hash()}"


def binary(cache=None):
    """The path of the built binary for the current inputs, or None if it is not built."""
    d = build_dir(cache)
    exe = d / "bin" / "liggghts"
    if (d / "manifest.json").is_file() and os.access(exe, os.X_OK):
        return exe
    return None


def manifest(cache=None):
    """The manifest.json of the current build (dict), or None."""
    exe = binary(cache)
    if exe is None:
        return None
    return json.loads((exe.parent.parent / "manifest.json").read_text())


# --- steps -------------------------------------------------------------------------------

class Log:
    """The output of the build's commands, one file; the tail goes into an error."""

    def __init__(self, path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.file = open(self.path, "w")

    def write(self, text):
        self.file.write(text)
        self.file.flush()

    def tail(self, n=LOG_TAIL):
        try:
            return self.path.read_text(errors="replace").splitlines()[-n:]
        except OSError:
            return []

    def close(self):
        self.file.close()


_children = []


def run(cmd, step, log, cwd, env, on_line=None):
    """Run cmd in its own process group, its output into the log (and on_line per line);
    BuildError with the last meaningful line if it fails."""
    log.write(f"\n$ {' '.join(map(str, cmd))}   (in {cwd})\n")
    try:
        proc = subprocess.Popen([str(c) for c in cmd], cwd=cwd, env=env, stdout=subprocess.PIPE,
                                stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, text=True,
                                errors="replace", start_new_session=True)
    except OSError as exc:
        raise BuildError(step, f"cannot run {cmd[0]}: {exc.strerror or exc}") from None
    _children.append(proc)
    try:
        for line in proc.stdout:
            log.write(line)
            if on_line:
                on_line(line)
        code = proc.wait()
    finally:
        _children.remove(proc)
    if code != 0:
        raise BuildError(step, f"{Path(str(cmd[0])).name} exited with status {code}: "
                               f"{last_error(log.tail(60))}")


def last_error(lines):
    """The most telling line of a failed command's output."""
    for pattern in (r"error:", r"Error|ERROR|E: ", r"."):
        hits = [ln.strip() for ln in lines if re.search(pattern, ln) and ln.strip()]
        if hits:
            return hits[-1][:300]
    return "no output"


def kill_children():
    for proc in list(_children):
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        proc.wait()


def os_codename(path="/etc/os-release"):
    try:
        text = Path(path).read_text()
    except OSError:
        return None
    m = re.search(r'^VERSION_CODENAME="?([^"\n]+)"?', text, re.M)
    return m.group(1) if m else None


def system_sources(etc=Path("/etc/apt")):
    """The machine's `deb` entries: [(uris, suites, components, signed_by)] from
    sources.list, sources.list.d/*.list and *.sources (read only)."""
    entries = []
    files = [etc / "sources.list"] + sorted((etc / "sources.list.d").glob("*.list"))
    for f in files:
        try:
            lines = f.read_text().splitlines()
        except OSError:
            continue
        for ln in lines:
            ln = ln.split("#", 1)[0].strip()
            m = re.match(r"^deb\s+(?:\[([^\]]*)\]\s+)?(\S+)\s+(\S+)\s+(.+)$", ln)
            if m:
                opts = dict(o.split("=", 1) for o in (m.group(1) or "").split() if "=" in o)
                entries.append(([m.group(2)], [m.group(3)], m.group(4).split(),
                                opts.get("signed-by")))
    for f in sorted((etc / "sources.list.d").glob("*.sources")):
        try:
            text = f.read_text()
        except OSError:
            continue
        for stanza in re.split(r"\n\s*\n", text):
            fields = {}
            for ln in stanza.splitlines():
                if ln.startswith("#") or ":" not in ln or ln[0].isspace():
                    continue
                key, value = ln.split(":", 1)
                fields[key.strip().lower()] = value.strip()
            if "deb" in fields.get("types", "").split() and fields.get("enabled", "yes") != "no":
                entries.append((fields.get("uris", "").split(), fields.get("suites", "").split(),
                                fields.get("components", "").split(), fields.get("signed-by")))
    return entries


def deb_src_entry(codename, entries):
    """A deb822 deb-src stanza for the first entry that carries `codename` main."""
    for uris, suites, comps, signed in entries:
        if codename in suites and "main" in comps and uris:
            lines = ["Types: deb-src", f"URIs: {' '.join(uris)}", f"Suites: {codename}",
                     "Components: main"]
            if signed:
                lines.append(f"Signed-By: {signed}")
            return "\n".join(lines) + "\n"
    return None


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def fetch_source(cache, log, env, say):
    """The verified orig tarball in CACHE/src (downloaded with apt-get if missing)."""
    dest = cache / "src" / TARBALL
    if dest.is_file() and sha256(dest) == TARBALL_SHA256:
        return dest
    codename = os_codename()
    if not codename:
        raise BuildError("apt sources", "no VERSION_CODENAME in /etc/os-release")
    entry = deb_src_entry(codename, system_sources())
    if entry is None:
        raise BuildError("apt sources", f"no 'deb' entry with {codename} main in /etc/apt/"
                                        "sources.list*")
    say(f"fetching Debian's liggghts source ({codename}) with apt-get (private lists)")
    apt = cache / f".apt.tmp-{os.getpid()}"
    shutil.rmtree(apt, ignore_errors=True)
    for sub in ("parts", "lists/partial", "cache/archives/partial", "dl"):
        (apt / sub).mkdir(parents=True)
    (apt / "parts" / "cascade-liggghts-src.sources").write_text(entry)
    log.write(f"\n# private deb-src entry:\n{entry}")
    opts = ["-o", "Dir::Etc::SourceList=/dev/null", "-o", f"Dir::Etc::SourceParts={apt}/parts",
            "-o", f"Dir::State::Lists={apt}/lists", "-o", f"Dir::Cache={apt}/cache"]
    if os.geteuid() == 0:  # apt's _apt user cannot write into the private directories
        opts += ["-o", "APT::Sandbox::User=root"]
    try:
        run(["apt-get", "-q", *opts, "update"], "apt-get update", log, apt, env)
        try:
            run(["apt-get", "-q", *opts, "source", "--download-only", "liggghts"],
                "apt-get source", log, apt / "dl", env)
        except BuildError as exc:
            # Debian's patch tarball is not served (404); only the orig tarball is needed
            if not (apt / "dl" / TARBALL).is_file():
                raise exc
            log.write("# apt-get source failed after the orig tarball arrived: "
                      "that is enough here\n")
        got = apt / "dl" / TARBALL
        if not got.is_file():
            raise BuildError("apt-get source", f"{TARBALL} was not downloaded")
        digest = sha256(got)
        if digest != TARBALL_SHA256:
            raise BuildError("source", f"{TARBALL} has SHA-256 {digest}, expected "
                                       f"{TARBALL_SHA256}")
        dest.parent.mkdir(parents=True, exist_ok=True)
        tmp = dest.with_name(f".{TARBALL}.tmp-{os.getpid()}")
        shutil.copyfile(got, tmp)
        os.replace(tmp, dest)
    finally:
        shutil.rmtree(apt, ignore_errors=True)
    return dest


def unpack(tarball, into):
    """Extract the tarball (members checked: no absolute paths, no '..', no links out)."""
    with tarfile.open(tarball) as tar:
        members = tar.getmembers()
        for m in members:
            p = Path(m.name)
            if p.is_absolute() or ".." in p.parts or not p.parts or p.parts[0] != TOP:
                raise BuildError("unpack", f"unexpected member {m.name!r}")
            if (m.issym() or m.islnk()) and (Path(m.linkname).is_absolute()
                                              or ".." in Path(m.linkname).parts):
                raise BuildError("unpack", f"link out of the tree {m.name!r}")
        tar.extractall(into, members=members)
    return Path(into) / TOP


def apply_fixes(src):
    """FIXES and REMOVE in src/ (BuildError if a text is not found exactly once)."""
    for name, old, new, _why in FIXES:
        path = src / name
        text = path.read_text(errors="surrogateescape")
        count = text.count(old)
        if count != 1:
            raise BuildError("fixes", f"{name}: expected the text once, found {count} times")
        path.write_text(text.replace(old, new), errors="surrogateescape")
    for name in REMOVE:
        (src / name).unlink()


def add_models(src, digest):
    """Copy the model headers and the whitelist into src/."""
    for path in model_headers():
        shutil.copyfile(path, src / path.name)
    (src / "style_contact_model.whitelist").write_text("\n".join(WHITELIST) + "\n")


def version_header(digest):
    return (f'#define LIGGGHTS_VERSION "LIGGGHTS-PUBLIC 3.8.0, with cascade-chain models, '
            f'build {digest}"\n')


def tool_versions(env):
    out = {}
    for name, cmd in (("gcc", ["g++", "-dumpfullversion"]), ("cmake", ["cmake", "--version"]),
                      ("mpi", ["mpicxx", "--showme:version"]), ("ccache", ["ccache", "-V"])):
        try:
            text = subprocess.run(cmd, capture_output=True, text=True, env=env,
                                  timeout=30).stdout.strip() or None
        except (OSError, subprocess.SubprocessError):
            text = None
        out[name] = text.splitlines()[0] if text else None
    return out


class Progress:
    """A progress bar from make's "[ NN%]" lines (tqdm, to stderr) or plain lines."""

    def __init__(self, quiet):
        self.quiet = quiet
        self.bar = None
        self.done = 0
        if not quiet:
            try:
                from tqdm import tqdm
                self.bar = tqdm(total=100, desc="liggghts: compiling", unit="%",
                                file=sys.stderr, ascii=True, dynamic_ncols=True,
                                bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}")
            except ImportError:
                self.bar = None

    def line(self, text):
        m = re.match(r"^\[\s*(\d+)%\]", text)
        if not m:
            return
        pct = int(m.group(1))
        if pct > self.done:
            if self.bar is not None:
                self.bar.update(pct - self.done)
            elif not self.quiet and pct // 10 > self.done // 10:
                print(f"liggghts: compiling {pct}%", file=sys.stderr, flush=True)
            self.done = pct

    def close(self):
        if self.bar is not None:
            self.bar.close()


def build_env(cache):
    env = {k: v for k, v in os.environ.items()
           if k not in ("CXXFLAGS", "CFLAGS", "CPPFLAGS", "LDFLAGS", "MAKEFLAGS", "MFLAGS",
                        "MAKELEVEL")}
    env.update(LC_ALL="C", CCACHE_DIR=str(cache / "ccache"), CCACHE_BASEDIR=str(cache),
               CCACHE_NOHASHDIR="1", CCACHE_MAXSIZE="3G",
               CCACHE_SLOPPINESS="include_file_mtime,include_file_ctime,time_macros")
    return env


def build(cache, jobs, quiet):
    """Build (or find) the binary of the current inputs; its path."""
    digest = inputs_hash()
    dest = build_dir(cache, digest)
    if binary(cache) is not None:
        return dest / "bin" / "liggghts", False
    say = (lambda msg: None) if quiet else (lambda msg: print(f"liggghts: {msg}",
                                                                file=sys.stderr, flush=True))
    cache.mkdir(parents=True, exist_ok=True)
    lock = open(cache / f"liggghts-{digest}.lock", "w")
    fcntl.flock(lock, fcntl.LOCK_EX)  # a concurrent build of the same inputs: wait for it
    try:
        if binary(cache) is not None:
            return dest / "bin" / "liggghts", False
        tmp = cache / f".liggghts-{digest}.tmp-{os.getpid()}"
        shutil.rmtree(tmp, ignore_errors=True)
        tmp.mkdir()
        log = Log(tmp / "build.log")
        env = build_env(cache)
        t0 = time.monotonic()
        times = {}
        try:
            tarball = fetch_source(cache, log, env, say)
            times["fetch_s"] = time.monotonic() - t0
            say(f"unpacking {TARBALL} and applying the project's fixes")
            top = unpack(tarball, tmp)
            src = top / "src"
            apply_fixes(src)
            add_models(src, digest)
            run(["sh", "Make.sh", "style"], "Make.sh style", log, src, env)
            (src / "version_liggghts.h").write_text(version_header(digest))
            run(["sh", "Make.sh", "models"], "Make.sh models", log, src, env)
            generated = (src / "style_contact_model.h").read_text()
            for entry in WHITELIST:
                if entry not in generated:
                    raise BuildError("Make.sh models", f"{entry} missing from "
                                                       "style_contact_model.h")
            say("configuring (cmake; MPI, no VTK, no JPEG)")
            bld = tmp / "build"
            bld.mkdir()
            t1 = time.monotonic()
            run(["cmake", "-S", src, "-B", bld, "-DCMAKE_BUILD_TYPE=",
                 f"-DCMAKE_CXX_FLAGS={CXX_FLAGS}", "-DCMAKE_CXX_COMPILER_LAUNCHER=ccache",
                 "-DCMAKE_DISABLE_FIND_PACKAGE_VTK=ON", "-DCMAKE_DISABLE_FIND_PACKAGE_JPEG=ON"],
                "cmake", log, bld, env)
            if "MPI NOT found" in "\n".join(log.tail(200)):  # LIGGGHTS would use its MPI stubs
                raise BuildError("cmake", "MPI not found (valid: apt-get install libopenmpi-dev)")
            say(f"compiling with make -j{jobs} (unchanged files come from ccache)")
            bar = Progress(quiet)
            try:
                run(["make", f"-j{jobs}", "liggghts_bin"], "make", log, bld, env, bar.line)
            finally:
                bar.close()
            times["compile_s"] = time.monotonic() - t1
            exe = bld / "liggghts"
            (tmp / "bin").mkdir()
            shutil.copy2(exe, tmp / "bin" / "liggghts")
            say("smoke test: the models are registered and whitelisted")
            smoke(tmp / "bin" / "liggghts", tmp / "smoke", log, env)
            times["total_s"] = time.monotonic() - t0
            info = {"hash": digest, "tarball": TARBALL, "tarball_sha256": TARBALL_SHA256,
                    "models": {p.name: sha256(p) for p in model_headers()},
                    "whitelist": list(WHITELIST), "cxx_flags": CXX_FLAGS,
                    "fixes": [f"{name}: {why}" for name, _, _, why in FIXES]
                    + [f"removed {name}" for name in REMOVE],
                    "tools": tool_versions(env), "times": times,
                    "built": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
            (tmp / "manifest.json").write_text(json.dumps(info, indent=1) + "\n")
            log.close()
            if dest.exists():  # an incomplete leftover of another process: replace it
                shutil.rmtree(dest)
            os.rename(tmp, dest)
            (cache / f"liggghts-{digest}.failed.log").unlink(missing_ok=True)
            return dest / "bin" / "liggghts", True
        except BaseException as exc:
            kill_children()
            if isinstance(exc, BuildError):
                failed = cache / f"liggghts-{digest}.failed.log"
                try:
                    failed.write_text("\n".join(log.tail()) + "\n")
                    exc.what += f" (log: {failed})"
                except OSError:
                    pass
            log.close()
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    finally:
        lock.close()
        (cache / f"liggghts-{digest}.lock").unlink(missing_ok=True)


SMOKE_DECK = """\
units si
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
hard_particles yes
region box block -4e-6 8e-6 -3e-6 3e-6 -3e-6 3e-6 units box
create_box 1 box
neighbor 2e-7 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 3.2e9
fix m2 all property/global poissonsRatio peratomtype 0.3
fix m3 all property/global dissipativeConstant peratomtypepair 1 2.53e-9
fix m4 all property/global surfaceTension scalar 0.0728
fix m5 all property/global contactAngle peratomtype 27.5
fix m6 all property/global liquidBridgeVolume scalar 1e-19
fix m7 all property/global coefficientFriction peratomtypepair 1 0.0
pair_style gran model hertz/brilliantov tangential no_history cohesion bagheri preformGap 1e-6
pair_coeff * *
timestep 1e-10
create_atoms 1 single 0 0 0 units box
create_atoms 1 single 2.3e-6 0 0 units box
set atom * diameter 2e-6 density 1050
fix integr all nve/sphere
variable f equal fx[2]
thermo_style custom step atoms
run 1
print "force ${f}"
"""


def smoke(exe, work, log, env):
    """Run a two-sphere deck on the new models: they must be found, on the whitelisted
    (fast) path, and the bridge must pull (a negative x force on sphere 2)."""
    work.mkdir()
    (work / "in.smoke").write_text(SMOKE_DECK)
    run([exe, "-echo", "none", "-screen", "none", "-log", "log.smoke", "-in", "in.smoke"],
        "smoke test", log, work, env)
    text = (work / "log.smoke").read_text(errors="replace")
    log.write(text)
    if "not located in any whitelist" in text:
        raise BuildError("smoke test", "the model combination is not whitelisted")
    m = re.search(r"^force (\S+)", text, re.M)
    if not m or not float(m.group(1)) < 0:
        raise BuildError("smoke test", f"no attractive bridge force ({m.group(1) if m else 'none'})")
    shutil.rmtree(work)


def prune(cache):
    """Remove every cached build but the current one; the names removed."""
    keep = build_dir(cache).name
    gone = []
    for path in sorted(Path(cache).glob("liggghts-*")):
        if path.is_dir() and path.name != keep:
            shutil.rmtree(path, ignore_errors=True)
            gone.append(path.name)
    return gone


def _interrupt(signum, _frame):
    raise Interrupted(signum)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="/usr/bin/python3 liggghts/build.py",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--cache", metavar="DIR", help="cache directory (default: $CASCADE_CACHE, "
                    "else $XDG_CACHE_HOME/cascade-chain, else ~/.cache/cascade-chain)")
    ap.add_argument("--jobs", metavar="N", default=str(os.cpu_count() or 1),
                    help="parallel compile jobs (default: the number of cores)")
    ap.add_argument("--check", action="store_true",
                    help="do not build: print the binary and exit 0 if it is built, else exit 1")
    ap.add_argument("--prune", action="store_true",
                    help="remove the cached builds of other inputs (not ccache)")
    ap.add_argument("--hash", action="store_true", help="print the inputs' hash and exit")
    ap.add_argument("--quiet", action="store_true", help="no progress output")
    args = ap.parse_args(argv)
    try:
        jobs = int(args.jobs)
        if jobs < 1:
            raise ValueError
    except ValueError:
        print(f"error: --jobs: {args.jobs!r} is not a positive integer (valid: 1, 2, ...)",
              file=sys.stderr)
        return 2
    cache = Path(args.cache).expanduser() if args.cache else cache_root()
    if args.hash:
        print(inputs_hash())
        return 0
    if args.check:
        exe = binary(cache)
        if exe is None:
            print(f"liggghts: not built ({build_dir(cache).name}; make liggghts-bagheri)",
                  file=sys.stderr)
            return 1
        print(exe)
        return 0
    if args.prune:
        for name in prune(cache):
            print(f"removed {cache / name}")
        return 0
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _interrupt)
    t0 = time.monotonic()
    try:
        exe, built = build(cache, jobs, args.quiet)
    except BuildError as exc:
        print(f"error: liggghts-build: {exc.step}: {exc.what}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"error: liggghts-build: {exc.filename or 'cache'}: {exc.strerror or exc}",
              file=sys.stderr)
        return 1
    except Interrupted as exc:
        print(f"interrupted ({exc}): no build kept", file=sys.stderr)
        return 128 + exc.signum
    if not args.quiet:
        what = f"built in {time.monotonic() - t0:.0f} s" if built else "up to date"
        print(f"liggghts: {what}: {exe}", file=sys.stderr)
    print(exe)
    return 0


if __name__ == "__main__":
    sys.exit(main())
