"""docs/model.md, the model document in the repository: numbered as SPEC.md (so every
"SPEC §N" reference can point to docs/model.md §N), its numbers are the code's."""
import math
import re

import pytest

import capillary
import front_linear
import hertz
import layout
from model import parameters

DOC = layout.ROOT / "docs" / "model.md"
SPEC = layout.ROOT.parent / "shared" / "SPEC.md"   # the issue giver's, outside the checkout
HEADING = re.compile(r"^## (\d+)\. (.+)$", re.M)
# "SPEC §7", "SPEC.md section 7", "SPEC.md, section 4", "SPEC.md sections 2, 6, 7", "SPEC.md §5"
REFERENCE = re.compile(r"(?:SPEC(?:\.md)?|docs/model\.md),?\s+(?:§|sections?\s+)"
                       r"(\d+(?:(?:,\s*|\s+and\s+)\d+)*)")


def _sections(text):
    return {int(n): title for n, title in HEADING.findall(text)}


def test_model_doc_has_sections_1_to_10():
    assert sorted(_sections(DOC.read_text())) == list(range(1, 11))


def test_model_doc_is_numbered_as_spec():
    if not SPEC.is_file():
        pytest.skip(f"{SPEC} is not beside this checkout (the issue giver's document)")
    spec, ours = _sections(SPEC.read_text()), _sections(DOC.read_text())
    assert sorted(spec) == sorted(ours)
    for n in spec:   # same subject; SPEC's 9 says "this file", ours "the model"
        assert spec[n].replace("this file", "the model") == ours[n], n


def _tracked_texts():
    import subprocess
    files = subprocess.run(["git", "ls-files", "*.py", "*.md"], cwd=layout.ROOT,
                           capture_output=True, text=True, check=True).stdout.split()
    return {f: (layout.ROOT / f).read_text(encoding="utf-8") for f in files
            if (layout.ROOT / f).is_file()}


def test_every_spec_reference_names_a_section_of_the_model_doc():
    ours = _sections(DOC.read_text())
    bad = []
    for name, text in _tracked_texts().items():
        for m in REFERENCE.finditer(text):
            for n in re.findall(r"\d+", m.group(1)):
                if int(n) not in ours:
                    bad.append(f"{name}: {m.group(0)!r}")
    assert bad == []


def test_the_reference_pattern_finds_the_forms_in_use():
    found = [m.group(1) for m in REFERENCE.finditer(
        "SPEC §7; SPEC.md section 10, SPEC.md, section 4; SPEC.md sections 2, 6, 7 and "
        "SPEC.md §5; SPEC.md sections 7\nand 8; docs/model.md §3")]
    assert found == ["7", "10", "4", "2, 6, 7", "5", "7\nand 8", "3"]


def test_the_numbers_quoted_are_the_codes():
    text = DOC.read_text()
    p = parameters.ChainParams()
    d = parameters.derive(p)
    quoted = {"4.3982e-15 kg": d.mass, "6.0226e-7 m": d.S_r, "1.6577e6 N m^-3/2": d.rho,
              "4.0151e-7 m": d.S0, "3.0248e-7 N": d.contact_force, "9.4331e-8 N": d.F0,
              "8.7927e-14 J": d.work, "8.942 m/s": d.v_ref, "9.2556e-9 s": d.t_contact,
              "1.8511e-10 s": d.dt,
              "5.7555e-7 m": capillary.rupture_distance(p.volume, p.radius, d.theta, "lian"),
              "λ* = 2.39936": front_linear.LAMBDA_STAR,
              "3.2181": hertz.HERTZ_TIME_COEFF,
              "e(1 m/s) = 0.441": hertz.restitution(p.dissipation, 1.0, d.rho, d.m_eff),
              "e(v_ref = 8.94 m/s) = 0.3153": hertz.restitution(p.dissipation, d.v_ref, d.rho,
                                                                 d.m_eff)}
    for phrase, value in quoted.items():
        assert phrase in text, phrase
        shown = re.search(r"(\d+\.\d+)(?:e(-?\d+))?", phrase.split("=")[-1])
        number = float(shown.group(0))
        digits = len(shown.group(1).replace(".", "").lstrip("0"))
        assert math.isclose(number, value, rel_tol=0.6 * 10 ** (1 - digits)), (phrase, value)
    assert "1.49999973" in text and f"{d.alpha:.9g}" == "1.49999973"
