"""A generated block of a docs page: the text between ``<!-- NAME: begin -->`` and ``<!-- NAME: end -->``.

The scripts that write results into a page (lookahead_limit.py, fnpeg_adaptive_choices.py) replace
their block and leave the rest of the page as it is.
"""
from __future__ import annotations

import sys
from pathlib import Path


def markers(name: str) -> tuple[str, str]:
    """The begin and end markers of the block ``name``."""
    return f"<!-- {name}: begin -->", f"<!-- {name}: end -->"


def write_block(page: Path, name: str, text: str) -> None:
    """Put ``text`` into ``page`` between the markers of ``name``; exit naming the page if they are missing."""
    begin, end = markers(name)
    content = page.read_text()
    if begin not in content or end not in content:
        sys.exit(f"{name}: {page}: the markers {begin} / {end} are missing")
    head, rest = content.split(begin, 1)
    page.write_text(head + begin + "\n" + text + "\n" + end + rest.split(end, 1)[1])
    print(f"written into {page}", file=sys.stderr)
