"""postprocess/extract.py rebuilds the outcome from raw files; it must equal summary.json."""
import json

import pytest

from postprocess import extract
from conftest import PY, ROOT, fast_chain, chain_yade, run_cmd

FIELDS = ("n", "length", "n_broken", "broken_fraction", "fragment_lengths",
          "first_fragment_length", "ruptures", "front_time_by_eps", "front_velocity_by_eps")


@pytest.fixture(scope="module", params=["yade", "fast"])
def run_dir(request, tmp_path_factory):
    out = tmp_path_factory.mktemp("extract") / request.param
    run = chain_yade if request.param == "yade" else fast_chain
    proc = run("--n", 14, "--alpha", 1.5, "--snapshot-every", 300, "--out", out)
    assert proc.returncode == 0, proc.stderr
    return out


def test_recompute_equals_summary(run_dir):
    summary = json.loads((run_dir / "summary.json").read_text())
    again = extract.recompute(run_dir)
    for key in FIELDS:
        assert again[key] == summary[key], key
    assert again["fragments_match_final_csv"]
    assert summary["n_broken"] >= 2  # a real cascade, not just the cut


def test_reform_bookkeeping(tmp_path):
    """With --reform-bridges the broken set follows cut/rupture/reform events in order."""
    out = tmp_path / "reform"
    proc = fast_chain("--n", 16, "--alpha", 1.2, "--reform-bridges", "--out", out)
    assert proc.returncode == 0, proc.stderr
    summary = json.loads((out / "summary.json").read_text())
    again = extract.recompute(out)
    assert summary["n_reformed"] > 0
    for key in ("n_broken", "fragment_lengths", "first_fragment_length", "front_velocity_by_eps"):
        assert again[key] == summary[key]
    assert again["fragments_match_final_csv"]


def test_cli(run_dir, tmp_path):
    proc = run_cmd([PY, str(ROOT / "postprocess" / "extract.py"), str(run_dir), "--csv",
                    str(tmp_path / "x.csv")])
    assert proc.returncode == 0, proc.stderr
    text = (tmp_path / "x.csv").read_text()
    assert "front_velocity_eps_1e-16" in text.splitlines()[0]
    bad = run_cmd([PY, str(ROOT / "postprocess" / "extract.py"), str(tmp_path)])
    assert bad.returncode == 2
    assert bad.stderr.startswith("error: RUN_DIR:") and bad.stderr.count("\n") == 1
