"""Run yade-scripts/chain.py in YADE's GUI with a driver: the GUI tests' harness.

    CHAIN_GUI_SHOTS=/tmp/shots yade tests/yade_checks/gui_run.py --n 16 --alpha 1.5 ...

Registers the driver tests/yade_checks/gui_snapshot.py (or the file $CHAIN_GUI_DRIVER
names) as a gui.ON_START hook, run once the run has started with `chain` (the
gui.Session) in its globals, then runs chain.py with the options given. A driver
that raises ends the process with status 4 (a test must not hang on a broken
driver).
"""
import inspect
import os
import runpy
import sys
import traceback
from pathlib import Path

HERE = Path(inspect.currentframe().f_code.co_filename).resolve().parent
sys.path.insert(0, str(HERE))
import _common  # noqa: E402,F401  (bootstrap: the project's import roots)

import gui  # noqa: E402

CHAIN = HERE.parents[1] / "yade-scripts" / "chain.py"
DRIVER = Path(os.environ.get("CHAIN_GUI_DRIVER", HERE / "gui_snapshot.py"))


def drive(session):
    try:
        runpy.run_path(str(DRIVER), init_globals={gui.NAME: session}, run_name="__chain_gui__")
    except SystemExit:
        raise
    except BaseException:
        traceback.print_exc()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(4)


gui.ON_START.append(drive)
# not as __main__: YADE writes the engines' labels into __main__
status = runpy.run_path(str(CHAIN), run_name="chain")["main"](sys.argv[1:])
if status is not None:
    sys.exit(status)
