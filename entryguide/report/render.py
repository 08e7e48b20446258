"""Rendering of a report: blocks of text, tables, figures and code, as Markdown and as one HTML page.

Nothing here knows a campaign or a law; ``fmt`` (:func:`entryguide.stats.fmt`) is the one number
formatter of every report section (the studies' too).
"""
from __future__ import annotations

import base64
import dataclasses
import html
from pathlib import Path

from entryguide.stats import fmt  # noqa: F401 - the one number formatter, re-exported for the sections


@dataclasses.dataclass
class Block:
    kind: str  # "h1", "h2", "p", "table", "figure", "code"
    text: str = ""
    rows: list | None = None  # table: first row is the header
    path: str = ""  # figure file name


def to_markdown(blocks: list[Block]) -> str:
    out = []
    for b in blocks:
        if b.kind == "h1":
            out.append(f"# {b.text}")
        elif b.kind == "h2":
            out.append(f"## {b.text}")
        elif b.kind == "p":
            out.append(b.text)
        elif b.kind == "code":
            out.append(f"```\n{b.text}\n```")
        elif b.kind == "figure":
            out.append(f"![{b.text}]({b.path})\n\n*{b.text}*")
        elif b.kind == "table":
            head, *body = b.rows
            cell = lambda c: c.replace("|", "\\|")  # noqa: E731
            lines = ["| " + " | ".join(map(cell, head)) + " |", "|" + "|".join("---" for _ in head) + "|"]
            lines.extend("| " + " | ".join(map(cell, r)) + " |" for r in body)
            out.append("\n".join(lines))
        out.append("")
    return "\n".join(out)


def to_html(blocks: list[Block], folder: Path) -> str:
    css = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}"
           "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 8px;"
           "text-align:right}th{background:#eee}td:first-child{text-align:left}img{max-width:100%}"
           "pre{background:#f4f4f4;padding:8px;overflow-x:auto}figcaption{font-style:italic}")
    parts = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>entryguide comparison report</title>"
             f"<style>{css}</style></head><body>"]
    for b in blocks:
        if b.kind in ("h1", "h2"):
            parts.append(f"<{b.kind}>{html.escape(b.text)}</{b.kind}>")
        elif b.kind == "p":
            parts.append(f"<p>{inline(b.text)}</p>")
        elif b.kind == "code":
            parts.append(f"<pre>{html.escape(b.text)}</pre>")
        elif b.kind == "figure":
            data = base64.b64encode((folder / b.path).read_bytes()).decode()
            parts.append(f"<figure><img alt='{html.escape(b.text)}' src='data:image/png;base64,{data}'>"
                         f"<figcaption>{html.escape(b.text)}</figcaption></figure>")
        elif b.kind == "table":
            head, *body = b.rows
            rows = "".join("<tr>" + "".join(f"<td>{inline(c)}</td>" for c in r) + "</tr>" for r in body)
            parts.append("<table><tr>" + "".join(f"<th>{inline(c)}</th>" for c in head) + f"</tr>{rows}</table>")
    parts.append("</body></html>")
    return "\n".join(parts)


def inline(text: str) -> str:
    """Escape, then render `code` spans."""
    out = html.escape(text)
    pieces = out.split("`")
    return "".join(f"<code>{p}</code>" if i % 2 else p for i, p in enumerate(pieces))
