"""Check the report page in headless Chromium (page_check.py).

    /usr/bin/python3 postprocess/check_report.py [--page report/index.html]
        [--screenshot report/screenshot.png] [--timeout 60]

Exit status 0 if every check passes, 1 otherwise (the failures are printed),
2 if Chromium cannot be started.
"""
import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # bootstrap: layout.py
import layout  # noqa: E402,F401  (puts the project's folders on sys.path)

from postprocess import page_check as check  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(prog="postprocess/check_report.py",
                                 description="Load the report page in headless Chromium and "
                                             "check it (no console errors, self-contained, images "
                                             "decode, screenshot not blank).")
    ap.add_argument("--page", type=Path, default=layout.ROOT / "report" / "index.html",
                    help="the page (default: report/index.html)")
    ap.add_argument("--screenshot", type=Path, default=None,
                    help=f"where to save the {check.WIDTH} x {check.HEIGHT} screenshot "
                         "(default: screenshot.png next to the page)")
    ap.add_argument("--timeout", type=float, default=60, help="seconds to wait for Chromium")
    args = ap.parse_args(argv)
    shot = args.screenshot or args.page.with_name("screenshot.png")
    try:
        res = check.check_page(args.page, shot, args.timeout)
    except check.ChromiumError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    for p in res["problems"]:
        print(f"FAIL: {p}")
    if "images" in res:
        print(f"{args.page}: {res['images']} images, {len(res['sections'])} sections, "
              f"{res['page_height_px']} px tall; screenshot {shot}: "
              f"{100 * res['screenshot_nonwhite']:.1f} % non-white, "
              f"{res['screenshot_colours']} colours; "
              + ("OK" if res["ok"] else f"{len(res['problems'])} problems"))
    return 0 if res["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
