"""The report as data (sections of blocks) and its two renderings: HTML and Markdown.

Text uses **bold**, *italic* and `code` in both; everything else is escaped in
HTML. The page is self-contained (inline CSS, images as data: URIs, no
scripts); the Markdown refers to the PNGs next to it by file name.
"""
import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class Paragraph:
    text: str


@dataclass
class Items:
    items: list


@dataclass
class Code:
    text: str


@dataclass
class Table:
    header: list
    rows: list
    caption: str = ""


@dataclass
class Figure:
    path: Path           # PNG file (in the report directory)
    caption: str
    alt: str = ""


@dataclass
class Movie:
    path: Path           # MP4 file (in the report directory), embedded in the page
    caption: str


@dataclass
class Section:
    """What every section module's build(ctx) returns: its blocks, and the claims
    (report.claims.Claim lists by claims.json key) it adds to claims.json."""
    id: str
    title: str
    blocks: list = field(default_factory=list)
    claims: dict = field(default_factory=dict)

    def add(self, *blocks):
        self.blocks.extend(blocks)
        return self

    def p(self, text):
        return self.add(Paragraph(text))


# --- inline markup ---------------------------------------------------------------------------

_INLINE = re.compile(r"(\*\*.+?\*\*|`[^`]+`|\*[^*\s][^*]*?\*)")


def inline_html(text):
    """**bold**, *italic*, `code` to HTML; all other text escaped."""
    out = []
    for part in _INLINE.split(str(text)):
        if part.startswith("**") and part.endswith("**") and len(part) > 4:
            out.append(f"<strong>{html.escape(part[2:-2])}</strong>")
        elif part.startswith("`") and part.endswith("`") and len(part) > 2:
            out.append(f"<code>{html.escape(part[1:-1])}</code>")
        elif part.startswith("*") and part.endswith("*") and len(part) > 2:
            out.append(f"<em>{html.escape(part[1:-1])}</em>")
        else:
            out.append(html.escape(part))
    return "".join(out)


def inline_md(text):
    """Markdown keeps the markup; table cells must not contain '|' or newlines."""
    return str(text)


def _md_cell(text):
    return inline_md(text).replace("|", "\\|").replace("\n", "<br>")


# --- HTML ------------------------------------------------------------------------------------

CSS = """
body{font-family:"DejaVu Sans",Arial,Helvetica,sans-serif;max-width:1180px;margin:2em auto;
padding:0 1.2em;color:#1a1a1a;line-height:1.45;font-size:16px;background:#fff}
h1{font-size:1.8em;border-bottom:2px solid #335;padding-bottom:.2em}
h2{font-size:1.4em;margin-top:2em;border-bottom:1px solid #99a;padding-bottom:.15em}
table{border-collapse:collapse;margin:.8em 0 1.2em 0;font-size:14px}
th,td{border:1px solid #bbc;padding:.25em .5em;vertical-align:top;text-align:left}
th{background:#eef0f6}
caption{caption-side:top;text-align:left;font-weight:bold;padding:.3em 0}
figure{margin:1em 0 1.6em 0}
figure img{max-width:100%;height:auto;border:1px solid #ddd}
figcaption{font-size:14px;color:#333;margin-top:.3em}
code,pre{font-family:"DejaVu Sans Mono",monospace;font-size:13.5px;background:#f4f4f8}
pre{padding:.6em;overflow-x:auto;white-space:pre-wrap}
nav ul{columns:2;list-style:none;padding-left:1em}
.verdict-holds{background:#dff3df}.verdict-partly{background:#fdf3d0}
.verdict-does-not-hold{background:#f8dcdc}.verdict-not-testable{background:#eee}
"""


def data_uri(path, mime="image/png"):
    """A file (PNG by default) as a data: URI (base64)."""
    data = Path(path).read_bytes()
    return f"data:{mime};base64," + base64.b64encode(data).decode("ascii")


def _cell_html(text):
    cls = ""
    t = str(text)
    for v in ("holds", "partly", "does not hold", "not testable"):
        if t.startswith(f"**{v}**"):
            cls = f' class="verdict-{v.replace(" ", "-")}"'
    return f"<td{cls}>{inline_html(t).replace(chr(10), '<br>')}</td>"


def block_html(b):
    if isinstance(b, Paragraph):
        return f"<p>{inline_html(b.text)}</p>"
    if isinstance(b, Items):
        return "<ul>" + "".join(f"<li>{inline_html(i)}</li>" for i in b.items) + "</ul>"
    if isinstance(b, Code):
        return f"<pre>{html.escape(b.text)}</pre>"
    if isinstance(b, Table):
        head = "".join(f"<th>{inline_html(h)}</th>" for h in b.header)
        body = "".join("<tr>" + "".join(_cell_html(c) for c in row) + "</tr>" for row in b.rows)
        cap = f"<caption>{inline_html(b.caption)}</caption>" if b.caption else ""
        return f"<table>{cap}<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"
    if isinstance(b, Figure):
        alt = html.escape(b.alt or Path(b.path).stem, quote=True)
        return (f'<figure><img src="{data_uri(b.path)}" alt="{alt}">'
                f"<figcaption>{inline_html(b.caption)}</figcaption></figure>")
    if isinstance(b, Movie):
        return (f'<figure><video controls loop muted preload="metadata" '
                f'src="{data_uri(b.path, "video/mp4")}"></video>'
                f"<figcaption>{inline_html(b.caption)}</figcaption></figure>")
    raise TypeError(f"unknown block {b!r}")


def render_html(title, intro, sections):
    """The whole page as one HTML string."""
    nav = "".join(f'<li><a href="#{s.id}">{html.escape(s.title)}</a></li>' for s in sections)
    parts = [f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
             f"<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
             f"<title>{html.escape(title)}</title><style>{CSS}</style></head><body>",
             f"<h1>{html.escape(title)}</h1>"]
    parts += [block_html(b) for b in intro]
    parts.append(f"<nav><ul>{nav}</ul></nav>")
    for s in sections:
        parts.append(f'<section id="{s.id}"><h2>{html.escape(s.title)}</h2>')
        parts += [block_html(b) for b in s.blocks]
        parts.append("</section>")
    parts.append("</body></html>\n")
    return "\n".join(parts)


# --- Markdown --------------------------------------------------------------------------------

def block_md(b):
    if isinstance(b, Paragraph):
        return inline_md(b.text)
    if isinstance(b, Items):
        return "\n".join(f"- {inline_md(i)}" for i in b.items)
    if isinstance(b, Code):
        return "```\n" + b.text + "\n```"
    if isinstance(b, Table):
        lines = [f"**{b.caption}**", ""] if b.caption else []
        lines.append("| " + " | ".join(_md_cell(h) for h in b.header) + " |")
        lines.append("|" + "---|" * len(b.header))
        lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in b.rows]
        return "\n".join(lines)
    if isinstance(b, Figure):
        alt = (b.alt or Path(b.path).stem).replace("]", ")")
        return f"![{alt}]({Path(b.path).name})\n\n*{b.caption}*"
    if isinstance(b, Movie):
        return f"[the movie: {Path(b.path).name}]({Path(b.path).name})\n\n*{b.caption}*"
    raise TypeError(f"unknown block {b!r}")


def render_md(title, intro, sections):
    """The whole report as one Markdown string (images by file name)."""
    parts = [f"# {title}", ""]
    parts += [block_md(b) + "\n" for b in intro]
    parts += [f"- [{s.title}](#{s.id})" for s in sections] + [""]
    for s in sections:
        parts += [f'<a id="{s.id}"></a>', "", f"## {s.title}", ""]
        parts += [block_md(b) + "\n" for b in s.blocks]
    return "\n".join(parts)

