"""Reports as a reader sees them: index.html and report.html in headless Chromium.

Skipped, with the reason printed, where no Chromium or no Playwright is installed
(``make test`` installs Debian's chromium where it can). The checks are tested on small
pages with one defect each (and a clean one); the cheapest cases, run once per session
(``--quick``, the ``quick_reports`` fixture of conftest.py), for the checks of real reports.
Screenshots are saved under the test's temporary folder and under ``.pytest_cache/screenshots`` for a look.
"""
import json
import shutil
from pathlib import Path

import pytest

from workbench.report import Report
from workbench.report.browser import check_pages, chromium_path, report_pages

FAST_CASES = ["fifth_order_isolator", "dynamic_absorber", "passive_isolators"]   # conftest.QUICK_SERIAL_CASES


def _need_browser():
    if chromium_path() is None:
        pytest.skip("no Chromium executable (Debian package 'chromium'); install it to run the browser test")
    pytest.importorskip("playwright", reason="the Python package playwright is not installed")


@pytest.fixture
def fast_reports(quick_reports):
    """The fast cases and the electrodynamic isolator (m1 = 45 kg), quick, with the index
    (the session's command-line runs, tests/conftest.py)."""
    return quick_reports


def test_html_report_renders_every_block_kind(tmp_path):
    rep = Report("all block kinds", tmp_path / "demo", intro="Inline $a_0 = \\det M$ and **bold**.")
    rep.heading("A heading with $\\Delta_2$")
    rep.equation("\\Delta_2 = a_1 a_2 - a_0 a_3", label="37")
    rep.table(["minor", "formula"], [["Δ2", "$a_1 a_2 - a_0 a_3$"]], "a caption with $x$")
    html = rep.html()
    assert html.count("<math") == 5 and "$" not in html.replace("&#x00024;", "")
    assert "math-error" not in html.split("</style>")[1]


def test_reports_open_in_chromium_with_formulas_rendered(fast_reports, tmp_path):
    _need_browser()
    pages = report_pages(fast_reports)
    assert len(pages) == len(FAST_CASES) + 2
    checks = check_pages(pages, tmp_path / "screenshots")
    keep = Path(".pytest_cache/screenshots")
    keep.mkdir(parents=True, exist_ok=True)
    for c in checks:
        assert c.ok, c.problems()
        assert c.screenshot.exists() and c.screenshot.stat().st_size > 10_000
        shutil.copy(c.screenshot, keep / c.screenshot.name)
        if c.path.name == "report.html":
            assert c.math > 0 and c.images > 0, c.problems()


def test_every_figure_of_the_fast_cases_has_labelled_axes(fast_reports):
    """Report.figure records axes without labels in report.json; the fast cases have none."""
    for name in FAST_CASES + ["electrodynamic_isolator"]:
        meta = json.loads((fast_reports / name / "report.json").read_text())
        bad = {f["name"]: f["unlabelled"] for f in meta["figures"] if f.get("unlabelled")}
        assert not bad, f"{name}: figures with unlabelled axes: {bad}"


_STYLE = "<style>body{max-width:1100px;margin:auto;font-family:sans-serif}</style>"


def _pages(tmp_path: Path) -> dict[str, Path]:
    """One clean page and one page per defect the browser check must find."""
    import latex2mathml.converter as conv
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(1, 1))
    fig.savefig(tmp_path / "small.png", dpi=100)
    plt.close(fig)
    xi, letters = conv.convert(r"\xi + \varphi_{x} + x_i"), conv.convert("xi + phix")
    bodies = {
        "clean": f"<p>{xi}</p><div style='overflow-x:auto'><div style='width:3000px'>wide, in a scroll box</div></div>"
                 "<img src='small.png'><a href='clean.html'>this page</a><code>\\sum in code</code>"
                 "<table class='claims'><tr><td>+[k(i)-k_min](e+w)</td></tr></table>",
        "wide": "<div style='width:3000px'>wider than the viewport</div>",
        "latex": "<table><tr><td>-\\sum_i C_yi z z</td><td>\\frac{a}{b} and a\\,b</td></tr></table>",
        "claim_link": "<table class='claims'><tr><td>+[k(i)-k_min]<a href='e+w'>(e+w)</a></td></tr></table>",
        "upscaled": "<img src='small.png' style='width:600px'>",
        "greek": f"<p>{letters}</p>",
        "dead_link": "<nav><a href='summary.json'>summary.json</a><a href='../index.html'>all reports</a></nav>",
    }
    out = {}
    for name, body in bodies.items():
        out[name] = tmp_path / f"{name}.html"
        out[name].write_text(f"<!doctype html><html><head><meta charset='utf-8'>{_STYLE}</head>"
                             f"<body>{body}</body></html>", encoding="utf-8")
    return out


_LATE_MS = (0, 5, 10, 20, 40, 60)


@pytest.fixture(scope="module")
def small_checks(tmp_path_factory):
    """The checks of the small pages in one browser (no screenshots: the real reports' test
    takes those): the defect pages, then pages that raise an error 0 to 60 ms after they
    loaded, each followed by the clean page again (``delayed<ms>``, ``clean_after<ms>``)."""
    _need_browser()
    tmp = tmp_path_factory.mktemp("small_pages")
    pages = _pages(tmp)
    names, paths = list(pages), list(pages.values())
    for ms in _LATE_MS:
        late = tmp / f"late{ms}.html"
        late.write_text("<!doctype html><html><head><meta charset='utf-8'></head><body><p>late</p><script>"
                        "window.addEventListener('load', () => setTimeout(() => { console.error('late error');"
                        f" throw new Error('late pageerror'); }}, {ms}));</script></body></html>", encoding="utf-8")
        names += [f"delayed{ms}", f"clean_after{ms}"]
        paths += [late, pages["clean"]]
    return dict(zip(names, check_pages(paths)))


def test_the_browser_check_finds_each_defect_on_a_small_page(small_checks):
    seen = {k: v for k, v in small_checks.items() if not k.startswith(("delayed", "clean_after"))}
    assert seen["clean"].ok, seen["clean"].problems()
    assert seen["clean"].math == 1 and seen["clean"].images == 1
    assert seen["wide"].wide_elements and not seen["wide"].ok
    assert any("\\sum" in t for t in seen["latex"].latex_text) and not seen["latex"].ok
    assert seen["claim_link"].claim_links == 1 and not seen["claim_link"].ok
    assert seen["upscaled"].upscaled_images == ["small.png"] and not seen["upscaled"].ok
    assert set(seen["greek"].greek_letters) == {"xi", "phix"} and not seen["greek"].ok
    assert len(seen["dead_link"].broken_links) == 2 and not seen["dead_link"].ok
    for name, check in seen.items():     # each defect page fails for its own defect only
        others = [p for p in check.problems().split(": ", 1)[1].split("; ") if p != "ok"]
        assert name == "clean" or len(others) == 1 + (name == "claim_link"), (name, check.problems())


def test_a_late_error_is_the_page_s_own_not_the_next_one_s(small_checks):
    """Pages share one tab: an error a page raises some time after it loaded is never
    recorded on the clean page checked next (at any of the delays), and is recorded on
    its own page when it arrives while that page is checked."""
    after = [small_checks[f"clean_after{ms}"] for ms in _LATE_MS]
    assert all(c.console_errors == [] and c.ok for c in after), [c.problems() for c in after]
    assert any("late error" in e for e in small_checks["delayed0"].console_errors) and not small_checks["delayed0"].ok


def test_a_users_report_passes_the_browser_check(tmp_path):
    _need_browser()
    rep = Report("mine", tmp_path / "own", intro="A model with $\\xi$ and $\\varphi_x$.")
    rep.table(["claim", "value"], [["+[k(i)-k_min](e+w)", 1.0]])
    rep.equation(" + ".join(f"m_{{{k}}} c_{{{k}}} L" for k in range(60)), label="1")
    rep.write()
    (check,) = check_pages([tmp_path / "own" / "report.html"])
    assert check.ok, check.problems()


def test_unlabelled_axes_are_detected():
    import matplotlib.pyplot as plt

    from workbench.report.writer import unlabelled_axes

    fig, (a, b) = plt.subplots(2, 1, sharex=True)
    a.plot([0, 1]); b.plot([0, 1])
    b.set_xlabel("t [s]"); a.set_ylabel("x [m]")
    assert unlabelled_axes(fig) == ["axes 1: y"]
    plt.close(fig)
