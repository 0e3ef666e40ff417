"""Open report pages in headless Chromium and check what a reader sees.

Used by the browser test and by ``make reports``. Every page must load with no console
error, and fails the check on:

- an image that did not load (``naturalWidth == 0``) or is shown larger than its pixel
  size (blurred);
- a formula that is not MathML: ``$$``, ``\\(``, ``\\begin{`` or ``$...$`` left in the text, a
  ``math-error`` block, or a text node outside ``<math>`` (and outside code) with a LaTeX
  command (``\\sum``, ``\\frac``, ``\\,``);
- a Greek-named symbol drawn as separate italic letters (``<mi>x</mi><mi>i</mi>`` for ξ);
- an element wider than the viewport that is not inside a scroll container;
- a link inside a claims table's cell (claim text parsed as Markdown);
- a link to a local file that does not exist.

A screenshot of each page is saved. Chromium is the system package (``/usr/bin/chromium``;
override with the environment variable ``WORKBENCH_CHROMIUM``), driven by Playwright's
Python package; no browser is downloaded.

Run as ``python -m workbench.report.browser DIR`` to check ``DIR/index.html`` and every
``DIR/*/report.html`` (screenshots in ``DIR/screenshots``).
"""
from __future__ import annotations

import os
import shutil
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable

__all__ = ["PageCheck", "chromium_path", "check_pages", "report_pages"]

_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"]

_PROBE = """(greek) => {
  const imgs = Array.from(document.images);
  const text = document.body.innerText;
  const vw = document.documentElement.clientWidth;
  const describe = e => e.tagName.toLowerCase() + (e.className && typeof e.className === 'string' ?
      '.' + e.className.split(' ')[0] : '') + ' "' + (e.textContent || '').trim().slice(0, 40) + '"';
  const scrolls = e => { for (let a = e.parentElement; a && a !== document.body; a = a.parentElement) {
      const o = getComputedStyle(a).overflowX; if (o !== 'visible') return true; } return false; };
  const wide = [];
  for (const e of document.body.querySelectorAll('*')) {
    const r = e.getBoundingClientRect();
    if ((r.right > vw + 1 || r.left < -1) && r.width > 0 && !scrolls(e)
        && !wide.some(w => w.contains(e))) wide.push(e);
  }
  const latex = [];
  const walker = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT);
  for (let n = walker.nextNode(); n; n = walker.nextNode()) {
    const p = n.parentElement;
    if (!p || p.closest('math, style, script, code, pre')) continue;
    const m = n.nodeValue.match(/\\\\(?:[A-Za-z]{2,}|[,;:!])/);
    if (m) latex.push(m[0] + ' in "' + n.nodeValue.trim().slice(0, 60) + '"');
  }
  const letters = [];
  for (const math of document.getElementsByTagName('math')) {
    for (const row of math.querySelectorAll('*')) {
      // the children of a script element are a base and its scripts (x_i), not a word
      if (/^(msub|msup|msubsup|munder|mover|munderover|mmultiscripts)$/i.test(row.tagName)) continue;
      let run = '';
      const flush = () => { if (run.length > 1 && greek.some(g => run === g || (g.length >= 3 && run.startsWith(g)
          && run.length <= g.length + 1))) letters.push(run); run = ''; };
      for (const c of row.children) {
        const t = c.textContent;
        if (c.tagName.toLowerCase() === 'mi' && t.length === 1 && /[A-Za-z]/.test(t)
            && (c.getAttribute('mathvariant') || 'italic') === 'italic') run += t; else flush();
      }
      flush();
    }
  }
  const here = document.location.href;
  const local = Array.from(document.querySelectorAll('a[href]')).map(a => a.getAttribute('href'))
      .filter(h => h && !h.startsWith('#') && !/^[a-z][a-z0-9+.-]*:/i.test(h))
      .map(h => new URL(h, here).href);
  return {images: imgs.length,
          broken: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute('src').slice(0, 80)),
          upscaled: imgs.filter(i => i.naturalWidth > 0 && (i.getBoundingClientRect().width > i.naturalWidth + 1
              || i.getBoundingClientRect().height > i.naturalHeight + 1)).map(i => i.getAttribute('src').slice(0, 80)),
          math: document.getElementsByTagName('math').length,
          math_errors: document.getElementsByClassName('math-error').length,
          raw_tex: (text.match(/\\$\\$|\\\\\\(|\\\\begin\\{/g) || []).length + (text.match(/\\$[^$\\s][^$]*\\$/g) || []).length,
          wide: wide.slice(0, 5).map(describe), latex: latex.slice(0, 5), letters: letters.slice(0, 5),
          claim_links: document.querySelectorAll('table.claims td a').length, local: local};
}"""


@dataclass
class PageCheck:
    """What the browser saw on one page.

    Attributes
    ----------
    path
        The page.
    console_errors, broken_images, upscaled_images
        Console errors; images that did not load; images shown larger than their pixels.
    images, math
        How many images and ``<math>`` elements the page has.
    math_errors, raw_tex
        Formulas the converter refused; ``$``-delimited or environment LaTeX left in the text.
    latex_text
        Text outside formulas and code with a LaTeX command (the command and its text).
    greek_letters
        Greek letter names drawn as separate italic letters inside formulas (``xi``).
    wide_elements
        Elements wider than the viewport outside any scroll container.
    claim_links
        Links inside claims tables' cells.
    broken_links
        Links to local files that do not exist.
    screenshot
        The screenshot saved, if any.
    """

    path: Path
    console_errors: list[str] = field(default_factory=list)
    images: int = 0
    broken_images: list[str] = field(default_factory=list)
    upscaled_images: list[str] = field(default_factory=list)
    math: int = 0
    math_errors: int = 0
    raw_tex: int = 0
    latex_text: list[str] = field(default_factory=list)
    greek_letters: list[str] = field(default_factory=list)
    wide_elements: list[str] = field(default_factory=list)
    claim_links: int = 0
    broken_links: list[str] = field(default_factory=list)
    screenshot: Path | None = None

    @property
    def ok(self) -> bool:
        """True when the page has none of the problems checked."""
        return not self._problems()

    def _problems(self) -> list[str]:
        out = []
        for what, v in (("console errors", self.console_errors), ("images not loaded", self.broken_images),
                        ("images shown larger than their pixels", self.upscaled_images),
                        ("LaTeX commands in the text outside formulas", self.latex_text),
                        ("Greek names drawn as separate letters", self.greek_letters),
                        ("elements wider than the page outside a scroll container", self.wide_elements),
                        ("links to missing files", self.broken_links)):
            if v:
                out.append(f"{what}: {v[:3]}")
        if self.math_errors:
            out.append(f"{self.math_errors} formulas not converted")
        if self.raw_tex:
            out.append(f"{self.raw_tex} raw LaTeX fragments in the text")
        if self.claim_links:
            out.append(f"{self.claim_links} links inside claims cells")
        return out

    def problems(self) -> str:
        """The page and its problems, on one line.

        Returns
        -------
        str
            ``"<path>: <problems>"`` (``ok`` when none).
        """
        return f"{self.path}: " + ("; ".join(self._problems()) or "ok")


def chromium_path() -> str | None:
    """The Chromium executable to drive, or None when there is none.

    Returns
    -------
    str or None
        ``WORKBENCH_CHROMIUM`` when set (None if that file does not exist), else the first
        of ``chromium``, ``chromium-browser``, ``google-chrome`` on the path.
    """
    env = os.environ.get("WORKBENCH_CHROMIUM")
    if env:
        return env if Path(env).exists() else None
    for name in ("chromium", "chromium-browser", "google-chrome"):
        found = shutil.which(name)
        if found:
            return found
    return None


def report_pages(out_dir: str | os.PathLike) -> list[Path]:
    """``out_dir/index.html`` (if any) and every ``out_dir/*/report.html``.

    Parameters
    ----------
    out_dir : path
        A reports folder.

    Returns
    -------
    list of pathlib.Path
    """
    out_dir = Path(out_dir)
    pages = sorted(out_dir.glob("*/report.html"))
    return ([out_dir / "index.html"] if (out_dir / "index.html").exists() else []) + pages


def check_pages(pages: Iterable[str | os.PathLike], screenshot_dir: str | os.PathLike | None = None,
                timeout_ms: int = 30000) -> list[PageCheck]:
    """Load each page from disk in headless Chromium (1200 x 1400 viewport); return what was
    seen on each.

    Parameters
    ----------
    pages : iterable of path
        The HTML files.
    screenshot_dir : path, optional
        Where to save a screenshot of each page (``NAME.png``: the case's folder name for a
        ``report.html``, else the page's stem).
    timeout_ms : int, optional
        How long a page may take to load.

    Returns
    -------
    list of PageCheck
        One per page, in order.

    Raises
    ------
    RuntimeError
        When no Chromium or no Playwright is available (saying which).
    """
    exe = chromium_path()
    if exe is None:
        raise RuntimeError("no Chromium executable found (install Debian's 'chromium' or set WORKBENCH_CHROMIUM)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        raise RuntimeError(f"the Python package 'playwright' is not installed ({exc})") from None
    shots = Path(screenshot_dir) if screenshot_dir else None
    if shots:
        shots.mkdir(parents=True, exist_ok=True)
    results: list[PageCheck] = []
    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=exe, args=_ARGS)
        try:
            # one tab for every page (a new tab costs about a second; navigating replaces the
            # page's whole state); its messages go to the check of the page being loaded, and
            # a blank page after each takes in the messages still on their way from it
            page = browser.new_page(viewport={"width": 1200, "height": 1400})
            page.on("console", lambda m: results[-1].console_errors.append(m.text) if m.type == "error" else None)
            page.on("pageerror", lambda e: results[-1].console_errors.append(str(e)))
            for page_path in pages:
                path = Path(page_path).resolve()
                check = PageCheck(path)
                results.append(check)
                page.goto(path.as_uri(), wait_until="load", timeout=timeout_ms)
                _record(check, page.evaluate(_PROBE, _greek_names()))
                if shots:
                    name = path.parent.name if path.name == "report.html" else path.stem
                    check.screenshot = shots / f"{name}.png"
                    page.screenshot(path=str(check.screenshot), full_page=False)
                page.goto("about:blank")
        finally:
            browser.close()
    return results


def _greek_names() -> list[str]:
    from ..symbolic.latex import GREEK_LATEX

    return sorted((g for g in GREEK_LATEX if not g.startswith("var") and len(g) > 1), key=len, reverse=True)


def _record(check: PageCheck, seen: dict) -> None:
    """Copy what the page probe saw into ``check``; local links are checked on disk."""
    from urllib.parse import unquote, urlparse

    check.images, check.broken_images, check.upscaled_images = seen["images"], seen["broken"], seen["upscaled"]
    check.math, check.math_errors, check.raw_tex = seen["math"], seen["math_errors"], seen["raw_tex"]
    check.latex_text, check.greek_letters, check.wide_elements = seen["latex"], seen["letters"], seen["wide"]
    check.claim_links = seen["claim_links"]
    for url in dict.fromkeys(seen["local"]):
        u = urlparse(url)
        if u.scheme == "file" and not Path(unquote(u.path)).exists():
            check.broken_links.append(unquote(u.path))


def main(argv: list[str] | None = None) -> int:
    """Check ``DIR/index.html`` and every ``DIR/*/report.html`` in a headless browser.

    Parameters
    ----------
    argv : list of str, optional
        ``[DIR]`` (default ``reports``); default the command line's arguments.

    Returns
    -------
    int
        The exit status: 1 when a page fails, 0 otherwise (also when no browser is available:
        the check is then skipped, with a message).
    """
    args = sys.argv[1:] if argv is None else argv
    out = Path(args[0] if args else "reports")
    try:
        checks = check_pages(report_pages(out), out / "screenshots")
    except RuntimeError as exc:
        print(f"browser check skipped: {exc}")
        return 0
    bad = [c for c in checks if not c.ok]
    for c in checks:
        print(("FAIL " if not c.ok else "ok   ") + c.problems() + f" ({c.math} formulas, {c.images} images)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
