"""workbench.plotting: the figure checks on deliberately bad figures, and their repairs."""
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from workbench.plotting import (check_figure, distinguish_curves, hidden_lines, include_markers,  # noqa: E402
                                mark_sparse_sweeps, place_legend, sweep_style, tidy_figure)

X = np.linspace(0.0, 1.0, 200)


@pytest.fixture(autouse=True)
def _close():
    yield
    plt.close("all")


def _clean():
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(X, X ** 2, label="a")
    ax.plot(X, 0.5 + 0.4 * X, label="b")
    ax.set_ylim(-1.5, 1.5)
    ax.legend(loc="lower right")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    fig.tight_layout()
    return fig, ax


def test_a_clean_figure_has_no_problem():
    fig, _ = _clean()
    assert check_figure(fig) == []


def test_a_curve_under_another_is_found_and_restyled():
    fig, ax = _clean()
    ax.plot(X, X ** 2, label="a again")            # drawn over "a", same pixels
    ax.legend(loc="lower right")
    problems = check_figure(fig)
    assert any("'a'" in p and "does not show" in p and "'a again'" in p for p in problems), problems
    assert [ln.get_label() for ln, _ in hidden_lines(ax)] == ["a"]
    assert distinguish_curves(ax) == 1
    assert hidden_lines(ax) == [] and check_figure(fig) == []
    assert ax.get_lines()[2].get_linestyle() != "-" and ax.get_lines()[0].get_marker() not in ("None", "")


def test_a_curve_beside_another_is_not_hidden():
    fig, ax = _clean()
    ax.plot(X, X ** 2 + 0.05, label="shifted")     # about 10 px apart: both show
    ax.legend(loc="lower right")
    assert hidden_lines(ax) == []


def test_a_thin_curve_over_a_thick_one_leaves_it_visible():
    fig, ax = plt.subplots()
    ax.plot(X, X, lw=4, label="thick")
    ax.plot(X, X, lw=1, label="thin")
    assert hidden_lines(ax) == []


def test_a_curve_outside_the_limits_is_a_hidden_entry():
    fig, ax = _clean()
    ax.plot(X, X + 10.0, label="far away")
    ax.legend(loc="lower right")
    assert any("'far away'" in p and "outside the axes" in p for p in check_figure(fig))


def test_a_legend_over_the_data_is_found_and_moved():
    fig, ax = plt.subplots(figsize=(5, 4))
    for k in range(6):
        ax.plot(X, np.sin(6 * X + k), label=f"curve {k}")
    ax.legend(loc="center")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    fig.tight_layout()
    assert any("legend covers data" in p for p in check_figure(fig))
    place_legend(ax)
    assert not any("legend" in p for p in check_figure(fig, tight=True))


def test_a_legend_moved_outside_avoids_the_neighbour_axes():
    fig, (a, b) = plt.subplots(1, 2, figsize=(9, 3.5))
    for ax in (a, b):
        for k in range(5):
            ax.plot(X, np.sin(6 * X + k), label=f"curve {k}")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    a.legend(loc="center")
    fig.tight_layout()
    place_legend(a)
    assert not any("axes 0" in p and "legend" in p for p in check_figure(fig, tight=True))


def test_markers_cut_by_the_edge_are_found_and_the_limits_widened():
    fig, ax = _clean()
    ax.scatter([1.0], [1.0], s=200, marker="*", label="optimum", zorder=5)
    ax.set_xlim(0.0, 1.0)
    ax.legend(loc="lower right")
    assert any("cut by the axes' edge" in p for p in check_figure(fig))
    assert include_markers(ax)
    assert ax.get_xlim()[1] > 1.0 and check_figure(fig) == []


def test_markers_drawn_outside_are_found():
    fig, ax = _clean()
    ax.plot([1.3], [0.0], "o", clip_on=False, label="beyond")
    ax.set_xlim(0.0, 1.0)
    assert any("drawn outside the axes" in p for p in check_figure(fig))


def test_labels_longer_than_their_axes_and_cut_text_are_found():
    fig, ax = plt.subplots(figsize=(4, 1.5))
    ax.plot(X, X)
    ax.set_ylabel("a relative half-width that is far too long for this axes")
    ax.set_xlabel("x")
    problems = check_figure(fig)
    assert any("y label" in p and "longer than the axes" in p for p in problems)
    assert any("cut at the figure's edge" in p for p in problems)
    assert not any("cut at the figure's edge" in p for p in check_figure(fig, tight=True))


def test_sparse_sweeps_get_markers_and_dense_ones_not():
    fig, ax = plt.subplots()
    ax.plot([1, 2, 5, 10, 30], [1.0, 1.1, 2.0, 2.2, 2.3], label="five amplitudes")
    ax.plot(X, X ** 2, label="dense")
    ax.plot([0, 1], [0, 1], label="straight")
    assert mark_sparse_sweeps(ax) == 1
    assert ax.get_lines()[0].get_marker() == "o" and ax.get_lines()[1].get_marker() in ("None", "")
    assert sweep_style(5)["marker"] == "o" and sweep_style(100) == {}


def test_tidy_repairs_a_bad_figure():
    fig, ax = plt.subplots(figsize=(6, 4))
    for k in range(4):
        ax.plot(X, np.sin(3 * X + k), label=f"c{k}")
    ax.plot(X, np.sin(3 * X + 3), label="same as c3")
    ax.scatter([1.0], [np.sin(3.0)], s=150, marker="*", label="optimum")
    ax.set_xlim(0.0, 1.0)
    ax.legend(loc="center")
    ax.set_xlabel("x")
    ax.set_ylabel("y")
    fig.tight_layout()
    assert len(check_figure(fig, tight=True)) >= 3
    done = tidy_figure(fig)
    assert done and check_figure(fig, tight=True) == []


def test_check_figure_refuses_what_is_not_a_figure():
    with pytest.raises(TypeError, match="Figure"):
        check_figure(plt.subplots()[1])


def test_three_coinciding_curves_all_show_after_the_repair():
    fig, ax = plt.subplots()
    for k in range(3):
        ax.plot(X, np.sin(3 * X), label=f"corner {k + 1}")
    ax.legend(loc="lower left")
    assert len(hidden_lines(ax)) == 2
    distinguish_curves(ax)
    assert hidden_lines(ax) == []
    kept = [ln.get_markevery() for ln in ax.get_lines()[:2]]
    assert kept[0] != kept[1]                                    # their markers do not sit on each other


def _best_legend_over_a_mesh():
    fig, ax = plt.subplots(figsize=(6, 4))
    f = np.geomspace(0.1, 100.0, 120)
    ax.pcolormesh(f, np.linspace(0.0, 1.0, 40), np.random.default_rng(0).random((39, 119)), shading="flat",
                  cmap="Greys", alpha=0.2)
    ax.plot(f, 0.9 - 0.8 * np.log10(f / 0.1) / 3.0, label="falling")
    ax.set_xscale("log")
    ax.legend(loc="best")
    fig.tight_layout()
    return fig, ax


def test_tidy_fixes_a_best_legend_where_matplotlib_puts_it():
    """Later draws (the check, the PNG) do not search for "best" again: the legend is fixed at
    the place matplotlib's own search picks on the same figure, and the saved figure shows
    it there."""
    fig, ax = _best_legend_over_a_mesh()
    ref, ref_ax = _best_legend_over_a_mesh()              # matplotlib's own choice, untouched
    ref.canvas.draw()
    want = ref_ax.get_legend().get_window_extent(ref.canvas.get_renderer()).bounds
    tidy_figure(fig)
    leg = ax.get_legend()
    assert leg._loc != 0
    fig.canvas.draw()
    assert leg.get_window_extent(fig.canvas.get_renderer()).bounds == want
    assert check_figure(fig) == []


def test_a_best_legend_is_searched_again_where_the_limits_were_widened():
    fig, ax = _best_legend_over_a_mesh()
    ax.plot([100.0], [1.0], "o", markersize=12, label="edge")  # cut by the corner: the limits widen
    ax.legend(loc="best")
    assert "limits widened" in " ".join(tidy_figure(fig))
    assert ax.get_legend()._loc == 0


def test_the_layout_without_the_best_legends_search_is_the_same_layout():
    """A legend at "best" inside its axes cannot move the axes: matplotlib's own
    tight_layout (legend included) puts every axes at the same place."""
    from workbench.plotting import tight_layout

    figs = []
    for ours in (False, True):
        fig, axs = plt.subplots(1, 2, figsize=(9, 4))
        for ax in axs:
            ax.plot(X, np.sin(6 * X), label="a long label for the legend")
            ax.set_xlabel("x [m]")
            ax.legend(loc="best")
        axs[1].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0))   # outside: it takes part
        tight_layout(fig) if ours else fig.tight_layout()
        figs.append([ax.get_position().bounds for ax in axs])
        assert all(ax.get_legend().get_in_layout() for ax in axs)
    assert figs[0] == figs[1]


def test_a_best_legend_larger_than_its_axes_takes_part_in_the_layout():
    from workbench.plotting import tight_layout

    figs = []
    for ours in (False, True):
        fig, axs = plt.subplots(1, 2, figsize=(6, 3))
        for ax in axs:
            ax.plot(X, X, label="a label much longer than the narrow axes it belongs to")
            ax.legend(loc="best")
        tight_layout(fig) if ours else fig.tight_layout()
        figs.append([ax.get_position().bounds for ax in axs])
    assert figs[0] == figs[1]
