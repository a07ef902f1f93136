"""``report.html``: a run's report text, its plots and its playback on one page.

The page sits in the run directory next to ``playback.html`` (shown in an <iframe>, so the two
stay separate files) and the plots (inlined as data: URIs by default, so the page works when
copied alone). The report text is Markdown; a small converter handles what run reports use:
headings, paragraphs, bullet and numbered lists (nested by indentation), pipe tables, fenced
code, inline code, **bold**, *italic*, [links](url) and ![images](src) (an image alone in its
paragraph becomes a figure with its alt text as caption). Layout: the report's own first
heading is the page's title, the playback follows the report's summary (before its first
``##`` section), and plots the report does not show itself are appended at the end. Nothing is
fetched from the network.
"""

from __future__ import annotations

import base64
import html
import re
from collections.abc import Callable, Sequence
from pathlib import Path

from wbc.errors import InvalidInputError

REPORT_FILE = "report.html"
IMAGE_TYPES = {".png": "image/png", ".svg": "image/svg+xml", ".jpg": "image/jpeg",
               ".jpeg": "image/jpeg"}

_STYLE = """
body { font: 15px/1.45 system-ui, sans-serif; margin: 0 auto; max-width: 1100px; padding: 16px;
       color: #222; }
h1, h2, h3 { line-height: 1.2; }
table { border-collapse: collapse; margin: 8px 0; }
th, td { border: 1px solid #bbb; padding: 3px 8px; text-align: left; }
th { background: #eee; }
pre { background: #f4f4f4; padding: 8px; overflow-x: auto; }
code { background: #f4f4f4; padding: 0 3px; }
figure { margin: 12px 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { color: #555; font-size: 13px; }
iframe.playback { width: 100%; height: 620px; border: 1px solid #bbb; }
"""

ImageSource = Callable[[str], str]  # the Markdown's image src -> the src the page uses

_IMAGE = re.compile(r"!\[([^\]]*)\]\(([^)\s]+)\)")


def _img(match: re.Match, image_src: ImageSource | None) -> str:
    alt, src = match.group(1), match.group(2)
    if image_src is not None:
        src = html.escape(image_src(html.unescape(src)))
    return f'<img src="{src}" alt="{alt}">'


def _inline(text: str, image_src: ImageSource | None = None) -> str:
    """Inline Markdown of already-escaped text. Images are cut out first (their alt text and
    src must not go through the emphasis and link rules) and put back last."""
    images: list[str] = []

    def hold(match: re.Match) -> str:
        images.append(_img(match, image_src))
        return f"\x00{len(images) - 1}\x00"

    parts = re.split(r"(`[^`]+`)", text)
    out = []
    for part in parts:
        if part.startswith("`") and part.endswith("`") and len(part) > 1:
            out.append(f"<code>{part[1:-1]}</code>")
            continue
        part = _IMAGE.sub(hold, part)
        part = re.sub(r"\*\*(.+?)\*\*", r"<strong>\1</strong>", part)
        part = re.sub(r"(?<![\w*])\*(?!\s)(.+?)(?<!\s)\*(?![\w*])", r"<em>\1</em>", part)
        part = re.sub(r"\[([^\]]+)\]\(([^)\s]+)\)", r'<a href="\2">\1</a>', part)
        out.append(part)
    return re.sub("\x00(\\d+)\x00", lambda m: images[int(m.group(1))], "".join(out))


def _list_html(items: list[tuple[int, bool, str]]) -> str:
    """Nested <ul>/<ol> from (indent, ordered, item html): a deeper indent opens a list inside
    the previous item, a shallower one closes lists down to it."""
    out: list[str] = []
    stack: list[tuple[int, str]] = []
    for indent, ordered, text in items:
        if not stack or indent > stack[-1][0]:
            tag = "ol" if ordered else "ul"
            out.append(f"<{tag}>")
            stack.append((indent, tag))
        else:
            while len(stack) > 1 and indent < stack[-1][0]:
                out.append(f"</li></{stack.pop()[1]}>")
            out.append("</li>")
        out.append(f"<li>{text}")
    while stack:
        out.append(f"</li></{stack.pop()[1]}>")
    return "".join(out)


def markdown_to_html(text: str, image_src: ImageSource | None = None) -> str:
    """Convert the Markdown subset described in the module docstring to HTML.

    Args:
        text: The Markdown.
        image_src: Maps each image's src to the src written in the page (e.g. a data: URI);
            None keeps them as written.
    """
    lines = text.splitlines()
    out: list[str] = []
    para: list[str] = []
    i = 0

    def flush() -> None:
        if para:
            joined = " ".join(para)
            m = _IMAGE.fullmatch(joined)
            if m:
                out.append(f"<figure>{_img(m, image_src)}<figcaption>{m.group(1)}"
                           f"</figcaption></figure>")
            else:
                out.append(f"<p>{_inline(joined, image_src)}</p>")
            para.clear()

    while i < len(lines):
        raw = lines[i]
        line = html.escape(raw, quote=False)
        stripped = line.strip()
        if stripped.startswith("```"):
            flush()
            body = []
            i += 1
            while i < len(lines) and not lines[i].strip().startswith("```"):
                body.append(html.escape(lines[i], quote=False))
                i += 1
            out.append("<pre><code>" + "\n".join(body) + "</code></pre>")
        elif m := re.match(r"(#{1,6})\s+(.*)", stripped):
            flush()
            n = len(m.group(1))
            out.append(f"<h{n}>{_inline(m.group(2), image_src)}</h{n}>")
        elif stripped.startswith("|"):
            flush()
            rows: list[list[str]] = []
            while i < len(lines) and lines[i].strip().startswith("|"):
                cells = [c.strip() for c in lines[i].strip().strip("|").split("|")]
                rows.append(cells)
                i += 1
            i -= 1
            has_rule = len(rows) > 1 and all(re.fullmatch(r":?-{2,}:?", c) for c in rows[1])
            head, body_rows = (rows[0], rows[2:]) if has_rule else (None, rows)
            table = ["<table>"]
            if head is not None:
                th = "".join(f"<th>{_inline(html.escape(c, quote=False), image_src)}</th>"
                             for c in head)
                table.append(f"<tr>{th}</tr>")
            for row in body_rows:
                td = "".join(f"<td>{_inline(html.escape(c, quote=False), image_src)}</td>"
                             for c in row)
                table.append(f"<tr>{td}</tr>")
            out.append("".join(table) + "</table>")
        elif re.match(r"([-*]|\d+\.)\s+", stripped):
            flush()
            items = []
            while i < len(lines) and (m := re.match(r"(\s*)([-*]|\d+\.)\s+(.*)", lines[i])):
                indent = len(m.group(1).expandtabs(4))
                items.append((indent, m.group(2)[0].isdigit(),
                              _inline(html.escape(m.group(3), quote=False), image_src)))
                i += 1
            i -= 1
            out.append(_list_html(items))
        elif not stripped:
            flush()
        else:
            para.append(stripped)
        i += 1
    flush()
    return "\n".join(out)


def _image_src(path: Path, run_dir: Path, embed: bool) -> str:
    if embed:
        mime = IMAGE_TYPES[path.suffix.lower()]
        return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")
    try:
        return html.escape(path.resolve().relative_to(run_dir.resolve()).as_posix())
    except ValueError:
        return html.escape(path.resolve().as_uri())


def write_report_html(run_dir, report_md: str | None = None,
                      plots: Sequence[str | Path] | None = None,
                      playback: str | Path | None = "playback.html",
                      title: str | None = None, embed_images: bool = True) -> Path:
    """Write ``RUN_DIR/report.html``.

    Args:
        run_dir: The run directory (created if missing).
        report_md: Report text (Markdown); default: ``RUN_DIR/report.md`` if it exists.
        plots: Image files (png, svg, jpg; relative paths are taken from run_dir); default:
            every image in run_dir and run_dir/plots, sorted by name.
        playback: The playback page relative to run_dir, shown in an iframe if it exists
            (None: no playback section), after the report's summary.
        title: Page title; default: the report's first ``#`` heading (then not repeated),
            else "wbc run report".
        embed_images: Inline the plots (and the images the report shows) as data: URIs
            (else link them relatively).

    Returns:
        The file written.

    Raises:
        InvalidInputError: A listed plot is missing or not an image type listed above.
    """
    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    if report_md is None and (run / "report.md").is_file():
        report_md = (run / "report.md").read_text(encoding="utf-8")
    if plots is None:
        found = [p for d in (run, run / "plots") if d.is_dir() for p in d.iterdir()
                 if p.suffix.lower() in IMAGE_TYPES]
        images = sorted(found, key=lambda p: p.name)
    else:
        images = [Path(p) if Path(p).is_absolute() else run / p for p in plots]
        for p in images:
            if not p.is_file() or p.suffix.lower() not in IMAGE_TYPES:
                raise InvalidInputError(f"plot {p}: expected an existing "
                                        f"{'/'.join(sorted(IMAGE_TYPES))} file")
    report_md = report_md or ""
    if title is None:
        first = next((ln.strip() for ln in report_md.splitlines() if ln.strip()), "")
        if m := re.fullmatch(r"#\s+(.*)", first):
            title = re.sub(r"[`*]", "", m.group(1)).strip()
            report_md = report_md.replace(first, "", 1)
        else:
            title = "wbc run report"
    shown: set[Path] = set()

    def image_src(src: str) -> str:
        """An image the report shows: embedded / relinked like the plots when it is a file of
        the run directory, else left as written."""
        if re.match(r"[a-z][a-z0-9+.-]*:", src, re.IGNORECASE):
            return src
        path = (run / src).resolve()
        if not path.is_file() or path.suffix.lower() not in IMAGE_TYPES:
            return src
        shown.add(path)
        return html.unescape(_image_src(path, run, embed_images))

    body = markdown_to_html(report_md, image_src) if report_md else ""
    parts = [f"<h1>{html.escape(title)}</h1>"]
    if playback is not None and (run / playback).is_file():
        src = html.escape(Path(playback).as_posix())
        section = (f'<h2>Playback</h2><iframe class="playback" src="{src}" '
                   f'title="playback"></iframe>'
                   f'<p><a href="{src}">Open the playback on its own page</a></p>')
        cut = body.find("<h2>")
        body = body + section if cut < 0 else body[:cut] + section + "\n" + body[cut:]
    if body:
        parts.append(body)
    images = [p for p in images if p.resolve() not in shown]
    if images:
        parts.append("<h2>Plots</h2>" if not shown else "<h2>More plots</h2>")
        for p in images:
            parts.append(f'<figure><img src="{_image_src(p, run, embed_images)}" '
                         f'alt="{html.escape(p.stem)}"><figcaption>{html.escape(p.name)}'
                         f"</figcaption></figure>")
    page = ("<!DOCTYPE html>\n<html>\n<head>\n<meta charset=\"utf-8\">\n"
            f"<title>{html.escape(title)}</title>\n<style>{_STYLE}</style>\n</head>\n<body>\n"
            + "\n".join(parts) + "\n</body>\n</html>\n")
    out = run / REPORT_FILE
    out.write_text(page, encoding="utf-8")
    return out
