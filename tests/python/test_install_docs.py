"""Every `cargo install` the docs show uses `--locked`.

Without `--locked`, `cargo install` ignores Cargo.lock and resolves the newest semver-compatible
dependencies of the day: a build that can differ from the tested one, and can need a newer
toolchain than the crates' rust-version. The README, docs/, the scripts and the examples are read
as text, so a command written in prose, a code block or a comment all count.
"""

from __future__ import annotations

import re
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
# One command: from `cargo install` up to the end of its line, code span, shell statement or
# comment (a `--locked` in the comment after a command does not count).
CARGO_INSTALL = re.compile(r"cargo\s+install\b[^\n`;|&)\"'#]*")
DOC_GLOBS = ("README.md", "docs/**/*.md", "scripts/*", "examples/**/*", "CONTRIBUTING.md")


def unlocked(text: str) -> list[str]:
    """Every `cargo install ...` command of `text` that lacks `--locked`."""
    return [
        m.group(0).strip() for m in CARGO_INSTALL.finditer(text) if "--locked" not in m.group(0)
    ]


def documents() -> list[Path]:
    found = {p for glob in DOC_GLOBS for p in REPO.glob(glob) if p.is_file()}
    return sorted(found)


def test_the_parser_tells_locked_from_unlocked_installs() -> None:
    text = (
        "run `cargo install --path crates/ttwr-sim` first\n"
        "cargo install --locked --path crates/ttwr-sim   # into ~/.cargo/bin\n"
        "cargo install --path crates/ttwr-sim   # not --locked\n"
        "needs `cargo install cargo-fuzz`; then cargo install --path x --locked\n"
        '"cargo install foo" && cargo  install  bar\n'
    )
    assert unlocked(text) == [
        "cargo install --path crates/ttwr-sim",
        "cargo install --path crates/ttwr-sim",
        "cargo install cargo-fuzz",
        "cargo install foo",
        "cargo  install  bar",
    ]


def test_every_cargo_install_is_locked() -> None:
    docs = documents()
    assert REPO / "README.md" in docs and any(p.parent.name == "docs" for p in docs)
    found = {
        str(p.relative_to(REPO)): bad
        for p in docs
        if (bad := unlocked(p.read_text(encoding="utf-8", errors="replace")))
    }
    assert found == {}, f"add --locked to: {found}"
