"""Every measured time in the README names the machine it was measured on.

The development VM changed under the project (an Intel Xeon guest until 2026-12-15, an AMD
EPYC guest from 2026-12-24) and a reader's machine is a third one: a wall time, a rate or a
peak memory quoted without its machine reads as a promise. Deterministic numbers (tracking
errors, instruction counts under QEMU, log sizes) are machine-independent and are checked
digit for digit by test_readme_truth.py instead.

A "measurement" is recognised by its words (ns, µs, MB/s, frames/s, peak, took, minutes, wall
time, ...); each paragraph or table row holding one must name a machine. Fenced code, HTML
comments and the regenerated `readme_numbers` blocks are skipped.
"""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parents[2] / "README.md"

MEASUREMENT = re.compile(
    r"\d\s*(?:ns|µs)\b|MB/s|frames/s|\bfps\b|\bRSS\b|\bpeak\b|\btook\b|\btakes? about\b"
    r"|\d\s*minutes?\b|\bwall time\b|\bthroughput\b|\bCPU time\b"
)
MACHINE = re.compile(r"AMD EPYC|Intel Xeon|QEMU instruction count|CI machine")


def prose_units(text: str) -> list[str]:
    """The README's paragraphs and table rows, without code, comments and generated blocks."""
    text = re.sub(r"```.*?```", "", text, flags=re.S)
    # The generated blocks first: their markers are comments too.
    generated = r"<!-- readme_numbers: [\w-]+ -->.*?<!-- /readme_numbers -->"
    text = re.sub(generated, "", text, flags=re.S)
    text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
    units: list[str] = []
    for para in re.split(r"\n\s*\n", text):
        lines = [line for line in para.splitlines() if line.strip()]
        if lines and all(line.lstrip().startswith("|") for line in lines):
            units.extend(lines)
        elif lines:
            units.append(" ".join(lines))
    return units


def unnamed_measurements(text: str) -> list[str]:
    """The paragraphs and rows that quote a measurement and name no machine."""
    return [u for u in prose_units(text) if MEASUREMENT.search(u) and not MACHINE.search(u)]


def test_every_measurement_in_the_readme_names_its_machine() -> None:
    bad = unnamed_measurements(README.read_text(encoding="utf-8"))
    assert not bad, "README measurements without a machine:\n" + "\n".join(
        f"- {u[:160]}…" for u in bad
    )


def test_the_check_sees_a_time_without_a_machine() -> None:
    text = "Intro.\n\nThe run took 12 s.\n\n| a | 182 ns |\n| b | 182 ns on the AMD EPYC VM |\n"
    assert unnamed_measurements(text) == ["The run took 12 s.", "| a | 182 ns |"]


def test_the_check_skips_code_comments_and_generated_blocks() -> None:
    text = (
        "```sh\ntime x  # took 3 minutes\n```\n\n<!-- not tested: takes about 3 minutes -->\n\n"
        "<!-- readme_numbers: t -->\n| x | 5 ns |\n<!-- /readme_numbers -->\n"
    )
    assert unnamed_measurements(text) == []
