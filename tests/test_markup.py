"""No markup from the config or the data reaches an HTML page.

Snakemake embeds the rules' params (hence free-text config values) as JSON inside a
``<script>`` element of its report, unescaped: ``</script><img onerror=...>`` in a config
string would end the script and add an element.  The schema refuses angle brackets in every
free-text value that reaches params (the dataset's and the configuration's names by their
text-only pattern).  The project's own report escapes what it prints.  Both reports are
parsed with an HTML parser: every element is one the template writes.
``tests/test_workflow.py`` parses the two reports of the CI run with :func:`elements`.
"""

from __future__ import annotations

import copy
import html
from html.parser import HTMLParser
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402
import yaml  # noqa: E402
from snakemake.exceptions import WorkflowError  # noqa: E402
from snakemake.utils import validate  # noqa: E402

from smpvisco.reporting.choices_section import modelling_choices  # noqa: E402
from smpvisco.reporting.report import build_report  # noqa: E402
from smpvisco.reporting.report_inputs import ReportInputs  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SCHEMA = str(REPO / "workflow/schemas/config.schema.yaml")
MARKUP = "x</script><img src=x onerror=alert(1)>"
# Elements of Snakemake's report page before its scripts run (its index.html.jinja2 template):
# everything else is built by those scripts from the embedded JSON.
SNAKEMAKE_TEMPLATE_TAGS = {"html", "head", "meta", "title", "style", "script", "body", "div", "p"}

# Every free-text config value that reaches a rule's params (workflow/rules/*.smk pass
# config["dataset"], report.configuration, the input paths).
FREE_TEXT_KEYS = [
    ("dataset", "name"),
    ("dataset", "path"),
    ("dataset", "pattern"),
    ("dataset", "temperature_sweep"),
    ("dataset", "shift_factors"),
    ("dataset", "sheet"),
    ("dataset", "columns", "time"),
    ("dataset", "units", "time"),
    ("dataset", "long_columns", "time"),
    ("dataset", "long_units", "time"),
    ("evaluation", "truth"),
    ("report", "configuration"),
    ("report", "tolerances"),
]


class _Elements(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.found = []

    def handle_starttag(self, tag, attrs):
        self.found.append((tag, tuple(name for name, _ in attrs), dict(attrs)))

    handle_startendtag = handle_starttag


def elements(text: str) -> list:
    """(tag, attribute names, attributes) of every element an HTML parser finds."""
    parser = _Elements()
    parser.feed(text)
    parser.close()
    return parser.found


def assert_no_injected_element(text: str, allowed_tags=None) -> None:
    """No event-handler attribute, no image from outside the page, only allowed tags."""
    for tag, names, attrs in elements(text):
        assert not [n for n in names if n.startswith("on")], (tag, attrs)
        if tag in ("img", "script", "iframe") and "src" in attrs:
            assert attrs["src"].startswith("data:"), (tag, attrs)
        if allowed_tags is not None:
            assert tag in allowed_tags, (tag, attrs)


def _config():
    config = yaml.safe_load((REPO / "config.yaml").read_text())
    validate(config, schema=SCHEMA)
    return config


@pytest.mark.parametrize("key", FREE_TEXT_KEYS, ids=[".".join(k) for k in FREE_TEXT_KEYS])
def test_every_free_text_value_with_markup_is_refused_by_the_schema(key):
    config = _config()
    node = config
    for k in key[:-1]:
        node = node.setdefault(k, {})
    node[key[-1]] = MARKUP
    with pytest.raises(WorkflowError):
        validate(config, schema=SCHEMA)


def _report(tmp_path, config, label):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    png = tmp_path / f"fig1_{len(label)}.png"
    fig.savefig(png)
    plt.close(fig)
    metrics = {"prony": {"G_eq": 0.0876, "kappa": 735.0, "label": label}}
    inputs = ReportInputs(
        config=config, figures={1: png}, metrics=metrics, choices=modelling_choices(config)
    )
    return build_report(inputs)


def test_project_report_escapes_config_and_data(tmp_path):
    """Built with markup in every free-text value (as if the schema let it through) and in a
    data label, the report has exactly the elements of the report built with plain text."""
    plain = _config()
    marked = copy.deepcopy(plain)
    for key in FREE_TEXT_KEYS:
        node = marked
        for k in key[:-1]:
            node = node.setdefault(k, {})
        if node.get(key[-1]) is not None or key[-1] in ("name", "configuration"):
            node[key[-1]] = MARKUP
    clean = _report(tmp_path, plain, "segment 1")
    dirty = _report(tmp_path, marked, MARKUP)
    assert MARKUP not in dirty and html.escape(MARKUP) in dirty  # printed, escaped
    assert [(t, n) for t, n, _ in elements(dirty)] == [(t, n) for t, n, _ in elements(clean)]
    assert_no_injected_element(dirty)


def test_the_parser_check_finds_an_injected_element():
    """What the issue found in Snakemake's report: a config string ending the JSON script."""
    page = '<html><body><div id="app"></div><script id="rules">{"params": "%s"}</script></body>'
    assert_no_injected_element(page % "plain text", SNAKEMAKE_TEMPLATE_TAGS)
    with pytest.raises(AssertionError):
        assert_no_injected_element(page % MARKUP, SNAKEMAKE_TEMPLATE_TAGS)
