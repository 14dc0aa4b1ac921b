"""The README is true: its tested command blocks run, and its tables match fresh runs.

(a) Every ```sh block of the README carries `<!-- tested -->` or `<!-- not tested: REASON -->`;
each tested block runs line by line, in order, in one scratch folder (with `scripts/` linked in)
and every line must succeed. `ttwr-sim` is the binary `cargo build --release -p ttwr-sim` leaves
in `target/release/` (the test command builds it), put first on PATH.
(b) Every `<!-- readme_numbers: NAME -->` block equals its fresh regeneration by
`scripts/readme_numbers.py`, digit for digit.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path
from types import ModuleType

import pytest

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
SIM = REPO / "target" / "release" / "ttwr-sim"
SH_BLOCK = re.compile(r"(?:<!-- (tested|not tested: [^>]*\S) -->\n)?```sh\n(.*?)```", re.S)

needs_sim = pytest.mark.skipif(
    not SIM.is_file(), reason=f"{SIM} is missing: run `cargo build --release -p ttwr-sim` first"
)


def load_readme_numbers() -> ModuleType:
    """scripts/readme_numbers.py as a module (scripts/ is not a package)."""
    spec = importlib.util.spec_from_file_location(
        "readme_numbers", REPO / "scripts/readme_numbers.py"
    )
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def sh_blocks(text: str) -> list[tuple[str | None, str]]:
    """Every ```sh block of `text` as (its marker or None, its body)."""
    return [(m.group(1), m.group(2)) for m in SH_BLOCK.finditer(text)]


def commands(body: str) -> list[str]:
    """The command lines of a block: comments after `#` kept (the shell drops them), blank
    lines dropped."""
    return [
        line for line in body.splitlines() if line.strip() and not line.lstrip().startswith("#")
    ]


def test_every_shell_block_says_whether_it_is_tested() -> None:
    blocks = sh_blocks(README.read_text(encoding="utf-8"))
    assert blocks, "README has no ```sh block"
    unmarked = [body.splitlines()[0] for marker, body in blocks if marker is None]
    assert not unmarked, (
        f"```sh blocks without <!-- tested --> or <!-- not tested: why -->: {unmarked}"
    )
    assert sum(marker == "tested" for marker, _ in blocks) >= 2, "README tests almost nothing"


def test_the_marker_parser_sees_markers_and_their_absence() -> None:
    text = "<!-- tested -->\n```sh\na\n```\n```sh\nb\n```\n<!-- not tested: slow -->\n```sh\nc\n```"
    assert sh_blocks(text) == [("tested", "a\n"), (None, "b\n"), ("not tested: slow", "c\n")]
    assert commands("x  # why\n\n# only a comment\ny\n") == ["x  # why", "y"]


@needs_sim
def test_tested_readme_commands_run(tmp_path: Path) -> None:
    (tmp_path / "scripts").symlink_to(REPO / "scripts")
    env = dict(os.environ)
    # `ttwr-sim` is the freshly built binary, `python`/`python3` this interpreter, `ttwr` this
    # checkout's package.
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    (bin_dir / "ttwr-sim").symlink_to(SIM)
    for name in ("python", "python3"):
        (bin_dir / name).symlink_to(sys.executable)
    env["PATH"] = f"{bin_dir}{os.pathsep}{env.get('PATH', '')}"
    env["PYTHONPATH"] = str(REPO / "python")
    bash = shutil.which("bash") or "/bin/sh"
    out = tmp_path / "out"
    ran = 0
    try:
        # Blocks run in README order in one folder: a later block may use an earlier one's output.
        for marker, body in sh_blocks(README.read_text(encoding="utf-8")):
            if marker != "tested":
                continue
            for line in commands(body):
                done = subprocess.run(
                    [bash, "-c", f"set -o pipefail; {line}"],
                    cwd=tmp_path,
                    env=env,
                    capture_output=True,
                    text=True,
                    timeout=300,
                    check=False,
                )
                assert done.returncode == 0, f"README `{line}` failed: {done.stderr[-2000:]}"
                ran += 1
        assert ran >= 5
        # What the README says these commands leave behind.
        assert (out / "paper" / "summary.json").is_file()
        assert (out / "paper-sampled" / "summary.json").is_file()
        assert (out / "paper-case1__robust__sampled.mcap").is_file()
        assert (out / "paper-case1__robust__sampled.summary.json").is_file()
        assert (out / "recovered.mcap").is_file()
    finally:
        # The logs are about 1 GB; pytest keeps its last temporary folders.
        shutil.rmtree(out, ignore_errors=True)


@needs_sim
def test_readme_numbers_match_a_fresh_regeneration() -> None:
    readme_numbers = load_readme_numbers()
    fresh = readme_numbers.regenerate(SIM)
    text = README.read_text(encoding="utf-8")
    assert set(readme_numbers.readme_blocks(text)) == set(fresh), "README lacks a block"
    problems = readme_numbers.differences(text, fresh)
    assert not problems, (
        "\n".join(problems) + "\n(python3 scripts/readme_numbers.py --write README.md)"
    )


def test_the_check_catches_one_changed_digit() -> None:
    readme_numbers = load_readme_numbers()
    text = README.read_text(encoding="utf-8")
    quoted = readme_numbers.readme_blocks(text)
    assert "| paper-ideal | fldc | continuous | yes | 50.00 | 53.48 |" in quoted["paper-continuous"]
    altered = dict(quoted)
    altered["paper-continuous"] = quoted["paper-continuous"].replace("53.48", "53.49", 1)
    problems = readme_numbers.differences(text, altered)
    assert (
        len(problems) == 1 and "paper-continuous" in problems[0] and "+| paper-ideal" in problems[0]
    )
    assert readme_numbers.differences(text, quoted) == []
    # --write puts the fresh text in place, block and inline forms alike.
    rewritten = readme_numbers.rewrite(text, altered)
    assert readme_numbers.readme_blocks(rewritten) == altered
    assert readme_numbers.rewrite(text, quoted) == text
