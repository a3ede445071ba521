"""A self-contained HTML report: inline CSS, figures embedded as data URIs."""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass, field


@dataclass(frozen=True)
class Figure:
    png: bytes
    """The image's bytes: PNG, or another format named by ``mime`` (an animated GIF)."""
    caption: str
    filename: str
    mime: str = "image/png"


@dataclass(frozen=True)
class Table:
    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    status: tuple[str, ...] = ()
    """Per row: "ok", "erratum" or "" — colours the row."""


@dataclass(frozen=True)
class Section:
    title: str
    paragraphs: tuple[str, ...] = ()
    items: tuple[Table | Figure, ...] = ()
    bullets: tuple[str, ...] = ()


@dataclass(frozen=True)
class Report:
    title: str
    subtitle: str
    sections: tuple[Section, ...] = field(default_factory=tuple)
    footer: str = ""


CSS = """
body{font:15px/1.5 system-ui,-apple-system,'Segoe UI',sans-serif;color:#1d2329;max-width:1020px;margin:2em auto;padding:0 1.2em}
h1{font-size:1.7em;margin-bottom:.1em}h2{margin-top:2em;border-bottom:2px solid #e3e7eb;padding-bottom:.2em}
.sub{color:#5b6670;margin-top:0}table{border-collapse:collapse;margin:1em 0;font-size:.92em;width:100%}
th,td{border:1px solid #d5dbe0;padding:.35em .6em;text-align:left;vertical-align:top}
th{background:#f1f4f6}tr.ok td:first-child{border-left:4px solid #2b8a3e}
tr.erratum{background:#fff6e5}tr.erratum td:first-child{border-left:4px solid #d98a00}
tr.fail{background:#fdecea}tr.fail td:first-child{border-left:4px solid #c92a2a}
td.num{font-variant-numeric:tabular-nums;white-space:nowrap}
figure{margin:1.2em 0}figure img{max-width:100%;border:1px solid #e3e7eb}
figcaption{color:#5b6670;font-size:.9em}footer{margin-top:3em;color:#7a848d;font-size:.85em}
code{background:#f1f4f6;padding:0 .25em;border-radius:3px}
"""


def _item(item: Table | Figure) -> str:
    if isinstance(item, Figure):
        data = base64.b64encode(item.png).decode("ascii")
        return (f'<figure><img alt="{html.escape(item.caption)}" src="data:{item.mime};base64,{data}">'
                f"<figcaption>{html.escape(item.caption)}</figcaption></figure>")
    head = "".join(f"<th>{html.escape(h)}</th>" for h in item.header)
    body = []
    for index, row in enumerate(item.rows):
        status = item.status[index] if index < len(item.status) else ""
        cells = "".join(f'<td class="num">{html.escape(c)}</td>' if _numeric(c) else f"<td>{html.escape(c)}</td>"
                        for c in row)
        body.append(f'<tr class="{status}">{cells}</tr>')
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def _numeric(text: str) -> bool:
    return bool(text) and text.lstrip("-+−").replace(".", "", 1).replace("e", "", 1).replace("-", "").isdigit()


def render(report: Report) -> str:
    """The report as one HTML document that needs no network."""
    parts = [f"<!doctype html><html lang='en'><head><meta charset='utf-8'><title>{html.escape(report.title)}</title>",
             f"<style>{CSS}</style></head><body><h1>{html.escape(report.title)}</h1>",
             f"<p class='sub'>{html.escape(report.subtitle)}</p>"]
    for section in report.sections:
        parts.append(f"<h2>{html.escape(section.title)}</h2>")
        parts.extend(f"<p>{html.escape(p)}</p>" for p in section.paragraphs)
        if section.bullets:
            parts.append("<ul>" + "".join(f"<li>{html.escape(b)}</li>" for b in section.bullets) + "</ul>")
        parts.extend(_item(item) for item in section.items)
    parts.append(f"<footer>{html.escape(report.footer)}</footer></body></html>")
    return "\n".join(parts)
