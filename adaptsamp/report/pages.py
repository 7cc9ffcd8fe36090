"""The report's two documents: one self-contained HTML page and a Markdown file.

``report.html`` embeds its images as data URIs and its style inline: it has
no link, script or resource outside itself, so it can be mailed or archived
alone. ``report.md`` holds the same tables (for a paper) and links the PNG
files beside it.
"""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from dataclasses import dataclass

import pandas as pd
import yaml

from adaptsamp.report.data import Study

CSS = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 80em; color: #222;
       padding: 0 1em; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 2em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; font-size: 0.85em; margin: 0.5em 0 1em; }
th, td { border-bottom: 1px solid #ddd; padding: 0.25em 0.6em; text-align: right;
         white-space: nowrap; }
th { background: #f3f3f3; } td:nth-child(-n+2), th:nth-child(-n+2) { text-align: left; }
figure { margin: 1em 0 2em; } figure img { max-width: 100%; height: auto; }
figcaption { font-size: 0.9em; color: #555; }
pre { background: #f6f6f6; padding: 0.8em; overflow-x: auto; font-size: 0.8em; }
.note { color: #555; font-size: 0.9em; } .warn { color: #a33; }
"""


@dataclass(frozen=True)
class Table:
    """A table of the report.

    Args:
        key: Its anchor and identity (``summary``, ``localization``, ...).
        title: Its heading.
        frame: Its cells, as strings.
        note: One line on how to read it.
    """

    key: str
    title: str
    frame: pd.DataFrame
    note: str = ""


@dataclass(frozen=True)
class Image:
    """A figure of the report.

    Args:
        name: Its PNG file's name in the report directory.
        title: Its caption.
        png: The PNG bytes.
    """

    name: str
    title: str
    png: bytes


@dataclass(frozen=True)
class Page:
    """Everything the documents show.

    Args:
        title: The page title.
        studies: The studies reported (one, or two compared).
        tables: The tables, in order.
        images: The figures, in order.
    """

    title: str
    studies: Sequence[Study]
    tables: Sequence[Table]
    images: Sequence[Image]


def missing_frame(study: Study) -> pd.DataFrame:
    """One row per run of ``study`` without complete files: id, cell, status, error."""
    return pd.DataFrame(
        {
            "run_id": [r.run_id for r in study.missing],
            "scenario": [r.scenario for r in study.missing],
            "variant": [r.variant for r in study.missing],
            "source": [
                "" if r.source is None else f"({r.source[0]:g}, {r.source[1]:g})"
                for r in study.missing
            ],
            "trial": [str(r.trial) for r in study.missing],
            "status": [r.status if r.status != "done" else "files missing" for r in study.missing],
            "error": [r.error or "" for r in study.missing],
        }
    )


def _counts(study: Study) -> str:
    total = len(study.manifest.runs)
    have = total - len(study.missing)
    return f"{have} of {total} runs complete"


# HTML ---------------------------------------------------------------------------------------
def _html_table(frame: pd.DataFrame, key: str) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(v))}</td>" for v in row) + "</tr>"
        for row in frame.itertuples(index=False)
    )
    return f'<table id="{key}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


def render_html(page: Page) -> str:
    """The self-contained HTML page."""
    e = html.escape
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{e(page.title)}</title><style>{CSS}</style></head><body>",
        f"<h1>{e(page.title)}</h1>",
        "<ul>",
    ]
    for study in page.studies:
        parts.append(
            f"<li><b>{e(study.label)}</b>: study <code>{e(study.manifest.study)}</code> in "
            f"<code>{e(str(study.out))}</code>, {_counts(study)}, "
            f"last updated {e(study.manifest.updated)}</li>"
        )
    parts.append("</ul>")
    for study in page.studies:
        if study.missing:
            parts.append(
                f'<h2 class="warn">Runs missing from {e(study.label)} ({len(study.missing)})</h2>'
                '<p class="note">Failed or not yet run: the tables and figures cover the others; '
                "rerun the study to complete it.</p>"
            )
            parts.append(_html_table(missing_frame(study), f"missing-{e(study.label)}"))
    for table in page.tables:
        parts.append(f"<h2>{e(table.title)}</h2>")
        if table.note:
            parts.append(f'<p class="note">{e(table.note)}</p>')
        parts.append(_html_table(table.frame, table.key))
    parts.append("<h2>Figures</h2>")
    for image in page.images:
        data = base64.b64encode(image.png).decode("ascii")
        parts.append(
            f'<figure><img src="data:image/png;base64,{data}" alt="{e(image.title)}">'
            f"<figcaption>{e(image.title)} ({e(image.name)})</figcaption></figure>"
        )
    for study in page.studies:
        config = yaml.safe_dump(study.manifest.config, sort_keys=False)
        versions = pd.DataFrame(
            {
                "package": list(study.manifest.versions),
                "version": list(study.manifest.versions.values()),
            }
        )
        parts.append(f"<h2>Configuration of {e(study.label)}</h2><pre>{e(config)}</pre>")
        parts.append(f"<h2>Package versions of {e(study.label)}</h2>")
        parts.append(_html_table(versions, f"versions-{e(study.label)}"))
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


# Markdown -----------------------------------------------------------------------------------
def markdown_table(frame: pd.DataFrame) -> str:
    """A pipe table (first two columns left-aligned, the others right-aligned)."""

    def cell(value: object) -> str:
        return _md(value).replace("|", "\\|")

    align = ["---" if i < 2 else "---:" for i in range(len(frame.columns))]
    lines = [
        "| " + " | ".join(cell(c) for c in frame.columns) + " |",
        "| " + " | ".join(align) + " |",
    ]
    lines += [
        "| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)
    ]
    return "\n".join(lines)


def _md(value: object) -> str:
    """Text of a label or a cell for Markdown: on one line, its HTML escaped (a Markdown
    viewer renders raw HTML, so a label's ``<script>`` would run there as in a page)."""
    return html.escape(str(value)).replace("\n", " ")


def render_markdown(page: Page) -> str:
    """The Markdown report: the same tables, the figures linked."""
    parts = [f"# {_md(page.title)}", ""]
    for study in page.studies:
        parts.append(
            f"- **{_md(study.label)}**: study `{study.manifest.study}` in `{study.out}`, "
            f"{_counts(study)}"
        )
    for study in page.studies:
        if study.missing:
            parts += [
                "",
                f"## Runs missing from {_md(study.label)} ({len(study.missing)})",
                "",
                markdown_table(missing_frame(study)),
            ]
    for table in page.tables:
        parts += ["", f"## {_md(table.title)}", ""]
        if table.note:
            parts += [_md(table.note), ""]
        parts.append(markdown_table(table.frame))
    parts += ["", "## Figures", ""]
    parts += [f"![{_md(image.title)}]({image.name})" for image in page.images]
    for study in page.studies:
        versions = ", ".join(f"{k} {v}" for k, v in study.manifest.versions.items())
        parts += [
            "",
            f"## Configuration of {_md(study.label)}",
            "",
            "```yaml",
            yaml.safe_dump(study.manifest.config, sort_keys=False).rstrip(),
            "```",
            "",
            f"Package versions: {versions}.",
        ]
    return "\n".join(parts) + "\n"
