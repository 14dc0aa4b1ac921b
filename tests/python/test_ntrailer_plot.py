"""The N-trailer figures: a ``ttwr-sim run ntrailer-2-lemniscate`` log read back (every body,
the chain's geometry, the lateral error), its figure, the step-cost figure and bad input."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest

from ttwr.plot.ntrailer import chain_figure, read_chain_log, step_cost_figure


@pytest.fixture(scope="module")
def chain_log_path(tmp_path_factory: pytest.TempPathFactory, ttwr_sim_binary: Path) -> Path:
    out = tmp_path_factory.mktemp("ntrailer") / "n2.mcap"
    subprocess.run(
        [str(ttwr_sim_binary), "run", "ntrailer-2-lemniscate", "--out", str(out)],
        check=True,
        capture_output=True,
    )
    return out


def test_the_log_reads_back_every_body(chain_log_path: Path) -> None:
    log = read_chain_log(chain_log_path)
    assert log.scenario == "ntrailer-2-lemniscate"
    assert log.frames == ("tractor", "trailer1", "trailer2", "reference")
    assert log.hitch_rad.shape == (len(log.t_s), 2)
    # Consecutive axles are one hitch bar (0.17 m) apart at every sample.
    for a, b in [("tractor", "trailer1"), ("trailer1", "trailer2")]:
        bar = np.hypot(*(log.xy_m[a] - log.xy_m[b]).T)
        assert np.allclose(bar, 0.17, atol=1e-9)
    # /ttwr/chain (protobuf ttwr.ChainLoop) by its field names: two trailers, ψ of none past them.
    from ttwr._ttwr import CHAIN_FIELDS

    assert list(log.columns) == CHAIN_FIELDS
    assert np.all(log.columns["trailers"] == 2.0)
    assert np.array_equal(log.hitch_rad[:, 1], log.columns["psi2"])
    assert np.all(log.columns["psi3"] == 0.0)
    assert np.max(np.abs(log.columns["tau_r"])) <= 1.0
    half = log.t_s >= 60.0
    assert np.sqrt(np.mean(log.lateral_error_m[half] ** 2)) <= 0.010
    fig = chain_figure(log)
    assert len(fig.axes) == 3
    assert len(fig.axes[0].lines) == 4  # reference + 3 bodies


def test_chain_messages_decode_with_google_protobuf(chain_log_path: Path) -> None:
    """An independent reader (google.protobuf through mcap-protobuf-support, from the schema in
    the file) gives every ``/ttwr/chain`` field the Rust reader gives, bit for bit."""
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    from ttwr._ttwr import CHAIN_FIELDS

    log = read_chain_log(chain_log_path)
    with chain_log_path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        decoded = [
            (schema.name, channel.message_encoding, m)
            for schema, channel, _, m in reader.iter_decoded_messages(topics=["/ttwr/chain"])
        ]
    assert len(decoded) == len(log.t_s) > 100
    assert {(name, enc) for name, enc, _ in decoded} == {("ttwr.ChainLoop", "protobuf")}
    for field in CHAIN_FIELDS:
        theirs = np.array([getattr(m, field) for _, _, m in decoded])
        assert np.array_equal(theirs.view(np.uint64), log.columns[field].view(np.uint64)), field


def test_the_chain_summary_is_typed_and_reads_back(tmp_path: Path, ttwr_sim_binary: Path) -> None:
    """``ttwr.ntrailer.run`` gives a ``ChainSummary`` equal to the one ``ttwr-sim`` writes for the
    same run; ``to_dict`` is the file's JSON; a wrong, missing or unknown field is named, and a
    single trailer's summary is refused."""
    import json

    import ttwr
    from ttwr import ntrailer

    out = tmp_path / "n1.mcap"
    subprocess.run(
        [
            str(ttwr_sim_binary),
            "run",
            "ntrailer-1-lemniscate",
            "--mode",
            "sampled",
            "--out",
            str(out),
        ],
        check=True,
        capture_output=True,
    )
    path = out.with_suffix(".summary.json")
    from_file = ttwr.ChainSummary.read(path)
    assert from_file == ntrailer.run("ntrailer-1-lemniscate", "sampled")
    assert from_file.to_dict() == json.loads(path.read_text())
    assert (
        isinstance(from_file.steps, int) and from_file.trailers == 1 and from_file.failure is None
    )
    table = from_file.to_dict()
    for bad, match in [
        ({**table, "steps": 1.5}, r"summary field `steps`: expected int, not float"),
        ({**table, "survived": 1}, r"summary field `survived`: expected bool, not int"),
        ({k: v for k, v in table.items() if k != "tail_s"}, r"summary field `tail_s` is missing"),
        ({**table, "rms_ey": 0.0}, r"unknown summary field\(s\) \['rms_ey'\]"),
        ({**table, "failure": 3}, r"summary field `failure`: expected a string or null"),
    ]:
        with pytest.raises(ttwr.TtwrError, match=match):
            ttwr.ChainSummary.from_dict(bad)
    nan = ttwr.ChainSummary.from_dict({**table, "rms_lateral_tail_m": None})
    assert np.isnan(nan.rms_lateral_tail_m) and nan.to_dict()["rms_lateral_tail_m"] is None
    with pytest.raises(ttwr.TtwrError, match=r"summary\.json: unknown summary field"):
        ttwr.RunSummary.read(path)
    single = tmp_path / "single.json"
    single.write_text(json.dumps({"scenario": "paper-ideal", "gamma_hat": [0, 0, 0, 0]}))
    with pytest.raises(ttwr.TtwrError, match=r"single\.json: unknown summary field"):
        ttwr.ChainSummary.read(single)


def test_step_cost_figure_and_bad_input(tmp_path: Path) -> None:
    fig = step_cost_figure({1: 4.5, 2: 5.8, 3: 8.6})
    assert np.array_equal(np.asarray(fig.axes[0].lines[0].get_xdata()), [1, 2, 3])
    with pytest.raises(ValueError, match="at least one"):
        step_cost_figure({})
    not_a_log = tmp_path / "x.mcap"
    from mcap.writer import Writer

    with not_a_log.open("wb") as f:
        w = Writer(f)
        w.start()
        w.finish()  # type: ignore[no-untyped-call]
    with pytest.raises(ValueError, match=r"x\.mcap: not an N-trailer log"):
        read_chain_log(not_a_log)
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"not an mcap file at all")
    with pytest.raises(ValueError, match=r"garbage\.mcap: not a readable MCAP file"):
        read_chain_log(garbage)


def test_the_bindings_run_a_chain(tmp_path: Path) -> None:
    from ttwr import ntrailer
    from ttwr._ttwr import TtwrError

    assert ntrailer.builtin_names() == [f"ntrailer-{n}-lemniscate" for n in range(1, 6)] + [
        "ntrailer-2-reverse-circle",
        "ntrailer-3-reverse-circle",
        "ntrailer-2-reverse-park",
    ]
    log = tmp_path / "n3.mcap"
    summary = ntrailer.run("ntrailer-3-lemniscate", "sampled", log)
    assert summary.survived and summary.trailers == 3 and summary.mode == "sampled"
    assert summary.rms_lateral_last_half_m <= 0.010
    assert read_chain_log(log).frames[-2] == "trailer3"
    with pytest.raises(TtwrError, match="unknown scenario `ntrailer-9-lemniscate`"):
        ntrailer.run("ntrailer-9-lemniscate")
    with pytest.raises(TtwrError, match="unknown mode `fast`"):
        ntrailer.run("ntrailer-1-lemniscate", "fast")
