"""Appendix C of the report: every number of the claims of section 1 with its source.

Section 1 shows two or three numbers per claim; this appendix lists all of them
(the paper's claims, the end-rule check and the threshold variants), each with
the file, column, rows and aggregation it is computed from.
"""
from . import sources as rs
from .document import Section, Table


def numbers_table(claims, caption):
    rows = []
    for c in claims:
        for q in c.quantities:
            rows.append([c.id, f"[{q.id}]", q.label, q.text(), rs.describe(q.source)])
    return Table(["claim", "id", "number", "value", "source: file (in the report directory), "
                  "column, rows, aggregation"], rows, caption)


def build(ctx):
    sec = Section("appendix", "Appendix C. Every number of the claims")
    claims = ctx.facts.get("claims", [])
    sec.p("Every number of section 1's claims, with the file (in the report directory), column, "
          "row filter and aggregation it comes from; claims.json holds the same sources and "
          "tests/test_report.py recomputes every value from the CSV files.")
    sec.add(numbers_table(claims, "The paper's claims C1–C5"))
    end = ctx.facts.get("end_rule")
    if end is not None:
        sec.add(numbers_table([end], "The end-rule check (section 1, the paper's rule against "
                              "the settled end)"))
    return sec
