"""Every figure renders (Agg) and is not blank; `python -m ttwr plot` writes them all."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg

import ttwr
from ttwr import plot


def _not_blank(fig) -> None:  # type: ignore[no-untyped-def]
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[..., :3]
    # a blank figure is one colour; a real plot has lines in several colours
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 50
    for ax in fig.axes:
        assert ax.get_xlabel() and ax.get_ylabel(), "axes must be labelled with units"
        assert "[" in ax.get_ylabel()


def test_each_figure_renders_from_results() -> None:
    s = ttwr.Scenario.builtin("paper-case1").replace(duration_s=4.0)
    runs = ttwr.simulate_many([(s, c) for c in ("fldc", "rafldc", "rafldc-sat")])
    for fig in (
        plot.path(runs),
        plot.tracking(runs),
        plot.errors(runs),
        plot.torques(runs),
        plot.estimates(runs),
    ):
        _not_blank(fig)


def test_python_m_ttwr_plot_renders_every_figure(paper_out: Path, tmp_path: Path) -> None:
    out = tmp_path / "figs"
    done = subprocess.run(
        [sys.executable, "-m", "ttwr", "plot", str(paper_out), "--out", str(out), "--dpi", "50"],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) == 6 * 5 and len(done.stdout.splitlines()) == 30
    assert all(p.stat().st_size > 5_000 for p in pngs)
    bad = subprocess.run(
        [sys.executable, "-m", "ttwr", "plot", str(tmp_path / "nope")],
        capture_output=True,
        text=True,
    )
    assert bad.returncode == 2 and "not a folder" in bad.stderr


def test_a_figure_is_replaced_whole_or_not_at_all(tmp_path: Path) -> None:
    import matplotlib.pyplot as plt

    fig = plt.figure()
    fig.add_subplot().plot([0, 1], [1, 0])
    target = tmp_path / "f.png"
    plot.save(fig, target, dpi=30)
    before = target.read_bytes()

    class Broken:
        def savefig(self, fname: Path, **kw: object) -> None:
            Path(fname).write_bytes(b"half a png")
            raise KeyboardInterrupt

    try:
        plot.save(Broken(), target)
    except KeyboardInterrupt:
        pass
    assert target.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.png"]


def test_plot_renders_every_readable_log_and_lists_the_others(
    paper_out: Path, tmp_path: Path
) -> None:
    import shutil

    folder = tmp_path / "logs"
    folder.mkdir()
    for p in sorted(paper_out.glob("paper-case1__*.mcap")):
        shutil.copy(p, folder / p.name)
    (folder / "paper-case3__fldc__continuous.mcap").write_bytes(b"not a log at all")
    args = [str(folder), "--out", str(tmp_path / "f"), "--dpi", "40"]
    done = subprocess.run(
        [sys.executable, "-m", "ttwr", "plot", *args], capture_output=True, text=True
    )
    assert done.returncode == 1, done.stderr
    assert len(list((tmp_path / "f").glob("paper-case1__*.png"))) == 5
    assert "skipped:" in done.stderr and "paper-case3__fldc__continuous.mcap" in done.stderr
    assert "1 unreadable log(s) skipped, 5 figures written" in done.stderr
