import base64
import html.parser

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402

from screwdoe.studies._html import HtmlDocument  # noqa: E402


class _Collector(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.tags, self.text, self.images = [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag == "img":
            self.images.append(dict(attrs)["src"])

    def handle_data(self, data):
        self.text.append(data)


def test_text_from_a_study_file_is_escaped(tmp_path):
    hostile = "<script>alert('x')</script> & <b>bold</b>"
    doc = HtmlDocument(title=hostile)
    doc.heading(hostile)
    doc.paragraph(hostile)
    doc.table(pd.DataFrame({"name": [hostile], "value": [1.5]}, index=pd.Index([hostile])))
    page = doc.render()
    parser = _Collector()
    parser.feed(page)
    assert "script" not in parser.tags and "b" not in parser.tags
    assert hostile in "".join(parser.text)


def test_figures_are_embedded_and_decode_to_the_same_png(tmp_path):
    fig, ax = plt.subplots()
    ax.plot([0, 1], [1, 0])
    png = tmp_path / "f.png"
    fig.savefig(png)
    plt.close(fig)
    doc = HtmlDocument(title="t")
    doc.figure(png, "a line")
    parser = _Collector()
    parser.feed(doc.render())
    (src,) = parser.images
    assert src.startswith("data:image/png;base64,")
    assert base64.b64decode(src.split(",", 1)[1]) == png.read_bytes()


def test_numbers_are_formatted_and_missing_values_are_blank():
    doc = HtmlDocument(title="t")
    doc.table(pd.DataFrame({"x": [1.23456789, float("nan")], "n": [3, 4]}), index=False)
    page = doc.render()
    assert "<td>1.23457</td>" in page and "<td></td>" in page and "<td>3</td>" in page


def _require_browser():
    import os

    import pytest
    from browser import chromium_path

    if chromium_path() is None:
        if os.environ.get("CI") == "true":
            pytest.fail("CI must have chromium (.ci/run installs Debian's package)")
        pytest.skip("headless Chromium not installed (apt-get install chromium)")


def test_browser_loads_every_embedded_figure_without_errors(tmp_path):
    _require_browser()
    from browser import probe_page

    fig, ax = plt.subplots()
    ax.bar(["a", "b"], [1, 2])
    png = tmp_path / "f.png"
    fig.savefig(png)
    plt.close(fig)
    doc = HtmlDocument(title="browser check")
    doc.figure(png, "bars")
    doc.figure(png, "bars again")
    page = doc.write(tmp_path / "report.html")
    result = probe_page(page)
    assert result["images"] == 2 and result["broken"] == 0
    assert result["errors"] == [] and result["console"] == []


def test_browser_probe_detects_a_broken_image(tmp_path):
    _require_browser()
    from browser import probe_page

    page = tmp_path / "bad.html"
    page.write_text('<!DOCTYPE html><html><head></head><body><img src="missing.png"></body></html>')
    result = probe_page(page)
    assert result["images"] == 1 and result["broken"] == 1
