"""The comparison report: :func:`build_report` renders a finished campaign folder (it flies nothing).

``render`` (blocks, Markdown, HTML, the number formatter), ``figures``, ``sections`` (what holds
for any laws) and ``build`` (the page); a study adds its own sections through
:class:`entryguide.study.Study`.
"""
from entryguide.report.build import build_report
from entryguide.report.render import Block, fmt

__all__ = ["Block", "build_report", "fmt"]
