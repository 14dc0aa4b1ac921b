"""The committed fuzz corpus stays small: minimised by `scripts/fuzz.sh` (`cargo fuzz cmin`,
edges only), it is a seed set, not an archive of every input a fuzzer ever kept. 3,078 files
(15 MB) were committed before it was first minimised; 765 files (3.1 MB) reach the same edges."""

from __future__ import annotations

from pathlib import Path

import pytest

CORPUS = Path(__file__).resolve().parents[2] / "fuzz" / "corpus"
TARGETS = ("scenario_toml", "mcap_reader", "controller_update", "plant_step")
# A few fuzzing sessions of growth above the minimised sizes (592 / 82 / 72 / 19 files), then
# scripts/fuzz.sh minimises again; a corpus committed without minimising is several times this.
MAX_FILES = 1000
MAX_BYTES = 4 << 20
# scripts/fuzz.sh runs libFuzzer with -max_len=65536: a longer input was not made by it.
MAX_INPUT_BYTES = 65536


def test_every_fuzz_target_has_a_corpus_folder_and_no_other_folder_is_there() -> None:
    assert sorted(p.name for p in CORPUS.iterdir()) == sorted(TARGETS)


@pytest.mark.parametrize("target", TARGETS)
def test_a_targets_corpus_is_minimised_size(target: str) -> None:
    files = [p for p in (CORPUS / target).iterdir() if p.is_file()]
    assert files, f"{target}: an empty corpus"
    total = sum(p.stat().st_size for p in files)
    assert len(files) <= MAX_FILES, f"{target}: {len(files)} inputs; run scripts/fuzz.sh --cmin"
    assert total <= MAX_BYTES, f"{target}: {total} bytes; run scripts/fuzz.sh --cmin"
    longest = max(files, key=lambda p: p.stat().st_size)
    assert longest.stat().st_size <= MAX_INPUT_BYTES, f"{longest}: longer than -max_len"
