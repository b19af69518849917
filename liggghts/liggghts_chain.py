"""The cascade-crack chain on LIGGGHTS 3.8.0, converted to a run directory.

    /usr/bin/python3 liggghts/liggghts_chain.py [options of chain.py] [--liggghts-model MODEL]
                                                [--liggghts-ranks N]

MODEL: washino or easo (Debian's /usr/bin/liggghts with its own liquid-bridge
models, cgs units; engines "liggghts" and "liggghts-easo") or bagheri (the
project's models cohesion bagheri and normal hertz/brilliantov compiled into
LIGGGHTS by liggghts/build.py, SI units; engine "liggghts-bagheri"). The deck
is generated from the chain's parameters, LIGGGHTS runs it in a working
directory inside the run's hidden temporary directory, driven chunk by chunk
through its standard input, and its per-step dumps are converted into this
project's run directory (events.csv, snapshots.csv.gz, final.csv,
summary.json with the schema of every engine). docs/liggghts.md explains
the decks, the conventions and what differs from the paper's model.
Exit status: 0 done, 1 LIGGGHTS missing or output failed, 2 bad input (one
line on stderr, nothing written), 3 LIGGGHTS failed, timed out or a
numerical guard stopped the run (no run directory), 128 + N on signal N.
"""
import os
import shutil
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

import numpy as np  # noqa: E402

from errors import NumericalError, ParameterError  # noqa: E402
from model import command, engines, options, outcome, provenance, rundir  # noqa: E402

from liggghts import bagheri, build, deck, dumps, laws, record  # noqa: E402
from liggghts.convert import BagheriConverter, Converter, lost_atoms_message  # noqa: E402
from liggghts.process import (CHUNK_TIMEOUT, SETUP_TIMEOUT, Liggghts, LiggghtsError,  # noqa: E402
                              LostAtoms)

LIGGGHTS = record.LIGGGHTS    # Debian's binary, for LIGGGHTS's own models
SCRIPT = "liggghts/liggghts_chain.py"
PROG = f"/usr/bin/python3 {SCRIPT}"
DESCRIPTION = ("The cascade-crack chain run by LIGGGHTS 3.8.0 and converted into a run "
               "directory. --liggghts-model washino or easo: LIGGGHTS's own models (pair gran, "
               "model hertz, cgs units; --capillary must be rabinovich and --rupture lian, "
               "both the defaults then; bridges always re-form). --liggghts-model bagheri: the "
               "project's models compiled into LIGGGHTS (cohesion bagheri, model "
               "hertz/brilliantov, SI units; make liggghts-bagheri builds it), the options of "
               "chain.py with --capillary bagheri|willett-analytic|rabinovich and --rupture "
               "willett|lian, and --liggghts-ranks N (MPI ranks, mpirun -np N; default 1).")
MODELS = laws.MODELS + (bagheri.MODEL,)
ENGINE_OF = {"washino": "liggghts", "easo": "liggghts-easo", bagheri.MODEL: bagheri.ENGINE}
LINES_PER_CHUNK = 200_000     # dumped atom lines per chunk of steps
RANKS = "--liggghts-ranks"    # not a chain option: how a bagheri run is spread over MPI ranks


# --- input ----------------------------------------------------------------------------------

def split_ranks(argv):
    """(ranks or None if not given, the other arguments); ParameterError for a bad value."""
    argv = [str(a) for a in argv]
    ranks, rest, i = None, [], 0
    while i < len(argv):
        a = argv[i]
        if a == RANKS or a.startswith(RANKS + "="):
            if "=" in a:
                text = a.split("=", 1)[1]
            elif i + 1 < len(argv) and not argv[i + 1].startswith("--"):
                text = argv[i + 1]
                i += 1
            else:
                raise ParameterError(RANKS, "needs a value", "1, 2, ...")
            try:
                ranks = int(text)
            except ValueError:
                raise ParameterError(RANKS, f"{text!r} is not an integer", "1, 2, ...") from None
        else:
            rest.append(a)
        i += 1
    return ranks, rest


def check_ranks(params, output, model, ranks):
    """ParameterError if the ranks (None: not given) do not fit the model; the ranks to use."""
    if model != bagheri.MODEL:
        if ranks is not None:
            raise ParameterError(RANKS, f"{model} runs on one processor (its chain deck is "
                                 "serial)", "no --liggghts-ranks, or --liggghts-model bagheri")
        return 1
    ranks = 1 if ranks is None else ranks
    bagheri.check(params, output, ranks)
    return ranks


def parse(argv, environ=os.environ):
    """(ChainParams, OutputOptions, model, ranks) of a LIGGGHTS command line; ParameterError
    for bad input. What each model can run is its engine record's (model/engines.py);
    bagheri.check adds what a record cannot say (the ranks, LIGGGHTS's Poisson range)."""
    ranks, rest = split_ranks(argv)
    params, output, engine = options.parse_args(rest, PROG, DESCRIPTION, environ,
                                                family=engines.family(SCRIPT))
    model = engine.selector[1]
    return params, output, model, check_ranks(params, output, model, ranks)


def prepare(params, derived, output, model, ranks=1):
    """The Setup of a run (laws.Setup or bagheri.Setup)."""
    if model == bagheri.MODEL:
        return bagheri.prepare(params, derived, output, ranks)
    return laws.prepare(params, derived, output, model)


# --- the run --------------------------------------------------------------------------------

def chunk_steps(n):
    return int(min(20_000, max(200, LINES_PER_CHUNK // n)))


def run_chain(params, setup, writer, snapshot_every, work, binary):
    """Run the chain in LIGGGHTS chunk by chunk, converting as it goes; (converter, info).

    LIGGGHTS computes chunk k + 1 while chunk k's dumps are read and converted;
    it is stopped as soon as the converter finds the end of the run.
    """
    ours = setup.model == bagheri.MODEL
    if ours:
        conv = BagheriConverter(params, setup, writer, snapshot_every)
        text = deck.bagheri_chain_deck(setup, params)
    else:
        conv = Converter(params, setup, writer, snapshot_every)
        text = deck.chain_deck(setup, params)
    work = Path(work)
    work.mkdir(parents=True, exist_ok=True)
    (work / "in.chain").write_text(text)
    lg = Liggghts(work, binary, getattr(setup, "ranks", 1))
    size = chunk_steps(params.n)
    spans = []  # (first step, steps) of each chunk submitted
    try:
        # a new log: LIGGGHTS closes the first, whose head has the version
        lg.send("include in.chain\nlog log.run\n", SETUP_TIMEOUT, "setup")
        version, banner = lg.version(), lg.banner()
        if ours:  # start where YADE's leapfrog starts (deck.start_velocities)
            lg.send(deck.bagheri_start_commands(), SETUP_TIMEOUT, "forces at t = 0")
            fx = dumps.read_atoms(work / "f0.txt", params.n)[3][0]
            kick = deck.start_velocities(fx, setup.derived.mass, setup.dt)
            if kick:
                lg.send(kick, SETUP_TIMEOUT, "velocities at t = 0")

        def submit():
            first = spans[-1][0] + spans[-1][1] if spans else 0
            steps = min(size, setup.k_max - first)
            k = len(spans)
            spans.append((first, steps))
            commands = (deck.bagheri_chunk_commands(k, steps) if ours else
                        deck.chunk_commands(k, steps, forces=k == 0))
            return lg.submit(commands, f"steps {first}+")

        marks = [submit()]
        k = 0
        while conv.end is None:
            first, steps = spans[k]
            lost_error = None
            try:
                lg.wait(marks[k], CHUNK_TIMEOUT, f"steps {first} to {first + steps}")
            except LostAtoms as exc:  # the dumps of the chunk show where
                lost_error = exc
            if lost_error is None and first + steps < setup.k_max:
                marks.append(submit())  # LIGGGHTS goes on while this chunk is converted
            a_file, p_file = work / f"a_{k}.txt", work / f"p_{k}.txt"
            try:
                steps_a, X, V, FA, lost = dumps.read_atoms(a_file, params.n)
                pr = dumps.read_pairs(p_file, 5 if ours else 3)
            except (OSError, LiggghtsError):
                if lost_error is not None:
                    raise NumericalError(f"steps {first} to {first + steps}: LIGGGHTS lost atoms "
                                         "(they left the box): the time step is too large for "
                                         "this impact or the spheres are too soft") from None
                raise
            a_file.unlink()
            p_file.unlink()
            m = steps_a.size
            if not np.array_equal(steps_a, pr[0][:m]):
                raise LiggghtsError("atom and pair dumps of different steps")
            counts = pr[1][:m]
            table = pr[2][:int(counts.sum())]
            if ours:
                conv.feed(steps_a, X, V, FA, counts, table)
            else:
                conv.feed(steps_a, X, V, FA, counts, table[:, 0].astype(np.int64),
                          table[:, 1].astype(np.int64), table[:, 2])
            if conv.end is None and (lost is not None or lost_error is not None):
                step = lost.step if lost is not None else first + steps
                raise NumericalError(lost_atoms_message(step, setup.dt))
            k += 1
            if conv.end is None and first + steps >= setup.k_max:
                raise LiggghtsError(f"no end by step {first + steps} (t_max)")
    finally:
        lg.close()
    return conv, {"deck": text, "chunks": k, "chunk_steps": size, "version": version,
                  "banner": banner, "binary": str(binary),
                  "wall_s": time.perf_counter() - lg.started}


# --- output ---------------------------------------------------------------------------------

def _missing(setup):
    """The error line when the binary a run needs is missing, else None."""
    if setup.model == bagheri.MODEL:
        if setup.binary is None:
            return (f"error: liggghts: the project's LIGGGHTS build {setup.build_hash} is not "
                    "built (valid: make liggghts-bagheri)")
        if setup.ranks > 1 and shutil.which("mpirun") is None:
            return ("error: --liggghts-ranks: mpirun is not installed (valid: 1, or apt-get "
                    "install openmpi-bin)")
        return None
    if not os.access(LIGGGHTS, os.X_OK):
        return (f"error: liggghts: {LIGGGHTS} is not installed (valid: Debian's liggghts, "
                "apt-get install liggghts)")
    return None


def header_line(setup):
    d = setup.derived
    if setup.model == bagheri.MODEL:
        return command.header(d, f"LIGGGHTS with the project's models (build "
                                 f"{setup.build_hash}), {setup.ranks} MPI rank"
                                 f"{'s' if setup.ranks > 1 else ''}")
    return command.header(d, f"LIGGGHTS {laws.COHESION[setup.model]}, restitution "
                             f"{setup.restitution:.6g} (at {d.v_ref:.4g} m/s), contactAngle "
                             f"{setup.theta_entered_deg:.6g} deg entered")


def start(params, derived, output, out, setup):
    """Run the chain in LIGGGHTS and write the run directory; the exit status."""
    missing = _missing(setup)
    if missing:
        print(missing, file=sys.stderr)
        return 1
    ours = setup.model == bagheri.MODEL
    binary = setup.binary if ours else LIGGGHTS
    print(header_line(setup), flush=True)
    draw = command.drawer(output)
    t0 = time.perf_counter()
    with rundir.RunWriter(out, output.snapshot_format) as writer:
        work = writer.tmp / "liggghts"
        try:
            conv, info = run_chain(params, setup, writer, output.snapshot_every, work, binary)
        except LiggghtsError as exc:
            print(f"error: liggghts: {exc}; nothing written", file=sys.stderr)
            return 3
        except NumericalError as exc:
            print(f"error: numerical: {exc}; nothing written", file=sys.stderr)
            return 3
        shutil.rmtree(work, ignore_errors=True)
        if ours:
            versions = provenance.versions(liggghts=info.get("banner"),
                                           liggghts_build=setup.build_hash)
            notes = record.bagheri_notes(params, setup, conv, info)
            extra = {"liggghts": record.bagheri_info(params, setup, conv, info,
                                                     build.manifest())}
        else:
            versions = provenance.versions(liggghts=info.get("version"))
            notes = record.stock_notes(params, setup, conv, info)
            extra = record.stock_summary_extra(params, setup, conv, info)
        summary = outcome.finalize(writer, params, setup.derived, ENGINE_OF[setup.model],
                                   conv.result(time.perf_counter() - t0), versions, draw,
                                   notes=notes, extra=extra)
    print(outcome.describe(summary, out))
    return 0


def main(argv):
    """--liggghts-model picks the engine (model/engines.py): washino, easo or bagheri."""
    for stream in (sys.stdout, sys.stderr):  # an ASCII-only terminal gets "?" for "±"
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="replace")
    try:
        ranks, rest = split_ranks(argv)
    except ParameterError as exc:
        options.fail(exc)
        return 2

    def _prepare(params, derived, output, engine):
        model = engine.selector[1]
        return prepare(params, derived, output, model,
                       check_ranks(params, output, model, ranks))

    return command.main(rest, PROG, DESCRIPTION, {name: start for name in ENGINE_OF.values()},
                        prepare=_prepare)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
