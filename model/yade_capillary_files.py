"""Write a set of YADE capillary files (M(r=1) ... M(r=10) and README.txt) into a directory.

    /usr/bin/python3 model/yade_capillary_files.py --theta-deg 27.5 [--out DIR] [options]
    make yade-capillary-files THETA=27.5 [DIR=...]

The tables come from contact-laws/capillary_files.py (exact Young-Laplace
bridges for any contact angle, the ten radius ratios YADE loads); this module
puts them on disk: the whole directory is written as a hidden sibling and
renamed into place when complete, so a directory with the final name is
always whole. It may create a new directory, fill an empty one, or replace a
directory of capillary files (nothing else). The same inputs on the same code
give the same bytes. Exit status: 0 written, 1 the disk failed, 2 bad input
(one line `error: <option>: <what> (valid: ...)`, nothing written), 128 + N
interrupted by signal N (nothing written).
"""
import argparse
import math
import os
import shutil
import signal
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402  (puts the project's folders on sys.path)

import capillary_files as cf  # noqa: E402
from errors import ParameterError  # noqa: E402
from model import provenance, rundir  # noqa: E402

PROG = "model/yade_capillary_files.py"
README = "README.txt"
ENTRIES = frozenset([cf.file_name(r) for r in cf.RATIOS] + [README])
# make passes its variables THETA and DIR in the environment (make_entry.py), as data
ENVIRONMENT = {"theta_deg": "THETA", "out": "DIR"}
MAKE_NAMES = {"theta_deg": "THETA", "out": "DIR"}
DEFAULT_GRID = cf.Grid()


def default_out(theta_deg):
    """runs/yade-capillary-files/theta-<deg>: the directory of `make yade-capillary-files`."""
    return layout.RUNS / "yade-capillary-files" / f"theta-{theta_deg:g}"


def is_capillary_directory(path):
    """True for a directory holding capillary files written here and nothing else."""
    try:
        names = {e.name for e in Path(path).iterdir()}
    except OSError:
        return False
    return README in names and names <= ENTRIES


def parse_theta(text, option="--theta-deg"):
    """The contact angle in degrees from its text (ParameterError unless 0 <= deg < 90)."""
    valid = "a number of degrees, 0 <= theta < 90"
    try:
        value = float(str(text).strip())
    except ValueError:
        raise ParameterError(option, f"not a number: {text!r}", valid) from None
    if not (math.isfinite(value) and 0 <= value < 90):
        raise ParameterError(option, f"got {text!r}", valid)
    return value


def check_target(out, option="--out"):
    """ParameterError if the file set may not be written to `out`."""
    if not str(out).strip():
        raise ParameterError(option, "empty", "a directory")
    problem = rundir.target_problem(str(out), replaceable=is_capillary_directory,
                                    kind="directory of capillary files")
    if problem is not None:
        raise ParameterError(option, problem, "a new or empty directory, or one of capillary "
                             "files, which is replaced")


def versions():
    import numpy
    import scipy
    return {"generator": cf.generator_version(), "project": provenance.project_version(),
            "numpy": numpy.__version__, "scipy": scipy.__version__}


def build(theta_deg, grid=DEFAULT_GRID, samples=1000, progress=None):
    """(tables, texts {name: text}, errors {ratio: interpolation_error}) for one angle."""
    theta = math.radians(theta_deg)
    tables, texts, errors = [], {}, {}
    for ratio in cf.RATIOS:
        if progress is not None:
            progress(f"M(r={ratio})")
        t = cf.build_table(ratio, theta, grid)
        tables.append(t)
        texts[cf.file_name(ratio)] = cf.render(t)
        if samples:
            errors[ratio] = cf.interpolation_error(t, theta, samples=samples)
    return tables, texts, errors


def write_directory(out, files):
    """Write {name: text} as the directory `out`: a hidden sibling, fsync'ed, renamed
    onto `out` (an empty directory or a capillary-file directory there is replaced)."""
    out = Path(os.path.abspath(out))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.parent / rundir.temp_name(out.name)
    old = None
    try:
        tmp.mkdir()
        for name, text in files.items():
            path = tmp / name
            with open(path, "w", encoding="ascii", newline="\n") as f:
                f.write(text)
                f.flush()
                os.fsync(f.fileno())
        rundir._fsync_path(tmp)
        if out.exists() or out.is_symlink():
            if out.is_symlink() or not (is_capillary_directory(out) or not any(out.iterdir())):
                raise FileExistsError(f"{out} exists and holds other files")
            old = out.parent / rundir.temp_name(out.name, "old")
            os.rename(out, old)
        os.rename(tmp, out)
        rundir._fsync_path(out.parent)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    return out


def write(out, theta_deg, grid=DEFAULT_GRID, samples=1000, progress=None, command=None):
    """Build the ten files for theta_deg (degrees) on `grid`, measure YADE's
    interpolation error on `samples` cells per file, write them and README.txt into
    `out`; returns (out, tables, errors)."""
    tables, texts, errors = build(theta_deg, grid, samples, progress)
    texts[README] = cf.readme(tables, math.radians(theta_deg), texts, errors, versions(),
                              command)
    return write_directory(out, texts), tables, errors


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        raise ParameterError("command line", message, "see --help")


def parser():
    p = _Parser(prog=PROG, description="Write YADE capillary files M(r=1) ... M(r=10) and "
                "README.txt for one contact angle (exact Young-Laplace bridges).")
    p.add_argument("--theta-deg", metavar="DEG", help="contact angle in degrees (0 <= theta < 90)")
    p.add_argument("--out", metavar="DIR", help="the directory to write (new, empty, or one of "
                   "capillary files, which is replaced; default "
                   "runs/yade-capillary-files/theta-<DEG>)")
    p.add_argument("--distances", metavar="N", default=str(DEFAULT_GRID.distances),
                   help="uniform gap nodes per file, besides the stability limits of the "
                   f"suction nodes (default {DEFAULT_GRID.distances})")
    p.add_argument("--suctions", metavar="N", default=str(DEFAULT_GRID.suctions),
                   help=f"positive suction nodes per file, geometric (default "
                   f"{DEFAULT_GRID.suctions})")
    p.add_argument("--u-min", metavar="U", default=repr(DEFAULT_GRID.u_min),
                   help="smallest positive dimensionless suction u* = suction R2/gamma "
                   f"(default {DEFAULT_GRID.u_min:g})")
    fill = DEFAULT_GRID.min_filling_deg
    p.add_argument("--min-filling-deg", metavar="DEG", default=repr(fill),
                   help="largest suction: the one at which the bridge between touching spheres "
                   f"has this mean filling angle in degrees (default {fill:g}, as YADE's files)")
    p.add_argument("--samples", metavar="N", default="1000",
                   help="cells per file at which YADE's interpolation error is measured "
                   "(default 1000; 0: not measured)")
    p.add_argument("--from-environment", action="store_true",
                   help="read the angle and the directory from $THETA and $DIR (what "
                   "make yade-capillary-files does)")
    return p


def _int(option, text, lo, hi):
    try:
        value = int(str(text), 10)
    except ValueError:
        raise ParameterError(option, f"not an integer: {text!r}", f"{lo} .. {hi}") from None
    if not lo <= value <= hi:
        raise ParameterError(option, f"got {text!r}", f"{lo} .. {hi}")
    return value


def _float(option, text, ok, valid):
    try:
        value = float(str(text))
    except ValueError:
        raise ParameterError(option, f"not a number: {text!r}", valid) from None
    if not (math.isfinite(value) and ok(value)):
        raise ParameterError(option, f"got {text!r}", valid)
    return value


def parse(argv, environ=os.environ):
    """(theta_deg, out, grid, samples) from a command line; ParameterError if bad."""
    args = parser().parse_args(argv)
    names = {"theta_deg": "--theta-deg", "out": "--out"}
    values = {"theta_deg": args.theta_deg, "out": args.out}
    if args.from_environment:
        for key, var in ENVIRONMENT.items():
            if values[key] is None and environ.get(var, "") != "":
                values[key], names[key] = environ[var], MAKE_NAMES[key]
    if values["theta_deg"] is None:
        raise ParameterError(names["theta_deg"] if not args.from_environment else "THETA",
                             "not given", "a contact angle in degrees, 0 <= theta < 90")
    theta = parse_theta(values["theta_deg"], names["theta_deg"])
    out = values["out"] if values["out"] is not None else str(default_out(theta))
    grid = cf.Grid(distances=_int("--distances", args.distances, 3, 5000),
                   suctions=_int("--suctions", args.suctions, 2, 5000),
                   u_min=_float("--u-min", args.u_min, lambda x: 0 < x < 1e3,
                                "0 < u* < 1000"),
                   min_filling_deg=_float("--min-filling-deg", args.min_filling_deg,
                                          lambda x: 0.05 <= x <= 20, "0.05 .. 20 degrees"))
    samples = _int("--samples", args.samples, 0, 1000000)
    try:   # the top of the suction range exists for this angle (not so near 90 deg)
        cf.largest_suction(1.0, math.radians(theta), grid.min_filling_deg)
    except ParameterError as exc:
        raise ParameterError(names["theta_deg"], f"{theta!r} deg: {exc.problem}",
                             "a smaller angle (88 deg works), or a smaller --min-filling-deg") \
            from None
    check_target(out, names["out"])
    return theta, out, grid, samples


def _terminate(signum, _frame):
    raise KeyboardInterrupt(signum)


def main(argv, environ=os.environ):
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _terminate)
    try:
        theta, out, grid, samples = parse(argv, environ)
    except ParameterError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    try:
        from tqdm import tqdm
        bar = tqdm(total=len(cf.RATIOS), unit="file", desc="capillary files", file=sys.stderr,
                   ascii=True)
        seen = []

        def progress(name):
            if seen:
                bar.update(1)
            seen.append(name)
            bar.set_postfix_str(name)
        try:
            command = (f"{PROG} --theta-deg {theta!r} --distances {grid.distances} --suctions "
                       f"{grid.suctions} --u-min {grid.u_min!r} --min-filling-deg "
                       f"{grid.min_filling_deg!r} --samples {samples}")
            path, tables, errors = write(out, theta, grid, samples, progress, command)
            bar.update(1)
        finally:
            bar.close()
    except KeyboardInterrupt as exc:
        signum = exc.args[0] if exc.args and isinstance(exc.args[0], int) else signal.SIGINT
        print(f"interrupted ({signal.Signals(signum).name}): nothing written", file=sys.stderr)
        return 128 + int(signum)
    except OSError as exc:
        print(f"error: --out: cannot write {out}: {exc.strerror or exc}; nothing written",
              file=sys.stderr)
        return 1
    for t in tables:
        e = errors.get(t.ratio, {})
        print(f"{cf.file_name(t.ratio)}: {t.rows()} rows, {len(t.blocks)} gaps up to D* = "
              f"{t.info['D_max']:.6g}, suctions up to u* = {t.info['u_max']:.6g}"
              + (f"; YADE's interpolation error max |dF|/F = {e['max_rel_err_F']:.2g} "
                 f"(rms {e['rms_rel_err_F']:.2g})" if e else ""))
    print(f"written: {path} (README.txt: parameters, versions, errors)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
