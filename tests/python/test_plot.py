"""Every figure renders (Agg) and is not blank; `python -m ttwr plot` writes them all, an
overview per scenario included, and reports each file it reads and writes."""

from __future__ import annotations

import io
import subprocess
import sys
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.image import imread

import ttwr
from ttwr import plot


def rendered_rgb(fig: Figure, dpi: int = 60) -> np.ndarray:
    """``fig`` rendered by Agg as an (h, w, 3) array of 0..255 integers."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    buf.seek(0)
    rgba = np.asarray(imread(buf, format="png"), dtype=float)
    return np.round(rgba[..., :3] * 255.0).astype(np.uint8)


def _not_blank(fig: Figure) -> None:
    img = rendered_rgb(fig, dpi=100)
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
        plot.overview(runs),
    ):
        _not_blank(fig)


def test_the_overview_has_the_path_errors_and_torques_of_every_controller() -> None:
    s = ttwr.Scenario.builtin("paper-case1").replace(duration_s=2.0)
    runs = ttwr.simulate_many([(s, c) for c in ("fldc", "rafldc-sat", "robust")])
    fig = plot.overview(runs)
    named = {str(ax.get_label()): ax for ax in fig.axes}
    assert sorted(named) == sorted(["path", "e_x", "e_y", "e_θ1", "e_θ0", "τ_right", "τ_left"])
    assert named["path"].get_xlabel() == "x [m]" and named["path"].get_ylabel() == "y [m]"
    assert named["e_θ1"].get_ylabel() == "e_θ1 [rad]"
    assert named["τ_left"].get_ylabel() == "τ_left [N·m]"
    for ax in named.values():
        labels = {str(ln.get_label()) for ln in ax.get_lines()}
        assert {"fldc", "rafldc-sat", "robust"} <= labels, ax.get_label()


def test_python_m_ttwr_plot_renders_every_figure(paper_out: Path, tmp_path: Path) -> None:
    out = tmp_path / "figs"
    done = subprocess.run(
        [sys.executable, "-m", "ttwr", "plot", str(paper_out), "--out", str(out), "--dpi", "50"],
        check=True, capture_output=True, text=True,
    )  # fmt: skip
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) == 6 * 6 and sorted(done.stdout.split()) == [str(p) for p in pngs]
    assert all(p.stat().st_size > 5_000 for p in pngs)
    assert {p.name for p in out.glob("*__overview.png")} == {
        f"{s}__overview.png" for s in {p.name.split("__")[0] for p in paper_out.glob("*.mcap")}
    }
    # stderr is not a terminal here: one progress line per log read and per file written
    progress = done.stderr.splitlines()
    logs = sorted(paper_out.glob("*.mcap"))
    assert [ln.split(" ")[-1] for ln in progress if ln.startswith("reading")] == [
        p.name for p in logs
    ]
    assert [ln.split(" ")[-1] for ln in progress if ln.startswith("drawing")] == done.stdout.split()
    assert progress[-1] == f"drawing {len(pngs)}/{len(pngs)} {done.stdout.split()[-1]}"
    bad_dpi = subprocess.run(
        [sys.executable, "-m", "ttwr", "plot", str(paper_out), "--out", str(out), "--dpi", "0"],
        capture_output=True, text=True,
    )  # fmt: skip
    assert bad_dpi.returncode == 2 and "--dpi: expected at least 1, not 0" in bad_dpi.stderr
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
    assert len(list((tmp_path / "f").glob("paper-case1__*.png"))) == 6
    assert "skipped:" in done.stderr and "paper-case3__fldc__continuous.mcap" in done.stderr
    assert "paper-case3__fldc__continuous.mcap (unreadable)" in done.stderr
    assert "1 unreadable log(s) skipped, 6 figures written" in done.stderr
    quiet = subprocess.run(
        [sys.executable, "-m", "ttwr", "plot", *args, "--quiet"], capture_output=True, text=True
    )
    assert quiet.returncode == 1
    assert not [ln for ln in quiet.stderr.splitlines() if ln.startswith(("reading", "drawing"))]
    assert "1 unreadable log(s) skipped, 6 figures written" in quiet.stderr
