"""The comparison report (postprocess/make_report.py builds it; docs/report.md).

build.py runs the section modules of its SECTIONS list in order, each with
build(ctx) -> Section; context.py is what they get, document.py what they
return and its HTML/Markdown rendering, claims.py and sources.py the traceable
numbers. postprocess/page_check.py checks the page in headless Chromium.
"""
