"""Tests for robomodel.reports.html: Markdown reports to self-contained HTML pages."""

from __future__ import annotations

import base64
import doctest
import html
import re
from pathlib import Path

import pytest
from matplotlib.figure import Figure

import robomodel.reports.html as rhtml
from robomodel.reports.html import MATHJAX_URL, markdown_to_html, write_html

LITERAL_DOLLAR = '<span class="mathjax_ignore">$</span>'

SVG = (
    b'<svg xmlns="http://www.w3.org/2000/svg" width="10" height="10">'
    b'<rect width="10" height="10" fill="red"/></svg>\n'
)


def body_of(page: str) -> str:
    """The part of the page between <body> and </body>, without the noscript note."""
    body = page.split("<body>", 1)[1].split("</body>", 1)[0]
    return re.sub(r"<noscript>.*?</noscript>", "", body, flags=re.DOTALL)


def convert(text: str, base_dir: Path | None = None, title: str = "Report") -> str:
    return body_of(markdown_to_html(text, base_dir or Path("."), title))


def data_uris(page: str) -> dict[str, bytes]:
    """Map each inlined image's MIME type to its decoded bytes."""
    found = re.findall(r'src="data:([^;"]+);base64,([^"]*)"', page)
    return {mime: base64.b64decode(data) for mime, data in found}


def write_png(path: Path) -> bytes:
    fig = Figure(figsize=(1, 1))
    fig.add_subplot().plot([0, 1], [0, 1])
    fig.savefig(path, format="png")
    data = path.read_bytes()
    assert data.startswith(b"\x89PNG\r\n\x1a\n")
    return data


# --------------------------------------------------------------------------- math


def test_inline_math_with_underscores_and_asterisks_survives_exactly():
    body = convert("The rule $q_1'' = a_2*b_3$ holds, and so does $x_1 * y_2 * z_3$.")
    assert "$q_1'' = a_2*b_3$" in body
    assert "$x_1 * y_2 * z_3$" in body
    assert "<em>" not in body and "<strong>" not in body


def test_multiline_display_math_survives_exactly():
    math = "$$\\begin{bmatrix} a_1 & b_2 \\\\\n c \\end{bmatrix}$$"
    body = convert(f"Before.\n\n{math}\n\nAfter with _emphasis_.")
    assert html.escape(math, quote=False) in body  # & escaped, rest verbatim
    assert "<em>emphasis</em>" in body
    assert body.count("<em>") == 1


def test_display_math_on_its_own_lines():
    math = "$$\nM_{11} = m_1 l_1^2 + I_1\n\\quad q_2*q_3\n$$"
    body = convert(f"The mass matrix\n{math}\nis symmetric.")
    assert math in body
    assert "<em>" not in body


def test_math_special_characters_are_html_escaped():
    body = convert("Here $a<b$ and $c > d_1 \\& e_2$.")
    assert "$a&lt;b$" in body
    assert "$c &gt; d_1 \\&amp; e_2$" in body
    assert html.unescape(body).count("$a<b$") == 1


def test_math_inside_table_cells_and_headings():
    text = "## Energy $T_1$ of link $i$\n\n| term | value |\n|---|---|\n| $a_1 | b_2$ | 3 |\n"
    body = convert(text)
    assert 'id="energy-t_1-of-link-i"' in body
    assert ">Energy $T_1$ of link $i$</h2>" in body
    assert "<td>$a_1 | b_2$</td>" in body  # the | in math does not split the cell


def test_math_in_image_alt_text_is_restored_as_attribute(tmp_path):
    (tmp_path / "f.svg").write_bytes(SVG)
    body = convert('![plot of $x_1$ "q"](f.svg)', tmp_path)
    assert 'alt="plot of $x_1$ &quot;q&quot;"' in body


def test_dollar_in_code_span_stays_code():
    body = convert("Run `echo $HOME_DIR and $x_1$` then `` a $b_1` `` now.")
    assert "<code>echo $HOME_DIR and $x_1$</code>" in body
    assert "<code>a $b_1`</code>" in body
    assert LITERAL_DOLLAR not in body


def test_dollar_in_fenced_code_stays_code():
    text = 'Text.\n\n```python\ncost = "$a_1 * b_2$"  # $$x$$\n```\n\n~~~\n$y_1$\n~~~\n'
    body = convert(text)
    assert '<code class="language-python">cost = &quot;$a_1 * b_2$&quot;  # $$x$$\n' in body
    assert "<pre><code>$y_1$\n</code></pre>" in body
    assert LITERAL_DOLLAR not in body


def test_dollar_in_indented_code_block_stays_plain():
    body = convert("Text.\n\n    price = $5 and $x_1$\n")
    assert "<pre><code>price = $5 and $x_1$\n</code></pre>" in body


def test_escaped_dollar_is_a_literal_dollar():
    body = convert("It costs \\$5 for a_1 and \\$10 for b_2.")
    assert f"It costs {LITERAL_DOLLAR}5 for a_1 and {LITERAL_DOLLAR}10 for b_2." in body
    assert "\\$" not in body
    text = re.sub(r"<[^>]+>", "", body)
    assert "It costs $5 for a_1 and $10 for b_2." in text


def test_unpaired_dollars_are_literal_not_math():
    body = convert("Between $5 and $10, pay $ 3.")
    assert body.count(LITERAL_DOLLAR) == 3
    assert re.sub(r"<[^>]+>", "", body).strip() == "Between $5 and $10, pay $ 3."


def test_markdown_escapes_still_work_beside_math():
    body = convert("A \\*literal star\\* and $a_1$ and \\\\$b_2$.")
    assert "A *literal star* and $a_1$ and \\$b_2$." in body


# --------------------------------------------------------------------------- images


def test_png_svg_and_jpeg_are_inlined_as_data_uris(tmp_path):
    png = write_png(tmp_path / "plot.png")
    (tmp_path / "figs").mkdir()
    (tmp_path / "figs" / "scheme.svg").write_bytes(SVG)
    jpeg = b"\xff\xd8\xff\xe0 not really a jpeg"
    (tmp_path / "photo.JPG").write_bytes(jpeg)
    text = "# R\n\n![plot](plot.png)\n\n![scheme](figs/scheme.svg)\n\n<img src='photo.JPG'>\n"
    page = markdown_to_html(text, tmp_path, "R")
    uris = data_uris(page)
    assert uris == {"image/png": png, "image/svg+xml": SVG, "image/jpeg": jpeg}
    assert "plot.png" not in page and "scheme.svg" not in page and "photo.JPG" not in page


def test_image_path_with_encoded_space(tmp_path):
    png = write_png(tmp_path / "my plot.png")
    page = markdown_to_html("![p](my%20plot.png)", tmp_path, "R")
    assert data_uris(page) == {"image/png": png}


def test_missing_image_raises_with_name_and_folder(tmp_path):
    with pytest.raises(FileNotFoundError) as err:
        markdown_to_html("![gone](figs/missing.png)", tmp_path, "R")
    assert "figs/missing.png" in str(err.value)
    assert str(tmp_path) in str(err.value)


def test_image_outside_base_dir_is_rejected(tmp_path):
    base = tmp_path / "report"
    base.mkdir()
    write_png(tmp_path / "x.png")  # exists, but must not be read
    with pytest.raises(ValueError, match=r"\.\./x\.png"):
        markdown_to_html("![x](../x.png)", base, "R")
    with pytest.raises(ValueError):
        markdown_to_html("![x](sub/../../x.png)", base, "R")
    with pytest.raises(ValueError):
        markdown_to_html(f"![x]({tmp_path / 'x.png'})", base, "R")


def test_dotdot_that_stays_inside_is_allowed(tmp_path):
    (tmp_path / "sub").mkdir()
    png = write_png(tmp_path / "x.png")
    page = markdown_to_html("![x](sub/../x.png)", tmp_path, "R")
    assert data_uris(page) == {"image/png": png}


def test_absolute_urls_are_left_alone(tmp_path):
    text = (
        "![a](http://example.org/a.png) ![b](https://example.org/b.svg) "
        "![c](data:image/png;base64,AAAA)"
    )
    body = convert(text, tmp_path)
    assert 'src="http://example.org/a.png"' in body
    assert 'src="https://example.org/b.svg"' in body
    assert 'src="data:image/png;base64,AAAA"' in body


def test_unsupported_image_type_is_rejected(tmp_path):
    (tmp_path / "a.bmp").write_bytes(b"BM")
    with pytest.raises(ValueError, match="a.bmp"):
        markdown_to_html("![a](a.bmp)", tmp_path, "R")


# --------------------------------------------------------------------------- page


def test_tables_render():
    body = convert("| joint | mass |\n|---|--:|\n| q1 | 1.5 |\n| q2 | 70 |\n")
    assert "<table>" in body
    assert "<th>joint</th>" in body
    assert '<td style="text-align: right;">70</td>' in body


def test_page_structure_mathjax_and_title():
    page = markdown_to_html("# H\n\n$x$", Path("."), 'Model <A> & "B"')
    assert page.startswith("<!DOCTYPE html>")
    assert '<meta charset="utf-8">' in page
    assert '<title>Model &lt;A&gt; &amp; "B"</title>' in page
    assert f'<script id="MathJax-script" async src="{MATHJAX_URL}"></script>' in page
    assert MATHJAX_URL == "https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-svg.js"
    assert "inlineMath: [['$', '$']]" in page
    assert "displayMath: [['$$', '$$']]" in page
    noscript = re.search(r"<noscript>(.*?)</noscript>", page, re.DOTALL)
    assert noscript and "TeX source" in noscript.group(1)
    assert "<style>" in page and "max-width: 60rem" in page


def test_fenced_code_and_toc_extensions_are_on():
    body = convert("[TOC]\n\n# One\n\n## Two\n\n```\ncode\n```\n")
    assert 'class="toc"' in body
    assert 'href="#two"' in body
    assert "<pre><code>code\n</code></pre>" in body


def test_module_doctest():
    result = doctest.testmod(rhtml)
    assert result.attempted > 0 and result.failed == 0


# --------------------------------------------------------------------------- write_html


def test_write_html_uses_first_heading_and_writes_atomically(tmp_path, monkeypatch):
    png = write_png(tmp_path / "fig.png")
    md = tmp_path / "report.md"
    md.write_text(
        "Intro line.\n\n```\n# not a heading\n```\n\n# Study of mp5 & $q_1$ #\n\n"
        "![fig](fig.png)\n\n## Later\n",
        encoding="utf-8",
    )
    calls = []
    real = rhtml.atomic_write_text

    def spy(path, text):
        calls.append(Path(path))
        return real(path, text)

    monkeypatch.setattr(rhtml, "atomic_write_text", spy)
    out = write_html(md)
    assert out == tmp_path / "report.html"
    assert calls == [out]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig.png", "report.html", "report.md"]
    page = out.read_text(encoding="utf-8")
    assert "<title>Study of mp5 &amp; $q_1$</title>" in page
    assert data_uris(page) == {"image/png": png}


def test_write_html_explicit_path_and_title_and_stem_fallback(tmp_path):
    md = tmp_path / "notes.md"
    md.write_text("No heading here, just $a_1$.\n", encoding="utf-8")
    assert "<title>notes</title>" in write_html(md).read_text(encoding="utf-8")
    target = tmp_path / "out" / "page.html"
    target.parent.mkdir()
    assert write_html(md, target, title="Custom") == target
    assert "<title>Custom</title>" in target.read_text(encoding="utf-8")


def test_write_html_broken_report_writes_nothing(tmp_path):
    md = tmp_path / "report.md"
    md.write_text("# R\n\n![fig](fig.png)\n", encoding="utf-8")
    with pytest.raises(FileNotFoundError, match="fig.png"):
        write_html(md)
    assert [p.name for p in tmp_path.iterdir()] == ["report.md"]


def test_write_html_refuses_to_overwrite_its_source(tmp_path):
    md = tmp_path / "report.html"
    md.write_text("# R\n", encoding="utf-8")
    with pytest.raises(ValueError):
        write_html(md)
    assert md.read_text(encoding="utf-8") == "# R\n"
