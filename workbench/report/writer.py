"""The Markdown report of a case: text, LaTeX formulas, tables, figures and the claims table.

A :class:`Report` collects its content in memory and saves figures into the case's
output folder (see :mod:`workbench.report.runner` for the all-or-nothing case folder).
"""
from __future__ import annotations

import json
import math
import os
import re
import string
import warnings
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

from .claims import CLAIMS_HEADING, Claim, claim_groups, claim_row as _claim_row

import numpy as np

__all__ = ["Report", "to_jsonable", "fmt", "fill", "text_problems", "ReportWarning"]


@dataclass
class _Figure:
    name: str
    caption: str
    key: bool
    unlabelled: list = field(default_factory=list)   # "axes k: x" / "axes k: y" without a label
    problems: list = field(default_factory=list)     # what check_figure found (hidden curves, clipped text)


class ReportWarning(UserWarning):
    """A figure with a problem :func:`~workbench.plotting.check_figure` finds (a hidden curve,
    a clipped label). Text that shows a missing value is an error instead (``ValueError``,
    see :meth:`Report.text`)."""


class Report:
    """A report written to ``out_dir/report.md`` and ``report.html`` (figures as PNG beside it).

    Parameters
    ----------
    title : str
        The report's title.
    out_dir : path
        Its folder (created).
    intro : str, optional
        A first text block (Markdown).
    links : mapping of str to str, optional
        Further navigation links of ``report.html``, label -> path relative to ``out_dir``,
        to pages the caller writes (the case runner links ``summary.json`` and the index of
        all cases). The page links ``report.md`` (which :meth:`write` writes) and these,
        nothing else.
    """

    def __init__(self, title: str, out_dir: str | os.PathLike, intro: str = "",
                 links: Mapping[str, str] | None = None) -> None:
        self.title = title
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self._blocks: list[str] = []
        self._html: list[tuple[str, Any]] = []   # the same content, structured, for report.html
        self._figures: list[_Figure] = []
        self._claims: list[Claim] = []
        self._nav = [("Markdown", "report.md"), *dict(links or {}).items()]
        if intro:
            self.text(intro)

    # -- content
    def heading(self, text: str, level: int = 2) -> None:
        """A heading (plain text with ``$...$`` formulas).

        Parameters
        ----------
        text : str
            The heading.
        level : int, optional
            2 (a section) to 6.

        Raises
        ------
        ValueError
            If the heading shows a missing value (see :meth:`text`).
        """
        self._check_text("heading", text)
        self._blocks.append(f"{'#' * level} {text}")
        self._html.append(("heading", (level, text)))

    def text(self, markdown: str) -> None:
        """A paragraph of Markdown with ``$...$`` formulas.

        Parameters
        ----------
        markdown : str
            The text. Build text with values that may be missing with :func:`fill`, which
            refuses the missing value by name.

        Raises
        ------
        ValueError
            If the text shows a missing value (a ``None``, a ``nan``, an empty field such
            as ``robust: ;``; see :func:`text_problems`): the case's text is wrong, not the
            reader's reading.
        """
        self._check_text("text", markdown)
        self._blocks.append(markdown.strip())
        self._html.append(("text", markdown.strip()))

    def _check_text(self, where: str, text: str) -> None:
        if not isinstance(text, str):
            raise TypeError(f"Report.{where}: the text must be a string, got {type(text).__name__} {text!r:.60}")
        problems = text_problems(text)
        if problems:
            raise ValueError(f"Report.{where}: report {self.title!r}, block {len(self._blocks) + 1} shows a missing "
                             f"value: " + "; ".join(problems) + " (say what happened instead, or build the text "
                             "with workbench.report.fill)")

    def equation(self, latex: str, label: str = "") -> None:
        """A display formula (rendered by Markdown viewers that support ``$$``).

        Parameters
        ----------
        latex : str
            The formula.
        label : str, optional
            Its tag, e.g. "(12)".
        """
        tag = f" \\tag{{{label}}}" if label else ""
        self._blocks.append(f"$$\n{latex.strip()}{tag}\n$$")
        self._html.append(("equation", (latex.strip(), label)))

    def table(self, header: Sequence[str], rows: Iterable[Sequence[Any]], caption: str = "") -> None:
        """A table; its cells are plain text (``$...$`` marks a formula, `` `x` `` code).

        Parameters
        ----------
        header : sequence of str
            The column headers, none empty.
        rows : iterable of sequences
            The rows, each with one cell per column; numbers are formatted by :func:`fmt`.
        caption : str, optional
            The table's caption.

        Raises
        ------
        ValueError
            If a header is empty, a row has another number of cells than the header, or a
            cell is None (a missing value is the caller's error, not a blank cell: write
            "n/a" or "none" where that is what is meant).
        """
        header = [str(h) for h in header]
        empty = [k for k, h in enumerate(header) if not h.strip()]
        if empty:
            raise ValueError(f"Report.table: column {empty[0] + 1} of {header!r} has an empty header "
                             f"(name every column, e.g. the row labels' column)")
        rows = [list(r) for r in rows]
        for i, r in enumerate(rows):
            if len(r) != len(header):
                raise ValueError(f"Report.table: row {i + 1} has {len(r)} cells for {len(header)} columns "
                                 f"({', '.join(header)})")
            for j, c in enumerate(r):
                if c is None:
                    raise ValueError(f"Report.table: the cell of row {i + 1}, column {header[j]!r} is None "
                                     f"(a missing value)")
        rows = [[fmt(c) for c in r] for r in rows]
        lines = []
        if caption:
            lines.append(f"*{caption}*\n")
        lines.append("| " + " | ".join(_cell(h) for h in header) + " |")
        lines.append("|" + "|".join("---" for _ in header) + "|")
        lines += ["| " + " | ".join(_cell(c) for c in r) + " |" for r in rows]
        self._blocks.append("\n".join(lines))
        self._html.append(("table", (list(header), rows, caption)))

    def figure(self, fig, name: str, caption: str, key: bool = False, dpi: int = 120, *, tidy: bool = True) -> Path:
        """Save a matplotlib figure as ``name.png`` and reference it in the report.

        Before saving, the figure is tidied (:func:`~workbench.plotting.tidy_figure`: hidden
        curves restyled, legends moved off the data, limits widened to show every marker,
        markers on sparse sweeps) and checked (:func:`~workbench.plotting.check_figure`);
        what the check still finds is warned about (:class:`ReportWarning`) and
        recorded in ``report.json`` (the figure's ``problems``). The PNG is cut to the
        figure's content with every label (``bbox_inches="tight"``).

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The figure (closed after saving).
        name : str
            File name without extension: letters, digits, ``_`` and ``-``.
        caption : str
            The figure's caption.
        key : bool, optional
            Put the figure in the index of all cases.
        dpi : int, optional
            Resolution of the PNG.
        tidy : bool, optional
            Tidy the figure before saving (default); the check runs either way.

        Returns
        -------
        pathlib.Path
            The PNG written.

        Raises
        ------
        TypeError
            If ``fig`` is not a matplotlib Figure, ``name`` or ``caption`` not a string, or
            ``dpi`` not a positive integer.
        ValueError
            If ``name`` is empty or has other characters, or ``dpi`` is not positive.
        """
        import matplotlib.pyplot as plt
        from matplotlib.figure import Figure

        if not isinstance(fig, Figure):
            raise TypeError(f"Report.figure: fig must be a matplotlib Figure (e.g. from plt.subplots() or "
                            f"Report.axes), got {type(fig).__name__} {fig!r:.60}")
        for what, v in (("name", name), ("caption", caption)):
            if not isinstance(v, str):
                raise TypeError(f"Report.figure: {what} must be a string, got {type(v).__name__} {v!r:.60}")
        if not name.replace("_", "").replace("-", "").isalnum():
            raise ValueError(f"figure name {name!r} must be alphanumeric (with _ or -)")
        if not isinstance(dpi, (int, np.integer)) or isinstance(dpi, bool):
            raise TypeError(f"Report.figure: dpi must be a positive integer, got {type(dpi).__name__} {dpi!r}")
        if dpi <= 0:
            raise ValueError(f"Report.figure: dpi must be a positive integer, got {dpi}")
        from ..plotting import check_figure, tidy_figure

        path = self.out_dir / f"{name}.png"
        missing = unlabelled_axes(fig)
        if tidy:
            tidy_figure(fig)
        problems = check_figure(fig, tight=True)
        fig.savefig(path, dpi=dpi, bbox_inches="tight", pad_inches=0.08)
        plt.close(fig)
        if problems:
            warnings.warn(f"report {self.title!r}, figure {name!r}: " + "; ".join(problems), ReportWarning,
                          stacklevel=2)
        self._figures.append(_Figure(name, caption, key, missing, problems))
        self._blocks.append(f"![{caption}]({name}.png)\n\n*Figure: {caption}*")
        self._html.append(("figure", (f"{name}.png", caption)))
        return path

    @contextmanager
    def axes(self, name: str, caption: str, *, key: bool = False, nrows: int = 1, ncols: int = 1,
             size: tuple[float, float] | None = None, sharex: bool = False, sharey: bool = False,
             title: str = "", titles: Sequence[str] = ()):
        """A new figure's axes for ``with``; on exit the figure is saved and referenced.

        The figure is saved as ``name.png`` and referenced like :meth:`figure`. Nothing is saved
        if the block raises.

        Parameters
        ----------
        name : str
            The file name (without ``.png``).
        caption : str
            The figure's caption.
        key : bool, optional
            A key figure (shown first in the index).
        nrows, ncols : int, optional
            The grid of axes.
        size : tuple of float, optional
            Figure size [inch] (default from the grid).
        sharex, sharey : bool, optional
            Shared axes.
        title : str, optional
            The figure's title.
        titles : sequence of str, optional
            The axes' titles, in order.

        Yields
        ------
        matplotlib.axes.Axes or ndarray of Axes
            One Axes, or an array for a grid.
        """
        import matplotlib.pyplot as plt

        size = size or (6.4 * min(ncols, 2) + 0.6, 4.2 * nrows + 0.4)
        fig, ax = plt.subplots(nrows, ncols, figsize=size, sharex=sharex, sharey=sharey, squeeze=True)
        for a, t in zip(np.atleast_1d(ax).ravel(), titles):
            a.set_title(t)
        try:
            yield ax
        except BaseException:
            plt.close(fig)
            raise
        if title:
            fig.suptitle(title)
        from ..plotting import tight_layout

        tight_layout(fig)
        self.figure(fig, name, caption, key=key)

    def model_equations(self, model, caption: str = "") -> None:
        """The model's equations rendered from the model itself, not typed LaTeX.

        Its descriptor form ``E x' = F x + G u``, every entry a formula in the parameters.

        Parameters
        ----------
        model : Model
            The model.
        caption : str, optional
            A line of text before the equations.
        """
        from .equations import model_latex

        if caption:
            self.text(caption)
        for latex in model_latex(model):
            self.equation(latex)

    def params(self, model_or_params, caption: str = "Parameters") -> None:
        """The parameter table (name, value, unit, source, meaning) of a Model or of Params.

        Parameters
        ----------
        model_or_params : Model or iterable of Param
            The parameters' holder.
        caption : str, optional
            The table's caption.
        """
        params = model_or_params.params.values() if hasattr(model_or_params, "params") else model_or_params
        self.table(["parameter", "value", "unit", "source", "meaning"],
                   [[p.name, f"{p.value:.6g}", p.unit, p.source, p.description] for p in params],
                   caption)

    def claims(self, claims: Iterable[Claim]) -> None:
        """Add rows to the closing claims tables.

        Parameters
        ----------
        claims : iterable of Claim
            The claims (grouped by their reference when written, see :func:`claim_groups`).
        """
        self._claims.extend(claims)

    # -- output
    def markdown(self) -> str:
        """The report as Markdown: the blocks, then the claims tables (see :func:`claim_groups`).

        Returns
        -------
        str
        """
        parts = [f"# {self.title}", *self._blocks]
        for group in claim_groups(self._claims):
            parts.append(f"{'#' * group['level']} {group['heading']}")
            if group["intro"]:
                parts.append(group["intro"])
            if not group["rows"]:
                parts.append(group["empty"])
                continue
            head = ("| " + " | ".join(group["columns"]) + " |\n|" + "|".join("---" for _ in group["columns"]) + "|")
            rows = [f"| {_cell(r['claim'])} | {_cell(r['where'])} | {_cell(r['paper_text'])} | {_cell(r['ours'])} | "
                    f"{_cell(r['comparison_text'])} | {r['verdict_text']} | {_cell(r['reading'])} |"
                    for r in group["rows"]]
            parts.append("\n".join([head, *rows]))
        return "\n\n".join(parts) + "\n"

    def html(self) -> str:
        """The report as one self-contained HTML page (formulas as MathML, figures beside it).

        Returns
        -------
        str
            The page; its navigation links ``report.md`` and the ``links`` given to the
            report, nothing else.
        """
        from .html import render_report

        return render_report(self.title, self._html, [_claim_row(c) for c in self._claims], CLAIMS_HEADING,
                             nav=self._nav)

    def write(self) -> Path:
        """Write ``report.md``, ``report.html`` and ``report.json``.

        ``report.json`` holds the title, the figures (name, caption, key, axes without
        labels, the problems :func:`~workbench.plotting.check_figure` found) and the
        claims, for the index.

        Returns
        -------
        pathlib.Path
            ``report.md``.
        """
        path = self.out_dir / "report.md"
        path.write_text(self.markdown(), encoding="utf-8")
        (self.out_dir / "report.html").write_text(self.html(), encoding="utf-8")
        meta = {"title": self.title,
                "figures": [asdict(f) for f in self._figures],
                "claims": [_claim_row(c) for c in self._claims]}
        (self.out_dir / "report.json").write_text(json.dumps(meta, indent=1), encoding="utf-8")
        return path


def unlabelled_axes(fig) -> list[str]:
    """The axes of ``fig`` that lack an axis label.

    Colorbars and hidden axes aside; of axes sharing an x axis one label suffices, as under
    ``sharex``.

    Parameters
    ----------
    fig : matplotlib Figure
        The figure to check.

    Returns
    -------
    list of str
        ``"axes K: x"`` or ``"axes K: y"`` per missing label (empty when every axis is labelled).
    """
    out = []
    for k, ax in enumerate(fig.axes):
        if not ax.axison or ax.get_label() == "<colorbar>" or not ax.has_data():
            continue
        if not ax.get_ylabel():
            out.append(f"axes {k}: y")
        if not any(a.get_xlabel() for a in ax.get_shared_x_axes().get_siblings(ax)):
            out.append(f"axes {k}: x")
    return out


def fmt(x: Any, digits: int = 6) -> str:
    """Format a table cell: floats to ``digits`` significant digits, the rest as text.

    Parameters
    ----------
    x : object
        The value: a bool (``yes``/``no``), a float (NaN is ``n/a``), anything else as text.
    digits : int, optional
        Significant digits of a float.

    Returns
    -------
    str

    Raises
    ------
    ValueError
        If ``x`` is None: a missing value is the caller's error, never the text "None".
    """
    if x is None:
        raise ValueError("fmt: the value is None (a missing value); give the text that is meant, e.g. 'none'")
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (float, np.floating)):
        if math.isnan(x):
            return "n/a"
        return f"{x:.{digits}g}"
    return str(x)


_MD_FORMULA = re.compile(r"(\$\$.+?\$\$|(?<![\\$])\$(?!\$).+?(?<![\\$])\$|`[^`]*`)", re.S)


def _cell(x: Any) -> str:
    """A Markdown table cell: the text escaped (no link, emphasis or HTML), formulas and
    code spans as they are, ``|`` escaped everywhere."""
    parts = _MD_FORMULA.split(fmt(x).replace("\n", " "))
    out = [p if k % 2 else re.sub(r"([\\`*_\[\]<>#!])", r"\\\1", p) for k, p in enumerate(parts)]
    return "".join(out).replace("|", "\\|")


def fill(template: str, **values: Any) -> str:
    """Fill a text template whose every field is required: ``fill("at {f:.3g} N", f=x)``.

    Parameters
    ----------
    template : str
        A :meth:`str.format` template with named fields.
    **values
        The fields' values.

    Returns
    -------
    str
        The filled text.

    Raises
    ------
    ValueError
        Naming the field, if a field of the template is not given, or its value is None,
        NaN, an empty string or an empty collection (a missing value is the caller's
        error: decide what the text says then, e.g. "none up to 30 N").
    """
    fields = [f for _, f, _, _ in string.Formatter().parse(template) if f is not None]
    for f in fields:
        name = re.split(r"[.\[]", f, maxsplit=1)[0]
        if not name:
            raise ValueError(f"fill: the template {template!r:.80} has a positional field; name every field")
        if name not in values:
            raise ValueError(f"fill: the field {name!r} of the template {template!r:.80} is not given")
        v = values[name]
        if v is None or (isinstance(v, (float, np.floating)) and math.isnan(v)) or \
                (isinstance(v, (str, list, tuple, dict, set)) and len(v) == 0):
            raise ValueError(f"fill: the field {name!r} of the template {template!r:.80} has no value ({v!r})")
    return template.format(**values)


_MISSING = [(re.compile(r"(?<![\w`'\"])None(?![\w`'\"])"), "the value None"),
            (re.compile(r"(?<![\w`'\"])nan(?![\w`'\"])", re.I), "a NaN"),
            (re.compile(r"[:=]\s*[;,)]|[:=]\s*\.(?![\d.])|,\s*[;,]"), "an empty field")]


def text_problems(text: str) -> list[str]:
    """Signs of a missing value in report text: a ``None``, a ``nan``, an empty field.

    Formulas (``$...$``) and code spans are not looked at.

    Parameters
    ----------
    text : str
        The text.

    Returns
    -------
    list of str
        One line per problem found, with the text around it; empty when none.
    """
    plain = _MD_FORMULA.sub("F", text)
    out = []
    for pat, what in _MISSING:
        for m in pat.finditer(plain):
            lo, hi = max(m.start() - 30, 0), min(m.end() + 30, len(plain))
            out.append(f"{what} in ...{plain[lo:hi]}...")
    return out


def to_jsonable(obj: Any) -> Any:
    """Convert numpy scalars and arrays (and NaN/inf, which JSON lacks) to plain JSON values.

    Parameters
    ----------
    obj : object
        A value, dict, list or tuple, nested.

    Returns
    -------
    object
        The same structure in JSON types: NaN and inf become None, complex numbers
        ``{"re", "im"}``, dict keys strings.
    """
    if isinstance(obj, dict):
        return {str(k): to_jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [to_jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return to_jsonable(obj.tolist())
    if isinstance(obj, (np.bool_, bool)):
        return bool(obj)
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, complex):
        return {"re": obj.real, "im": obj.imag}
    return obj
