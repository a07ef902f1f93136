"""wbc.viz.report_html: report text, plots and the playback iframe on one offline page."""

from __future__ import annotations

import re

import numpy as np
import pytest

from wbc.errors import InvalidInputError
from wbc.viz.report_html import markdown_to_html, write_report_html
from wbc.viz.scene import png_bytes

REPORT_MD = """# Run warehouse_pick

**SUCCESS** in 41.2 s, see [the log](log.npz).

| metric | value |
|---|---|
| arm_rms_error_rad | 0.0031 |
| `base_final_pos_err_m` | 0.012 |

- picked *box_1*
- placed in bin_1

1. first
2. second

```
<script>alert(1)</script>
```
"""


def test_markdown_subset():
    out = markdown_to_html(REPORT_MD)
    assert "<h1>Run warehouse_pick</h1>" in out
    assert "<strong>SUCCESS</strong>" in out and '<a href="log.npz">the log</a>' in out
    assert "<th>metric</th><th>value</th>" in out
    assert "<td><code>base_final_pos_err_m</code></td>" in out
    assert "<ul><li>picked <em>box_1</em></li><li>placed in bin_1</li></ul>" in out
    assert "<ol><li>first</li><li>second</li></ol>" in out
    assert "&lt;script&gt;" in out and "<script>" not in out
    assert "base_final_pos_err_m" in out and "<em>pos</em>" not in out


def test_report_page_holds_text_plots_and_playback(tmp_path):
    (tmp_path / "plots").mkdir()
    rgba = np.zeros((4, 4, 4), np.uint8)
    rgba[..., 3] = 255
    (tmp_path / "plots" / "arm_tracking.png").write_bytes(png_bytes(rgba))
    (tmp_path / "playback.html").write_text("<html></html>")
    (tmp_path / "report.md").write_text(REPORT_MD)
    out = write_report_html(tmp_path)
    assert out == tmp_path / "report.html"
    page = out.read_text()
    assert "<h1>Run warehouse_pick</h1>" in page
    assert '<iframe class="playback" src="playback.html"' in page
    assert page.count("data:image/png;base64,") == 1 and "arm_tracking.png" in page
    assert not re.search(r'(src|href)="https?:', page)

    linked = write_report_html(tmp_path, report_md="plain", plots=["plots/arm_tracking.png"],
                               playback=None, embed_images=False).read_text()
    assert 'src="plots/arm_tracking.png"' in linked and "<iframe" not in linked
    assert "<p>plain</p>" in linked


def test_missing_plot_is_an_input_error(tmp_path):
    with pytest.raises(InvalidInputError, match="nope.png"):
        write_report_html(tmp_path, plots=["nope.png"])


def test_nested_lists_nest():
    out = markdown_to_html("- arm:\n  - rms: 1\n  - per_joint:\n    - a: 2\n- base: 3\n")
    assert out == ("<ul><li>arm:<ul><li>rms: 1</li><li>per_joint:<ul><li>a: 2</li></ul></li>"
                   "</ul></li><li>base: 3</li></ul>")


def test_report_images_are_shown_where_the_report_puts_them_and_once(tmp_path):
    (tmp_path / "plots").mkdir()
    rgba = np.zeros((4, 4, 4), np.uint8)
    rgba[..., 3] = 255
    for name in ("base_path", "extra"):
        (tmp_path / "plots" / f"{name}.png").write_bytes(png_bytes(rgba))
    (tmp_path / "playback.html").write_text("<html></html>")
    md = ("# Run of `x.yaml`\n\nThe task **succeeded**.\n\n## Timeline\n\nrows\n\n## Plots\n\n"
          "![base_path](plots/base_path.png)\n\n![gone](plots/missing.png)\n")
    page = write_report_html(tmp_path, report_md=md).read_text()
    assert "<title>Run of x.yaml</title>" in page and page.count("<h1>") == 1
    assert "<h1>Run of x.yaml</h1>" in page
    # the playback follows the summary, before the report's first section
    assert page.index("succeeded") < page.index("<iframe") < page.index("<h2>Timeline</h2>")
    fig = re.search(r'<figure><img src="data:image/png;base64,[^"]+" alt="base_path">'
                    r"<figcaption>base_path</figcaption></figure>", page)
    assert fig and fig.start() > page.index("<h2>Plots</h2>")
    assert page.count("data:image/png;base64,") == 2  # base_path once, extra once
    assert page.index("<h2>More plots</h2>") < page.index('alt="extra"')
    assert '<img src="plots/missing.png" alt="gone">' in page  # left as written
    assert "!<a" not in page
