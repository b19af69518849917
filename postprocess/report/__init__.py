"""The comparison report (postprocess/make_report.py builds it; docs/report.md).

build.py runs the sections in order, each a module with build(ctx) -> Section:
paper (1), models (2), native (3), engines (4), numerics (5), contact (6),
provenance (7). context.py is what they get, document.py what they return and
its HTML/Markdown rendering, claims.py and sources.py the traceable numbers,
check.py the headless-Chromium check of the page.
"""
