"""The report's building blocks and their two renderings, Markdown and self-contained HTML.

A report is a list of :class:`Block` (heading, paragraph, table, image, row of images, list,
verdict table, 3D view) rendered twice, so report.md and report.html always say the same thing.
Text may carry links: a paragraph, list item or table cell is a string or a tuple of strings
and :class:`Link`. Images lie in the output folder; the 3D view is HTML only (report.md shows
its static pictures instead).
"""

from __future__ import annotations

import html
import re
from dataclasses import dataclass

#: Verdict statuses, how Markdown shows them, and the HTML badge class.
STATUS = {"pass": ("PASS", "pass"), "fail": ("FAIL", "fail"), "caution": ("PASS, with a caution", "caution"),
          "not run": ("not run", "notrun")}


@dataclass(frozen=True)
class Link:
    href: str
    text: str


@dataclass(frozen=True)
class Status:
    """A verdict cell: one of :data:`STATUS`."""

    value: str

    def __post_init__(self):
        if self.value not in STATUS:
            raise ValueError(f"status {self.value!r}: one of {', '.join(STATUS)}")


@dataclass(frozen=True)
class Block:
    kind: str  # h1 h2 h3 p headline table img gallery ul ol viewer
    content: object


def fmt(v, digits: int = 4, none: str = "—") -> str:
    """A cell value as the report prints it (4 significant digits, yes/no, ``none`` for unknown)."""
    if v is None:
        return none
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{0.0 if v == 0 else v:.{digits}g}"
    return str(v)


def slug(text: str) -> str:
    return re.sub(r"[^a-z0-9]+", "-", text.lower()).strip("-")


def images(blocks: list[Block]) -> list[str]:
    """Every image file the blocks show (relative paths), in order."""
    out = []
    for b in blocks:
        if b.kind == "img":
            out.append(b.content[0])
        elif b.kind == "gallery":
            out += [src for src, _ in b.content]
        elif b.kind == "viewer":
            out += [src for src, _ in b.content["pictures"]]
    return out


def links(blocks: list[Block]) -> list[str]:
    """Every link target in the blocks' text."""
    found: list[str] = []

    def walk(x):
        if isinstance(x, Link):
            found.append(x.href)
        elif isinstance(x, (list, tuple)):
            for y in x:
                walk(y)

    for b in blocks:
        if b.kind in ("p", "ul", "ol"):
            walk(b.content)
        elif b.kind == "headline":
            walk(b.content[1])
        elif b.kind == "table":
            walk(b.content[1])
    return found


# ---- Markdown ----------------------------------------------------------------------------------


def _md_text(x) -> str:
    if isinstance(x, Link):
        return f"[{x.text}]({x.href})"
    if isinstance(x, Status):
        return f"**{STATUS[x.value][0]}**"
    if isinstance(x, tuple):
        return "".join(_md_text(y) for y in x)
    return fmt(x)


def _md_cell(x) -> str:
    return _md_text(x).replace("|", "\\|").replace("\n", " ")


def render_markdown(blocks: list[Block]) -> str:
    out: list[str] = []
    for b in blocks:
        if b.kind in ("h1", "h2", "h3"):
            out.append("#" * int(b.kind[1]) + " " + str(b.content))
        elif b.kind == "p":
            out.append(_md_text(b.content))
        elif b.kind == "headline":
            out.append("> " + _md_text(b.content[1]))
        elif b.kind == "table":
            head, rows = b.content
            out.append("| " + " | ".join(head) + " |")
            out.append("|" + "---|" * len(head))
            out += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
        elif b.kind == "img":
            src, alt = b.content
            out.append(f"![{alt}]({src})")
        elif b.kind in ("gallery", "viewer"):
            pictures = b.content if b.kind == "gallery" else b.content["pictures"]
            out.append("\n\n".join(f"![{alt}]({src})" for src, alt in pictures))
        elif b.kind in ("ul", "ol"):
            out += [(f"{i}. " if b.kind == "ol" else "- ") + _md_text(item)
                    for i, item in enumerate(b.content, start=1)]
        out.append("")
    return "\n".join(out)


# ---- HTML --------------------------------------------------------------------------------------

STYLE = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;max-width:72em;margin:1.5em auto;padding:0 1em;
line-height:1.45;color:#222}
h1{margin-bottom:0.2em}h2{border-bottom:1px solid #ddd;margin-top:1.8em}
nav{font-size:0.9em;margin:0.4em 0 1em;color:#555}nav a{margin-right:0.9em;white-space:nowrap}
table{border-collapse:collapse;margin:0.5em 0 1em}
td,th{border:1px solid #ccc;padding:0.25em 0.6em;text-align:left;vertical-align:top;font-size:0.92em}
th{background:#f2f2f2}
figure{margin:0.8em 0}figcaption{font-size:0.88em;color:#555}
img{max-width:100%;height:auto}
.gallery{display:flex;flex-wrap:wrap;gap:1em}.gallery figure{flex:0 1 calc(50% - 0.5em);min-width:20em;margin:0}
.badge{display:inline-block;padding:0.05em 0.55em;border-radius:0.8em;font-weight:600;white-space:nowrap}
.pass{background:#d8f0d8;color:#135c13}.fail{background:#f8d4d4;color:#8a1010}
.caution{background:#fbe9c6;color:#7a4b00}.notrun{background:#e6e6e6;color:#444}
.headline{font-size:1.12em;padding:0.6em 0.9em;border-left:5px solid #3a8a3a;background:#f3faf3}
.headline.fail{border-color:#b52020;background:#fdf1f1}
.viewer{border:1px solid #ccc;border-radius:4px;padding:0.5em;margin:0.6em 0 1em}
.viewer canvas{width:100%;height:28em;display:block;touch-action:none;cursor:grab;background:#f6f7f9}
.viewer button{margin:0.4em 0.4em 0 0;font-size:0.95em}.viewer button[aria-pressed=true]{font-weight:700;background:#dde8f6}
#cadgen-viewer-status{font-size:0.88em;color:#555;margin-left:0.4em}
"""


def _html_text(x) -> str:
    e = html.escape
    if isinstance(x, Link):
        return f'<a href="{e(x.href)}">{e(x.text)}</a>'
    if isinstance(x, Status):
        text, cls = STATUS[x.value]
        return f'<span class="badge {cls}">{e(text)}</span>'
    if isinstance(x, tuple):
        return "".join(_html_text(y) for y in x)
    return e(fmt(x))


def _figure(src: str, alt: str) -> str:
    e = html.escape
    return f'<figure><a href="{e(src)}"><img src="{e(src)}" alt="{e(alt)}"></a><figcaption>{e(alt)}</figcaption></figure>'


def _viewer(content: dict) -> str:
    e = html.escape
    buttons = "".join(f'<button type="button" data-cadgen-pose="{e(name)}">{e(label)}</button>'
                      for name, label in content["poses"])
    scripts = "".join(f'<script src="{e(src)}"></script>' for src in content["scripts"])
    pictures = "".join(_figure(src, alt) for src, alt in content["pictures"])
    return (f'<div class="viewer"><canvas id="cadgen-viewer" tabindex="0" '
            f'aria-label="{e(content["label"])}"></canvas>'
            f'<div>{buttons}<span id="cadgen-viewer-status">Loading the 3D view…</span></div></div>'
            f'<div class="gallery">{pictures}</div>{scripts}')


def render_html(blocks: list[Block], title: str) -> str:
    e = html.escape
    body: list[str] = []
    nav = [(slug(str(b.content)), str(b.content)) for b in blocks if b.kind == "h2"]
    for b in blocks:
        if b.kind == "h1":
            body.append(f"<h1>{e(str(b.content))}</h1>")
            body.append("<nav>" + " ".join(f'<a href="#{i}">{e(t)}</a>' for i, t in nav) + "</nav>")
        elif b.kind in ("h2", "h3"):
            body.append(f'<{b.kind} id="{slug(str(b.content))}">{e(str(b.content))}</{b.kind}>')
        elif b.kind == "p":
            body.append(f"<p>{_html_text(b.content)}</p>")
        elif b.kind == "headline":
            ok, text = b.content
            body.append(f'<p class="headline{"" if ok else " fail"}">{_html_text(text)}</p>')
        elif b.kind == "table":
            head, rows = b.content
            body.append("<table><thead><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr></thead><tbody>")
            body += ["<tr>" + "".join(f"<td>{_html_text(c)}</td>" for c in row) + "</tr>" for row in rows]
            body.append("</tbody></table>")
        elif b.kind == "img":
            body.append(_figure(*b.content))
        elif b.kind == "gallery":
            body.append('<div class="gallery">' + "".join(_figure(s, a) for s, a in b.content) + "</div>")
        elif b.kind == "viewer":
            body.append(_viewer(b.content))
        elif b.kind in ("ul", "ol"):
            body.append(f"<{b.kind}>" + "".join(f"<li>{_html_text(i)}</li>" for i in b.content) + f"</{b.kind}>")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{e(title)}</title><style>{STYLE}</style></head><body>\n"
            + "\n".join(body) + "\n</body></html>\n")
