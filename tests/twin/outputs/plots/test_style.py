"""Plot legends (``twin.outputs.plots.style.legend``): a team's legend up to 24 entries, a count beyond."""

from __future__ import annotations

from twin.outputs.plots.style import MAX_LEGEND_ENTRIES, legend, plt


def test_a_legend_of_dozens_of_robots_becomes_their_count() -> None:
    for n, has_legend in ((MAX_LEGEND_ENTRIES, True), (MAX_LEGEND_ENTRIES + 1, False)):
        fig, ax = plt.subplots()
        for k in range(n):
            ax.plot([0, 1], [k, k], label=f"robot {k}")
        legend(ax, fontsize=8)
        assert (ax.get_legend() is not None) == has_legend
        assert has_legend or [t.get_text() for t in ax.texts] == [f"{n} series"]
        plt.close(fig)
