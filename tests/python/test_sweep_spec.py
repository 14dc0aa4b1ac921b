"""Sweep descriptions: the TOML of the issue as written, grids and draws, product and zip,
stable keys, and errors before anything runs that name the field."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import ttwr
from ttwr.sweep import Axis, SweepSpec, run_key

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "sweeps"

SHORT = {"duration_s": 2.0}


def test_the_issue_spec_is_accepted_as_written_and_gives_24_runs() -> None:
    spec = SweepSpec.from_toml(EXAMPLES / "issue.toml")
    runs = spec.runs()
    assert len(runs) == 24
    assert {r.controller for r in runs} == {"fldc", "rafldc-sat"}
    assert sorted({r.values["disturbance.amplitude"] for r in runs}) == [0.0, 0.2, 0.4, 0.65]
    masses = sorted({r.values["plant.m0_kg"] for r in runs})
    assert len(masses) == 3 and all(0.7 <= m <= 1.1 for m in masses)
    assert all(r.scenario["duration_s"] == 30.0 for r in runs)
    # The swept value reaches the resolved scenario; the controller's model is left nominal.
    r = runs[5]
    assert r.scenario["plant"]["m0_kg"] == r.values["plant.m0_kg"]
    assert r.scenario["controller"]["params"]["m0_kg"] == 0.9
    assert r.scenario["disturbance"]["amplitude"] == r.values["disturbance.amplitude"]
    assert len({r.key for r in runs}) == 24


def test_same_spec_same_draws_and_keys_other_seed_other_draws() -> None:
    text = (EXAMPLES / "issue.toml").read_text()
    a, b = SweepSpec.from_toml(text).runs(), SweepSpec.from_toml(text).runs()
    assert [r.key for r in a] == [r.key for r in b]
    c = SweepSpec.from_toml(text.replace("seed = 7", "seed = 8")).runs()
    assert {r.values["plant.m0_kg"] for r in a} != {r.values["plant.m0_kg"] for r in c}


def test_key_hashes_scenario_controller_mode() -> None:
    s = ttwr.Scenario.builtin("paper-case1").to_dict()
    k = run_key(s, "fldc", "continuous")
    assert k == run_key(dict(s), "fldc", "continuous") and len(k) == 16
    assert k != run_key(s, "rafldc-sat", "continuous")
    assert k != run_key(s, "fldc", "sampled")
    assert k != run_key({**s, "duration_s": 49.0}, "fldc", "continuous")


def test_grids_and_distributions() -> None:
    assert Axis("p", "linspace", (0.0, 1.0, 3)).values(0, 0) == [0.0, 0.5, 1.0]
    assert Axis("p", "logspace", (-3.0, -1.0, 3)).values(0, 0) == pytest.approx([1e-3, 1e-2, 0.1])
    u = Axis("p", "uniform", (2.0, 3.0), samples=500).values(1, 0)
    assert len(u) == 500 and 2.0 <= min(u) and max(u) <= 3.0
    n = np.array(Axis("p", "normal", (5.0, 0.1), samples=2000).values(1, 0))
    assert abs(n.mean() - 5.0) < 0.02 and abs(n.std() - 0.1) < 0.01
    lu = np.log10(Axis("p", "loguniform", (1e-3, 1e-1), samples=2000).values(1, 0))
    assert -3.0 <= lu.min() and lu.max() <= -1.0 and abs(lu.mean() + 2.0) < 0.05
    # An axis's draws depend on its own seed, not on the sweep's, when it has one.
    own = Axis("p", "uniform", (0.0, 1.0), samples=3, seed=11)
    assert own.values(1, 0) == own.values(2, 5)
    assert Axis("p", "uniform", (0.0, 1.0), samples=3).values(1, 0) != own.values(1, 0)


def test_zip_pairs_axes_and_product_crosses_them() -> None:
    axes = [
        {"path": "disturbance.amplitude", "values": [0.1, 0.2, 0.3]},
        {"path": "controller.sample_period_s", "linspace": [0.01, 0.03, 3]},
    ]
    base = {"scenario": "paper-case1", "set": SHORT, "axes": axes}
    assert len(SweepSpec.from_dict(base).runs()) == 9
    zipped = SweepSpec.from_dict({**base, "combine": "zip"}).runs()
    pairs = [
        (r.values["disturbance.amplitude"], r.values["controller.sample_period_s"]) for r in zipped
    ]
    assert np.allclose(pairs, [(0.1, 0.01), (0.2, 0.02), (0.3, 0.03)])
    with pytest.raises(ttwr.TtwrError, match="one length"):
        SweepSpec.from_dict(
            {**base, "combine": "zip", "axes": [axes[0], {**axes[1], "linspace": [0.01, 0.03, 2]}]}
        ).points()


def test_vector_fields_elements_and_relative_axes() -> None:
    spec = SweepSpec.from_dict(
        {
            "scenario": "paper-case1",
            "axes": [
                {"path": "initial.q", "values": [[0.0, 0.0, 1.0, 1.0], [0.1, 0.0, 1.0, 1.1]]},
                {"path": "plant.i0_kgm2", "values": [0.7, 1.3], "relative": True},
                {"path": "initial.u[0]", "values": [0.05]},
            ],
        }
    )
    runs = spec.runs()
    assert len(runs) == 4
    assert runs[0].scenario["initial"]["q"] == [0.0, 0.0, 1.0, 1.0]
    assert runs[0].scenario["plant"]["i0_kgm2"] == pytest.approx(0.7 * 0.0035)
    assert runs[0].values["plant.i0_kgm2"] == runs[0].scenario["plant"]["i0_kgm2"]
    assert runs[3].scenario["initial"]["u"] == [0.05, 0.0]


@pytest.mark.parametrize(
    ("axis", "message"),
    [
        (
            {"path": "controller.sample_time_s", "values": [0.01]},
            "unknown scenario field `controller.sample_time_s`; did you mean "
            "`controller.sample_period_s`",
        ),
        ({"path": "plant.m0", "values": [1.0]}, "unknown scenario field `plant.m0`"),
        ({"path": "initial.q[9]", "values": [1.0]}, "unknown scenario field `initial.q\\[9\\]`"),
        ({"path": "plant.m0_kg", "values": [-1.0]}, "plant.m0_kg = -1.0.*`plant`.*m0_kg"),
        (
            {"path": "controller.phi", "uniform": [-1.0, -0.5], "samples": 2},
            "invalid scenario field `controller.phi`",
        ),
        ({"path": "plant.m0_kg", "uniform": [1.0, 0.5], "samples": 2}, "low <= high"),
        ({"path": "plant.m0_kg", "uniform": [0.5, 1.0]}, "`samples` must be"),
        ({"path": "plant.m0_kg", "values": [1.0], "linspace": [0, 1, 2]}, "exactly one of"),
        ({"path": "plant.m0_kg", "value": [1.0]}, "unknown keys \\['value'\\]"),
        ({"path": "plant..m0_kg", "values": [1.0]}, "invalid scenario field path"),
    ],
)
def test_bad_axes_are_errors_before_anything_runs(axis: dict[str, object], message: str) -> None:
    with pytest.raises(ttwr.TtwrError, match=message):
        SweepSpec.from_dict({"scenario": "paper-case1", "axes": [axis]}).runs()


def test_bad_top_level_keys_name_the_key_and_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.toml"
    bad.write_text('scenario = "paper-case1"\ncontroler = ["fldc"]\n')
    with pytest.raises(ttwr.TtwrError, match=r"bad\.toml: sweep: unknown keys \['controler'\]"):
        SweepSpec.from_toml(bad)
    bad.write_text('controllers = ["pid"]\n')
    with pytest.raises(ttwr.TtwrError, match="unknown controller `pid`"):
        SweepSpec.from_toml(bad)
    bad.write_text("seed = \n")
    with pytest.raises(ttwr.TtwrError, match="not valid TOML"):
        SweepSpec.from_toml(bad)
    with pytest.raises(ttwr.TtwrError, match="spec file not found"):
        SweepSpec.from_toml(tmp_path / "missing.toml")
    with pytest.raises(ttwr.TtwrError, match="unknown scenario field `plant.mass`"):
        SweepSpec.from_dict({"set": {"plant.mass": 1.0}}).runs()


def test_an_optional_field_can_be_set_and_a_scenario_file_is_relative_to_the_spec(
    tmp_path: Path,
) -> None:
    (tmp_path / "base.toml").write_text(
        ttwr.Scenario.builtin("paper-ideal").replace(name="mine").to_toml()
    )
    (tmp_path / "spec.toml").write_text(
        'scenario = "base.toml"\n[set]\nallow_implausible = true\n'
        '[[axes]]\npath = "plant.i0_kgm2"\nvalues = [1.0]\n'
    )
    runs = SweepSpec.from_toml(tmp_path / "spec.toml").runs()
    assert runs[0].scenario["name"] == "mine"
    assert runs[0].scenario["allow_implausible"] is True


def test_the_python_form_of_the_docs_is_the_toml_form() -> None:
    spec = SweepSpec(
        scenario="paper-case1",
        controllers=("fldc", "rafldc-sat"),
        seed=7,
        set={"duration_s": 30.0},
        axes=(
            Axis("disturbance.amplitude", "values", (0.0, 0.2, 0.4, 0.65)),
            Axis("plant.m0_kg", "uniform", (0.7, 1.1), samples=3),
        ),
    )
    toml = SweepSpec.from_toml(EXAMPLES / "issue.toml")
    assert [r.key for r in spec.runs()] == [r.key for r in toml.runs()]
    assert spec.to_dict() == toml.to_dict()
