"""report.html holds every table and figure and nothing from outside; report.md the tables."""

import base64
import json
from html.parser import HTMLParser

import yaml

from adaptsamp.report.pages import markdown_table

LINK_ATTRIBUTES = {"src", "href", "srcset", "action", "poster", "data", "formaction", "background"}


class Page(HTMLParser):
    """Tables (id -> header and rows), images and every linking attribute of a page."""

    def __init__(self) -> None:
        super().__init__()
        self.tables: dict[str, dict] = {}
        self.images: list[str] = []
        self.links: list[tuple[str, str, str]] = []
        self.tags: set[str] = set()
        self.pre: list[str] = []
        self._table = self._row = self._cell = None
        self._in_pre = False

    def handle_starttag(self, tag, attrs):
        self.tags.add(tag)
        attrs = dict(attrs)
        for name, value in attrs.items():
            if name in LINK_ATTRIBUTES:
                self.links.append((tag, name, value or ""))
        if tag == "table":
            self._table = self.tables.setdefault(attrs["id"], {"header": [], "rows": []})
        elif tag == "tr":
            self._row = []
        elif tag in ("td", "th"):
            self._cell = []
        elif tag == "img":
            self.images.append(attrs["src"])
        elif tag == "pre":
            self._in_pre = True
            self.pre.append("")

    def handle_endtag(self, tag):
        if tag in ("td", "th"):
            self._row.append("".join(self._cell))
            self._cell = None
        elif tag == "tr":
            if self._table["header"]:
                self._table["rows"].append(self._row)
            else:
                self._table["header"] = self._row
        elif tag == "table":
            self._table = None
        elif tag == "pre":
            self._in_pre = False

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)
        if self._in_pre:
            self.pre[-1] += data


def parse(path):
    page = Page()
    page.feed(path.read_text(encoding="utf-8"))
    page.close()
    return page


def test_html_has_every_table_with_a_row_per_scenario_and_variant(report, study):
    page = parse(report.html)
    pairs = [tuple(p) for p in study.results.summary[["scenario", "variant"]].to_numpy()]
    summary = page.tables["summary"]
    assert summary["header"][:3] == ["scenario", "variant", "runs"]
    assert [tuple(r[:2]) for r in summary["rows"]] == pairs
    means = study.results.summary["rmse_mean"]
    rmse = summary["header"].index("RMSE (dBm)")
    for row, mean, std in zip(
        summary["rows"], means, study.results.summary["rmse_std"], strict=True
    ):
        assert row[rmse] == f"{mean:.2f} \u00b1 {std:.2f}"
    localization = page.tables["localization"]
    assert [tuple(r[:2]) for r in localization["rows"]] == pairs
    assert localization["header"][2:9] == ["10", "25", "35", "45", "50", "half", "last"]
    sources = page.tables["sources"]
    assert len(sources["rows"]) == len(pairs) * 2
    assert {tuple(r[:3]) for r in sources["rows"]} == {
        (s, v, src) for s, v in pairs for src in ("(4, 7)", "(0, 14)")
    }
    assert "missing" not in " ".join(page.tables)  # a complete study lists no missing runs


def test_html_embeds_every_figure_and_links_nothing_outside(report):
    page = parse(report.html)
    pngs = sorted(report.out.glob("*.png"))
    assert len(pngs) == 4 + 4 + 2  # metrics and maps per scenario, localisation, sources
    embedded = [base64.b64decode(src.split(",", 1)[1]) for src in page.images]
    assert all(src.startswith("data:image/png;base64,") for src in page.images)
    assert sorted(embedded) == sorted(p.read_bytes() for p in pngs)
    assert all(value.startswith(("data:", "#")) for _, _, value in page.links), page.links[:3]
    assert not page.tags & {"script", "link", "iframe", "object", "embed", "base"}
    text = report.html.read_text(encoding="utf-8")
    assert "url(" not in text and "@import" not in text


def test_html_shows_the_resolved_config_and_package_versions(report, study_dir):
    page = parse(report.html)
    manifest = json.loads((study_dir / "manifest.json").read_text())
    assert yaml.safe_load(page.pre[0]) == manifest["config"]
    versions = page.tables[f"versions-{manifest['study']}"]["rows"]
    assert dict(map(tuple, versions)) == manifest["versions"]


def test_markdown_has_the_same_tables_and_links_the_figures(report, study):
    text = (report.out / "report.md").read_text(encoding="utf-8")
    summary = study.results.summary
    assert "| scenario | variant | runs |" in text
    for scenario, variant in summary[["scenario", "variant"]].to_numpy():
        assert f"| {scenario} | {variant} |" in text
    for png in report.out.glob("*.png"):
        assert f"]({png.name})" in text


def test_markdown_table_escapes_pipes():
    import pandas as pd

    table = markdown_table(pd.DataFrame({"a": ["x|y"], "b": ["1"], "c": ["2"]}))
    assert table.splitlines() == ["| a | b | c |", "| --- | --- | ---: |", "| x\\|y | 1 | 2 |"]


HOSTILE = ["<script>alert(1)</script>", '<img src=x onerror="alert(1)">']


def test_markdown_table_escapes_html_like_the_page():
    import pandas as pd

    table = markdown_table(pd.DataFrame({"a": HOSTILE, "b": ["1", "2"], "c": ["2", "3"]}))
    assert "<" not in table and ">" not in table
    assert "&lt;script&gt;alert(1)&lt;/script&gt;" in table
    assert "&lt;img src=x onerror=&quot;alert(1)&quot;&gt;" in table


def test_markdown_escapes_a_studys_label_and_the_variants_labels(study):
    import dataclasses

    from adaptsamp.report.pages import Page, Table, render_markdown

    hostile = dataclasses.replace(study, label=HOSTILE[0])
    frame = study.results.summary.head(2).copy()
    frame["variant"] = HOSTILE
    text = render_markdown(Page(HOSTILE[1], [hostile], [Table("summary", HOSTILE[0], frame)], []))
    assert "<script" not in text and "<img" not in text
    assert "&lt;script&gt;" in text
