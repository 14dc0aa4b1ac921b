"""The typed Python surface: controller and mode names, frozen step results with the fields
the bindings give, and defaults read from the Rust side rather than restated."""

from __future__ import annotations

import dataclasses
import json
import re

import numpy as np
import pytest

import ttwr
from ttwr import _ttwr

_RUST = json.loads(_ttwr.defaults())


def test_controller_and_mode_enums_are_the_rust_names() -> None:
    assert [c.value for c in ttwr.Controller] == _RUST["controllers"]
    assert [m.value for m in ttwr.Mode] == _RUST["modes"]
    assert ttwr.Controller.RAFLDC_SAT == "rafldc-sat" and f"{ttwr.Mode.SAMPLED}" == "sampled"


@pytest.mark.parametrize(
    "call",
    [
        lambda: ttwr.simulate("paper-ideal", controller="rafldc_sat"),  # type: ignore[arg-type]
        lambda: ttwr.Stepper("paper-ideal", controller="RAFLDC"),  # type: ignore[arg-type]
        lambda: ttwr.simulate_many([("paper-ideal", "pid")], raise_on_error=True),
    ],
)
def test_an_unknown_controller_names_the_value_and_the_accepted_ones(call: object) -> None:
    with pytest.raises(ttwr.TtwrError) as e:
        call()  # type: ignore[operator]
    msg = str(e.value)
    assert "expected fldc, rafldc, rafldc-sat or robust" in msg
    assert re.search(r"unknown controller `(rafldc_sat|RAFLDC|pid)`", msg), msg
    assert "\n" not in msg


def test_an_unknown_mode_names_the_value_and_the_accepted_ones() -> None:
    with pytest.raises(
        ttwr.TtwrError, match="unknown mode `discrete`: expected continuous or sampled"
    ):
        ttwr.simulate("paper-ideal", mode="discrete")  # type: ignore[arg-type]
    # simulate_many keeps the other runs and says why the bad one could not run
    results = ttwr.simulate_many([("paper-ideal", "fldc", "discrete")])
    assert results[0].error is not None and "continuous or sampled" in results[0].error


def test_the_bindings_refuse_a_bad_name_too_with_the_same_words() -> None:
    with pytest.raises(ttwr.TtwrError) as native:
        _ttwr.Stepper(ttwr.Scenario.builtin("paper-ideal").to_json(), "pid")
    with pytest.raises(ttwr.TtwrError) as typed:
        ttwr.Stepper("paper-ideal", controller="pid")  # type: ignore[arg-type]
    assert str(native.value) == str(typed.value)
    assert (
        str(typed.value) == "unknown controller `pid`: expected fldc, rafldc, rafldc-sat or robust"
    )


def test_enum_members_and_names_run_the_same() -> None:
    s = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=0.2)
    a = ttwr.simulate(s, controller=ttwr.Controller.FLDC, mode=ttwr.Mode.SAMPLED)
    b = ttwr.simulate(s, controller="fldc", mode="sampled")
    assert a.controller == "fldc" and a.metrics["mode"] == "sampled"
    np.testing.assert_array_equal(a.q, b.q)


def _fields(obj: object) -> set[str]:
    return {f.name for f in dataclasses.fields(obj)}  # type: ignore[arg-type]


def test_evaluate_and_reference_are_frozen_with_the_native_keys() -> None:
    q, u = [0.40, 0.05, 1.6, 1.6], [0.05, 0.1]
    d = ttwr.evaluate(1.0, q, u)
    native = _ttwr.evaluate(
        1.0, q, u, [0.0] * 4, json.dumps(ttwr.ControllerSettings().controller_dict())
    )
    assert _fields(d) == set(native) and _fields(d.ref) == set(native["ref"])
    for k, v in native.items():
        if k != "ref":
            np.testing.assert_array_equal(getattr(d, k), v)
    r = ttwr.reference(1.0)
    assert r == d.ref and isinstance(r, ttwr.ReferenceState)
    np.testing.assert_array_equal(r.q, [r.xr, r.yr, r.th1r, r.th0r])
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.rho = 0.0  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.xr = 0.0  # type: ignore[misc]


def test_stepper_control_always_has_failure() -> None:
    st = ttwr.Stepper("paper-ideal", controller=ttwr.Controller.FLDC)
    ok = st.control(st.q, st.u)
    native_keys = set(_ttwr.Stepper(st.scenario.to_json(), "fldc").control(st.q, st.u))
    assert isinstance(ok, ttwr.StepperControl) and _fields(ok) == native_keys
    assert ok.failure is None and ok.q_ref is not None and ok.rho is not None
    with pytest.raises(dataclasses.FrozenInstanceError):
        ok.failure = "x"  # type: ignore[misc]
    bad = st.control([float("nan"), 0, 0, 0], [0, 0])
    assert _fields(bad) == native_keys
    assert isinstance(bad.failure, str) and bad.failure == st.failure
    assert bad.tau_cmd is None and bad.q_ref is None and bad.tau.shape == (2,)


def test_stepper_params_use_the_vehicle_params_names() -> None:
    st = ttwr.Stepper("paper-case3")
    assert st.params == ttwr.VehicleParams(d0_m=0.04)
    assert st.dt_s == ttwr.Scenario.builtin("paper-case3")["dt_s"]


def test_stepper_reference_is_the_q_ref_of_its_controller() -> None:
    st = ttwr.Stepper("paper-ideal", controller="fldc")
    for _ in range(5):
        out = st.control(st.q, st.u)
        assert out.q_ref is not None
        np.testing.assert_allclose(st.reference(st.t), out.q_ref, rtol=0, atol=1e-12)
        st.advance(0.033)


def test_defaults_come_from_the_rust_side() -> None:
    assert ttwr.VehicleParams().to_dict() == _RUST["vehicle_params"]
    scenario = ttwr.Scenario.builtin("paper-ideal").to_dict()
    assert _RUST["scenario"] == scenario
    table = ttwr.ControllerSettings().controller_dict()
    rust_table = dict(scenario["controller"])
    assert {k: table[k] for k in table if k != "params"} == {
        k: rust_table[k] for k in table if k != "params"
    }
    assert ttwr.PaperPath().spec() == scenario["trajectory"]
    from ttwr.vision import VehicleGeometry

    g = VehicleGeometry()
    assert (g.d1_m, g.d0_m, g.a0_m, g.a1_m, g.r_m, g.b_m) == tuple(
        _RUST["vehicle_params"][k] for k in ("d1_m", "d0_m", "a0_m", "a1_m", "r_m", "b_m")
    )


_TABLE_I = ("0.9", "0.33", "0.0035", "0.00078", "0.17", "0.026", "0.119", "0.0595", "0.029")
_TABLE_II = ("10.0", "35.0", "15.0", "20.0", "100.0", "1000.0", "90.0", "0.05", "0.033", "1.5")
_PAPER_PATH = ("20.0", "50.0", "0.02")


def _literals(source: str, values: tuple[str, ...]) -> list[str]:
    """The values among ``values`` written as numbers in ``source``."""
    return [v for v in values if re.search(rf"(?<![\w.]){re.escape(v)}(?![\w.])", source)]


def test_no_default_is_restated_in_python() -> None:
    import inspect

    from ttwr import params, trajectories
    from ttwr.vision import geometry

    assert _literals(inspect.getsource(params), _TABLE_I + _TABLE_II) == []
    assert _literals(inspect.getsource(trajectories.PaperPath), _PAPER_PATH) == []
    vehicle = "\n".join(
        line
        for line in inspect.getsource(geometry.VehicleGeometry).splitlines()
        if re.match(r"\s+(d1_m|d0_m|a0_m|a1_m|r_m|b_m):", line)
    )
    assert vehicle.count("_TABLE_I[") == 6 and _literals(vehicle, _TABLE_I) == []


def test_no_alias_gives_one_thing_a_second_name() -> None:
    # Removed aliases (CHANGELOG, migration): each thing has one name.
    import ttwr.vision.in_the_loop as loop
    import ttwr.vision.mcap_log as vision_log

    for module, name in [
        (ttwr, "Gains"),
        (ttwr, "read_mcap"),
        (vision_log, "read_mcap"),
        (loop, "StepperLike"),
    ]:
        assert not hasattr(module, name), f"{module.__name__}.{name} is back"
