"""A minimal self-contained HTML writer: figures embedded as base64, no external assets.

The final report must open offline from a single file, so nothing here links to a
stylesheet, script or image outside the document.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path

STYLE = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; padding: 0 1em;
       color: #222; line-height: 1.45; }
h1 { font-size: 1.7em; }
h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 2em; }
table { border-collapse: collapse; margin: .8em 0; font-size: .92em; }
th, td { border: 1px solid #ccc; padding: .25em .6em; text-align: left; vertical-align: top;
         max-width: 30em; overflow-wrap: anywhere; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.reproduced { background: #e3f4e3; } .partly { background: #fff4d6; }
.not { background: #fbe1e1; } .fail { background: #fbe1e1; font-weight: bold; }
.note { background: #f6f6fb; border-left: 4px solid #88a; padding: .5em 1em; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { font-size: .9em; color: #444; }
code { background: #f4f4f4; padding: 0 .2em; }
"""


def escape(text) -> str:
    """HTML-escaped text of any value.

    Parameters
    ----------
    text : object
        Converted with ``str``.

    Returns
    -------
    str
    """
    return html.escape(str(text))


def figure(path, caption: str) -> str:
    """A PNG embedded as base64 in a ``<figure>`` with its caption.

    Parameters
    ----------
    path : str or Path
        The PNG file.
    caption : str
        Caption and alt text.

    Returns
    -------
    str
        HTML fragment.
    """
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    return (
        f'<figure><img alt="{escape(caption)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{escape(caption)}</figcaption></figure>"
    )


def fmt(value) -> str:
    """A table cell's text: 4 significant digits for floats, "–" for None and NaN,
    yes/no for booleans, escaped text otherwise.

    Parameters
    ----------
    value : object

    Returns
    -------
    str
    """
    if value is None:
        return "–"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if value != value:
            return "–"
        return f"{value:.4g}"
    return escape(value)


def table(rows: list[dict], columns: list[str] | None = None, row_class=None) -> str:
    """An HTML table of ``rows``; numbers right-aligned.

    Parameters
    ----------
    rows : list of dict
        One dict per row.
    columns : list of str, optional
        Columns and their order; default: the keys of the first row.
    row_class : callable, optional
        row -> CSS class of that row (the verdict colours).

    Returns
    -------
    str
        HTML fragment; a "(no rows)" paragraph for an empty list.
    """
    if not rows:
        return "<p><em>(no rows)</em></p>"
    columns = columns or list(rows[0].keys())
    head = "".join(f"<th>{escape(c)}</th>" for c in columns)
    body = []
    for row in rows:
        css = f' class="{row_class(row)}"' if row_class else ""
        cells = "".join(
            f'<td class="num">{fmt(row.get(c))}</td>'
            if isinstance(row.get(c), int | float) and not isinstance(row.get(c), bool)
            else f"<td>{fmt(row.get(c))}</td>"
            for c in columns
        )
        body.append(f"<tr{css}>{cells}</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def note(text: str) -> str:
    """A highlighted note box.

    Parameters
    ----------
    text : str

    Returns
    -------
    str
        HTML fragment.
    """
    return f'<div class="note">{escape(text)}</div>'


def document(title: str, sections: list[tuple[str, str]]) -> str:
    """The complete HTML document: title, table of contents, sections.

    Parameters
    ----------
    title : str
    sections : list of (str, str)
        Heading and HTML content of each section.

    Returns
    -------
    str
        The document, self-contained (inline style, no external assets).
    """
    toc = "".join(
        f'<li><a href="#s{i}">{escape(heading)}</a></li>' for i, (heading, _) in enumerate(sections)
    )
    body = "".join(
        f'<h2 id="s{i}">{escape(heading)}</h2>{content}'
        for i, (heading, content) in enumerate(sections)
    )
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        f"<title>{escape(title)}</title><style>{STYLE}</style></head><body>"
        f"<h1>{escape(title)}</h1><ul>{toc}</ul>{body}</body></html>\n"
    )
