"""report.html rendered by a real browser (Debian's `chromium`, headless).

A copy of the page gets a small probe script that records, after the page has loaded, every
image's natural width, every error event (a resource that failed, a script error), the text of
the summary table and the positions (getBoundingClientRect) of the summary table and of the
first figure at a 1280 px wide window, every image's rendered width and smallest legend font
(``data-legend-px``), the width of the text column, every table's width and any word of a table
cell that is split over two lines; `--dump-dom` prints the
DOM with the probe's JSON. The
test skips where no browser is installed, except when the environment variable CI is set (then a
missing browser is a failure: .ci/run installs it).
"""
import json
import os
import re
import shutil
import subprocess
import tempfile

import pytest

PROBE = """<script>
window.__probe = {errors: []};
window.addEventListener('error', function (e) {
  var t = e.target && e.target !== window ? (e.target.tagName + ' ' + (e.target.src || '').slice(0, 40)) : '';
  window.__probe.errors.push(String(e.message || 'resource error') + ' ' + t);
}, true);
var _error = console.error;
console.error = function () { window.__probe.errors.push(Array.prototype.join.call(arguments, ' ')); };
window.addEventListener('load', function () {
  var p = window.__probe, imgs = document.images;
  p.images = [];
  for (var i = 0; i < imgs.length; i++) p.images.push({alt: imgs[i].alt, w: imgs[i].naturalWidth,
    rendered: imgs[i].clientWidth, legendPx: parseFloat(imgs[i].dataset.legendPx || 'NaN')});
  var main = document.querySelector('main'), cs = getComputedStyle(main);
  p.column = main.clientWidth - parseFloat(cs.paddingLeft) - parseFloat(cs.paddingRight);
  p.tables = Array.prototype.map.call(document.querySelectorAll('table'), function (t) {
    return {w: t.scrollWidth, box: t.getBoundingClientRect().width, head: t.rows[0].textContent.slice(0, 60),
            align: Array.prototype.map.call(t.rows[t.rows.length - 1].cells, function (c) {
              return [c.textContent, getComputedStyle(c).textAlign]; })}; });
  p.brokenWords = [];   // a word of a table cell split over two lines ("ki|n|d")
  Array.prototype.forEach.call(document.querySelectorAll('th, td'), function (cell) {
    var walk = document.createTreeWalker(cell, NodeFilter.SHOW_TEXT), node, m, re = /[^\s\-\u2013]+/g;
    while ((node = walk.nextNode())) {
      while ((m = re.exec(node.data))) {
        var r = document.createRange();
        r.setStart(node, m.index);
        r.setEnd(node, m.index + m[0].length);
        var tops = Array.prototype.map.call(r.getClientRects(), function (b) { return Math.round(b.top); });
        if (new Set(tops).size > 1) p.brokenWords.push(m[0] + ' in ' + cell.textContent.slice(0, 40));
      }
    }
  });
  var h = document.getElementById('summary'), t = h;
  while (t && t.tagName !== 'TABLE') t = t.nextElementSibling;
  p.table = t ? Array.prototype.map.call(t.rows, function (r) {
    return Array.prototype.map.call(r.cells, function (c) { return c.textContent; }); }) : null;
  p.tableBottom = t ? t.getBoundingClientRect().bottom : null;
  p.firstImageTop = imgs.length ? imgs[0].getBoundingClientRect().top : null;
  p.width = window.innerWidth;
  var pre = document.createElement('pre');
  pre.id = 'probe-result';
  pre.textContent = JSON.stringify(p);
  document.body.appendChild(pre);
});
</script>"""


def _browser():
    return shutil.which("chromium") or shutil.which("chromium-browser")


@pytest.fixture(scope="module")
def browser():
    exe = _browser()
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("chromium is not installed but CI is set (.ci/run installs Debian's chromium)")
        pytest.skip("no chromium installed (apt-get install chromium)")
    return exe


@pytest.fixture(scope="module")
def report(tmp_path_factory, browser, bundled_run):
    """`run` on the bundled cropped delta (the session's ``bundled_run``), then the probed page in
    headless chromium."""
    tmp = tmp_path_factory.mktemp("browser")
    code, _, err, out = bundled_run
    assert code == 0, err
    page = (out / "report.html").read_text()
    probed = tmp / "probed.html"   # a copy outside the output folder: the page must not need its files
    probed.write_text(page.replace("<head>", "<head>" + PROBE, 1))
    profile = tempfile.mkdtemp(prefix="chromium-profile-")
    try:
        done = subprocess.run(
            [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run", f"--user-data-dir={profile}",
             "--window-size=1280,1000", "--virtual-time-budget=5000", "--enable-logging=stderr", "--v=0",
             "--dump-dom", probed.as_uri()],
            capture_output=True, text=True, timeout=120)
    finally:
        shutil.rmtree(profile, ignore_errors=True)
    match = re.search(r'<pre id="probe-result">(.*?)</pre>', done.stdout, re.S)
    assert match, f"no probe result in the dumped DOM (exit {done.returncode}): {done.stderr[-2000:]}"
    import html

    probe = json.loads(html.unescape(match.group(1)))
    return dict(probe=probe, stderr=done.stderr, results=json.loads((out / "results.json").read_text()),
                page=page, folder=out)


def test_every_figure_decodes_and_the_page_stands_alone(report):
    probe = report["probe"]
    figures = {p.name for p in report["folder"].glob("*.png")}
    assert len(probe["images"]) == len(figures) >= 7
    assert all(img["w"] > 0 for img in probe["images"]), probe["images"]
    assert "src=\"data:image/png;base64," in report["page"] and not re.search(r'src="[^d"][^"]*\.png"', report["page"])


def test_no_console_errors(report):
    assert report["probe"]["errors"] == []
    console = [line for line in report["stderr"].splitlines() if "CONSOLE" in line]
    assert console == [], console


def test_summary_speed_equals_results_json(report):
    table = report["probe"]["table"]
    head = table[0]
    col = head.index("true airspeed [m/s]")
    (row,) = [r for r in table[1:] if r[0] == "flutter"]
    speed = report["results"]["flutter"]["flutter"][0]["speed_m_s"]
    assert float(row[col]) == pytest.approx(round(speed, 2), abs=1e-9)
    assert float(row[head.index("frequency [Hz]")]) == pytest.approx(
        round(report["results"]["flutter"]["flutter"][0]["frequency_hz"], 3), abs=1e-9)


def test_summary_table_is_above_the_first_figure_at_1280_px(report):
    probe = report["probe"]
    assert probe["width"] == 1280
    assert probe["tableBottom"] is not None and probe["firstImageTop"] is not None
    assert probe["tableBottom"] < probe["firstImageTop"]


def test_no_figure_is_upscaled_and_legend_text_is_at_least_10_px(report):
    """Each figure at its natural size at most (rendered width <= the PNG's pixel width) and legend
    text >= 10 px on the screen: the PNG's smallest legend font (pixels, recorded by save_figure)
    times the rendered / natural scale."""
    images = report["probe"]["images"]
    assert images
    for img in images:
        assert 0 < img["rendered"] <= img["w"] + 0.5, img
        if img["legendPx"] is not None:     # (NaN, null in JSON: a figure without a legend)
            assert img["legendPx"] * img["rendered"] / img["w"] >= 10.0, img
    # the V-g figure (1200 px) is shown unscaled in the 1176 px column, nearly: at least 95 %
    (vg,) = [i for i in images if "V-g" in i["alt"]]
    assert vg["rendered"] / vg["w"] >= 0.95 and vg["legendPx"] == pytest.approx(15.0)   # 9 pt at 120 dpi


def test_tables_fit_the_column_and_numbers_are_right_aligned(report):
    probe = report["probe"]
    assert probe["tables"]
    for t in probe["tables"]:
        assert t["w"] <= probe["column"] + 0.5, t
    # the summary table fits by wrapping between words, not inside them (a header read "ki n d" and
    # "frequen cy" while cells may break anywhere)
    assert probe["brokenWords"] == []
    summary = probe["table"]
    head = summary[0]
    assert "eigenvector at the point" in head
    (points,) = [t for t in probe["tables"] if t["head"].startswith("kind")]
    align = {cell: a for cell, a in points["align"]}
    speed = summary[-1][head.index("true airspeed [m/s]")]
    assert align[speed] == "right"
    assert align[summary[-1][0]] == "left"        # "flutter"


def test_the_flutter_branch_has_one_name_in_the_report(report):
    """The summary's mode cell and results.json's branch name are the same "mode N"."""
    table = report["probe"]["table"]
    head = table[0]
    (row,) = [r for r in table[1:] if r[0] == "flutter"]
    name = report["results"]["flutter"]["flutter"][0]["branch"]
    assert name.startswith("mode ") and row[head.index("mode")].startswith(name + " (")


def test_one_headline_flutter_speed_and_one_indicial_t(report):
    """The report states the case's flutter speed as the headline; the other models are in a table
    titled as a comparison with each one's difference from it; the fitted T of phi_frequency is named
    as that fit's parameter, the indicial T only in the aerodynamics section."""
    md = (report["folder"] / "report.md").read_text()
    speed = report["results"]["flutter"]["flutter"][0]["speed_m_s"]
    assert "### Comparison of aerodynamic models: flutter speed against the headline" in md
    assert f"The headline flutter speed is the case's own model's, in the summary: {speed:.2f} m/s" in md
    head = md.split("### Comparison of aerodynamic models")[0]
    assert "indicial T" not in head and "Fitted T of `phi_frequency` = " in head
    rows = [line for line in md.splitlines() if line.startswith("| roger |")]
    (roger,) = rows
    U = float(roger.split("|")[5])
    assert f"{U - speed:+.2f} m/s" in roger
