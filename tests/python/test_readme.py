"""The README's Python example runs as written."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_python_example_runs() -> None:
    text = README.read_text(encoding="utf-8")
    blocks = re.findall(r"<!-- python-example -->\s*```python\n(.*?)```", text, re.S)
    assert blocks, "README has no python example"
    namespace: dict[str, object] = {}
    exec(compile(blocks[0], "README.md", "exec"), namespace)  # noqa: S102


def test_extras_are_installed_from_the_clone_not_the_package_index() -> None:
    """ttwr is not on the package index: `pip install 'ttwr[sweep]'` would look there."""
    for doc in (README, README.parent / "docs" / "sweeps.md"):
        text = doc.read_text(encoding="utf-8")
        found = re.findall(r"pip install ['\"]?ttwr\[", text)
        assert not found, f"{doc.name}: {found}: write pip install '.[extra]' from a clone"


def test_the_readme_names_the_scenarios_paper_runs() -> None:
    """`ttwr-sim paper` runs the scenarios of its golden summary: the README names those."""
    import json

    golden = (
        README.parent / "crates" / "ttwr-sim" / "tests" / "golden" / "paper-continuous.summary.json"
    )
    runs = json.loads(golden.read_text(encoding="utf-8"))
    runs = runs["runs"] if isinstance(runs, dict) else runs
    ran = {r["scenario"] for r in runs}
    text = README.read_text(encoding="utf-8")
    said = re.search(r"`ttwr-sim paper` runs the (\w+) paper scenarios \((.*?);", text, re.S)
    assert said is not None, "README no longer says which scenarios `ttwr-sim paper` runs"
    names = {
        n if n.startswith("paper-") else "paper" + n
        for n in re.findall(r"`([a-z0-9-]+)`", said.group(2))
    }
    assert names == ran, (names, ran)
    assert {"six": 6}.get(said.group(1)) == len(ran)
