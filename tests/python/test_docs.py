"""The docs cannot rot silently: every code path and function they name exists, and nothing in
the repository points outside it to the paper's private copy.

Convention of `docs/model.md`, `docs/reference.md`, `docs/control.md`, `docs/errata.md`: a code
reference is a backticked path `crates/….rs`, a colon, then backticked names up to the end of the
sentence (`. `), a `;` or the next path. A name `f` must appear as `fn f` in that file; a name
`Type::f` needs `fn f` and a `struct`, `enum` or `trait` `Type` there.
"""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

import ttwr

REPO = Path(__file__).resolve().parents[2]
EQUATION_DOCS = ("docs/model.md", "docs/reference.md", "docs/control.md", "docs/errata.md")
PATH_SPAN = re.compile(r"`(crates/[\w./-]+\.rs)`:(.*?)(?=`crates/|;|\.\s|\.$|\n\n|\Z)", re.S)
NAME = re.compile(r"`([A-Za-z_]\w*(?:::[A-Za-z_]\w*)?)`")
ANY_CRATES_PATH = re.compile(r"`(crates/[\w./-]+)`")
# Built from pieces so that this file does not match itself.
FORBIDDEN = ("shared" + "/paper", "ERRATA" + ".md", "../" + "shared/")
SKIPPED_DIRS = {".git", "target", ".venv", "out", "__pycache__", ".hypothesis", ".pytest_cache"}


def code_references(text: str) -> list[tuple[str, str]]:
    """Every (path, name) a doc names under the convention above."""
    refs: list[tuple[str, str]] = []
    for m in PATH_SPAN.finditer(text):
        refs.extend((m.group(1), name) for name in NAME.findall(m.group(2)))
    return refs


def missing_reason(path: str, name: str) -> str | None:
    """Why `name` is not found in `path` (a repository-relative file), or None if it is."""
    file = REPO / path
    if not file.is_file():
        return f"{path}: no such file"
    source = file.read_text(encoding="utf-8")
    owner, _, function = name.rpartition("::")
    if not re.search(rf"\bfn\s+{re.escape(function)}\b", source):
        return f"{path}: no `fn {function}` (named as `{name}`)"
    # The owner is defined there, or has an `impl` block there (Rust lets a type's methods live
    # in another file of its crate, as the flatness map's `Reference::at` does).
    defined = rf"\b(struct|enum|trait)\s+{re.escape(owner)}\b"
    implemented = rf"\bimpl\b[^{{;]*\b{re.escape(owner)}\b[^{{;]*\{{"
    if owner and not (re.search(defined, source) or re.search(implemented, source)):
        return f"{path}: no type `{owner}` (named as `{name}`)"
    return None


def repository_files() -> list[Path]:
    """The files of the checkout: git's tracked and unignored files, or a walk without the
    build and cache folders where git is unavailable."""
    try:
        listed = subprocess.run(
            ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
            cwd=REPO,
            capture_output=True,
            check=True,
        ).stdout.decode()
        return [REPO / p for p in listed.split("\0") if p and (REPO / p).is_file()]
    except (OSError, subprocess.CalledProcessError):
        return [
            p
            for p in REPO.rglob("*")
            if p.is_file() and not SKIPPED_DIRS.intersection(p.relative_to(REPO).parts)
        ]


@pytest.mark.parametrize("doc", EQUATION_DOCS)
def test_every_function_a_doc_names_exists(doc: str) -> None:
    refs = code_references((REPO / doc).read_text(encoding="utf-8"))
    assert len(refs) >= 8, f"{doc} names almost no code: the convention may have changed"
    problems = [r for r in (missing_reason(p, n) for p, n in refs) if r]
    assert not problems, f"{doc}:\n" + "\n".join(problems)


def test_every_crates_path_in_readme_and_docs_exists() -> None:
    docs = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
    missing = [
        f"{doc.relative_to(REPO)}: {path}"
        for doc in docs
        for path in ANY_CRATES_PATH.findall(doc.read_text(encoding="utf-8"))
        if not (REPO / path).exists()
    ]
    assert not missing, "\n".join(missing)


def test_the_checker_finds_a_renamed_function_and_type() -> None:
    text = (
        "Code: `crates/ttwr-core/src/kinematics.rs`: `s_matrix`, `no_such_fn` (1);"
        " `crates/ttwr-core/src/dynamics.rs`: `NoSuchType::new`, `Reduced::dagger`. Later"
        " `not_a_reference`."
    )
    refs = code_references(text)
    assert refs == [
        ("crates/ttwr-core/src/kinematics.rs", "s_matrix"),
        ("crates/ttwr-core/src/kinematics.rs", "no_such_fn"),
        ("crates/ttwr-core/src/dynamics.rs", "NoSuchType::new"),
        ("crates/ttwr-core/src/dynamics.rs", "Reduced::dagger"),
    ]
    reasons = [missing_reason(p, n) for p, n in refs]
    assert reasons[0] is None and reasons[3] is None
    assert reasons[1] is not None and "no `fn no_such_fn`" in reasons[1]
    assert reasons[2] is not None and "no type `NoSuchType`" in reasons[2]
    assert missing_reason("crates/nope.rs", "f") == "crates/nope.rs: no such file"
    # A method in an `impl` block of a file that does not define its type is found there, and
    # only there: `Reference::at` is the flatness map's, in flatness.rs, not in reference.rs.
    assert missing_reason("crates/ttwr-core/src/flatness.rs", "Reference::at") is None
    assert missing_reason("crates/ttwr-core/src/reference.rs", "Reference::at") is not None
    assert missing_reason("crates/ttwr-core/src/flatness.rs", "Reduced::at") is not None


def test_docs_cite_the_paper_by_title() -> None:
    title = "Robust Adaptive Controller for a Tractor–Trailer Mobile Robot"
    for doc in EQUATION_DOCS:
        assert title in (REPO / doc).read_text(encoding="utf-8"), doc


def test_nothing_points_outside_the_repository_to_the_paper() -> None:
    files = repository_files()
    assert len(files) > 50, "the repository listing looks wrong"
    hits: list[str] = []
    for file in files:
        try:
            text = file.read_text(encoding="utf-8")
        except (UnicodeDecodeError, OSError):
            continue  # binary files (figures, the compiled extension) cite nothing
        hits.extend(f"{file.relative_to(REPO)}: {word}" for word in FORBIDDEN if word in text)
    assert not hits, "cite the paper by its title instead:\n" + "\n".join(hits)


def wrap(angle_rad: float) -> float:
    """An angle wrapped to (−π, π]."""
    return angle_rad - 2 * math.pi * math.ceil((angle_rad - math.pi) / (2 * math.pi))


def test_the_conventions_the_docs_state_hold_in_the_code() -> None:
    # docs/control.md (12)–(13), E11: e = (e_x, e_y, e_θ1, e_θ0) in the reference trailer's
    # frame, angles wrapped; (15) z3 = tan e_θ1; (19) V1 with k2 = 35; E10: ‖q‖ of (58) with
    # wrapped angles, β1 = 1000.
    t = 7.0
    ref = ttwr.evaluate(t, [0.4, 0.0, 1.6, 1.6], [0.0, 0.0]).ref
    de_x, de_y, de1, de0 = 0.01, -0.02, 0.3, -0.2
    c, s = math.cos(ref.th1r), math.sin(ref.th1r)
    q = [
        ref.xr + c * de_x - s * de_y,
        ref.yr + s * de_x + c * de_y,
        ref.th1r + de1 + 2 * math.pi,  # a full turn more: the error must not see it
        ref.th0r + de0,
    ]
    step = ttwr.evaluate(t, q, [0.05, 0.1])
    np.testing.assert_allclose(step.e, [de_x, de_y, de1, de0], atol=1e-12)
    z = np.asarray(step.z)
    assert z[2] == pytest.approx(math.tan(de1), abs=1e-12)
    v1 = 0.5 * (z[0] ** 2 + z[1] ** 2 + z[2] ** 2 + z[3] ** 2 / 35.0)
    assert step.V1 == pytest.approx(v1, rel=1e-12)
    q_wrapped = np.array([q[0], q[1], wrap(q[2]), wrap(q[3])])
    eps_norm = float(np.linalg.norm(step.eps))
    gamma1_dot = step.gamma_dot[1]
    assert gamma1_dot == pytest.approx(1000.0 * float(np.linalg.norm(q_wrapped)) * eps_norm)
