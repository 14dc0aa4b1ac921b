"""The scripting API: evaluate, simulate, simulate_many, Scenario, Stepper, and their errors."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import ttwr


def test_evaluate_returns_every_documented_key() -> None:
    d = ttwr.evaluate(3.0, [0.38, 0.2, 2.0, 2.1], [0.05, 0.2], [0.1, 0.2, 0.3, 0.4])
    expected = {
        "ref", "s", "s_dot", "s_dot_norm", "m1bar", "m2bar", "cbar", "bbar", "m1dag", "m2dag",
        "cdag", "e", "z", "w", "u_c", "du_c", "eps", "tau_fldc", "tau_rafldc", "tau_rafldc_sat",
        "gamma_dot", "rho", "V1",
    }  # fmt: skip
    assert {f.name for f in dataclasses.fields(d)} == expected
    assert {f.name for f in dataclasses.fields(d.ref)} == {
        "xr",
        "yr",
        "th1r",
        "th0r",
        "u1r",
        "omega1r",
        "u2r",
        "du1r",
        "domega1r",
        "du2r",
    }
    assert d.s.shape == (4, 2) and d.m1bar.shape == (2, 2) and d.e.shape == (4,)
    assert isinstance(d.rho, float) and isinstance(d.V1, float)


def test_evaluate_terms_are_consistent() -> None:
    q, u, g = np.array([0.38, 0.2, 2.0, 2.1]), np.array([0.05, 0.2]), np.array([0.1, 0.2, 0.3, 0.4])
    d = ttwr.evaluate(3.0, q, u, g)
    k = np.array([20.0, 20.0])
    fldc = d.m1dag @ (d.du_c + k * d.eps) + d.m2dag @ u + d.cdag
    np.testing.assert_allclose(d.tau_fldc, fldc, rtol=1e-12, atol=1e-15)
    sat = np.clip(d.eps / 0.05, -1, 1)
    np.testing.assert_allclose(d.tau_rafldc_sat - d.tau_fldc, d.m1dag @ sat * d.rho, atol=1e-12)
    np.testing.assert_allclose(
        d.tau_rafldc - d.tau_fldc, d.m1dag @ np.sign(d.eps) * d.rho, atol=1e-12
    )
    np.testing.assert_allclose(d.m1dag, np.linalg.solve(d.bbar, d.m1bar), rtol=1e-12)
    z = d.z
    assert d.V1 == pytest.approx(0.5 * (z[0] ** 2 + z[1] ** 2 + z[2] ** 2 + z[3] ** 2 / 35.0))
    assert d.s_dot_norm == pytest.approx(np.linalg.norm(d.s_dot, 2))


def test_evaluate_with_a_python_flat_output_matches_the_builtin() -> None:
    c = ttwr.Circle(radius_m=0.5, rate_radps=0.2)

    def xs(t: float) -> list[float]:
        w = 0.2
        return [0.5 * math.cos(w * t), -0.5 * w * math.sin(w * t), -0.5 * w**2 * math.cos(w * t),
                0.5 * w**3 * math.sin(w * t), 0.5 * w**4 * math.cos(w * t)]  # fmt: skip

    def ys(t: float) -> list[float]:
        w = 0.2
        return [0.5 * math.sin(w * t), 0.5 * w * math.cos(w * t), -0.5 * w**2 * math.sin(w * t),
                -0.5 * w**3 * math.cos(w * t), 0.5 * w**4 * math.sin(w * t)]  # fmt: skip

    args = (2.0, [0.4, 0.3, 2.5, 2.6], [0.08, 0.1])
    a = ttwr.evaluate(*args, trajectory=c)
    b = ttwr.evaluate(*args, trajectory=ttwr.FlatFunction(xs, ys))
    for key in ("u_c", "du_c", "tau_fldc", "e"):
        np.testing.assert_allclose(getattr(a, key), getattr(b, key), rtol=1e-12, atol=1e-14)


def test_simulate_tracks_a_python_flat_output() -> None:
    w, rad = 0.2, 0.5

    def xs(t: float) -> list[float]:
        c, s = math.cos(w * t), math.sin(w * t)
        return [rad * c, -rad * w * s, -rad * w**2 * c, rad * w**3 * s, rad * w**4 * c]

    def ys(t: float) -> list[float]:
        c, s = math.cos(w * t), math.sin(w * t)
        return [rad * s, rad * w * c, -rad * w**2 * s, -rad * w**3 * c, rad * w**4 * s]

    base = ttwr.Scenario.builtin("paper-ideal").replace(
        duration_s=5.0, initial={"q": [0.5, -0.05, 1.5, 1.5]}
    )
    ours = ttwr.simulate(base, controller="fldc", trajectory=ttwr.FlatFunction(xs, ys))
    builtin = ttwr.simulate(
        base, controller="fldc", trajectory=ttwr.Circle(radius_m=rad, rate_radps=w)
    )
    assert ours.survived and builtin.survived
    np.testing.assert_allclose(ours.q, builtin.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(ours.q_ref, builtin.q_ref, rtol=0, atol=1e-12)

    def boom(t: float) -> list[float]:
        if t > 1.0:
            raise RuntimeError("the user's trajectory broke")
        return xs(t)

    with pytest.raises(RuntimeError, match="trajectory broke"):
        ttwr.simulate(base, controller="fldc", trajectory=ttwr.FlatFunction(boom, ys))


def test_python_flat_output_errors_surface() -> None:
    def boom(t: float) -> list[float]:
        raise RuntimeError("user function failed")

    f = ttwr.FlatFunction(boom, lambda t: [0.0] * 5)
    with pytest.raises(RuntimeError, match="user function failed"):
        ttwr.evaluate(0.0, [0, 0, 0, 0], [0, 0], trajectory=f)
    short = ttwr.FlatFunction(lambda t: [0.0] * 3, lambda t: [0.0] * 5)
    with pytest.raises(ValueError, match="5 numbers"):
        ttwr.evaluate(0.0, [0, 0, 0, 0], [0, 0], trajectory=short)


def test_out_of_domain_and_invalid_inputs_raise_ttwr_errors() -> None:
    with pytest.raises(ttwr.TtwrError, match="e_theta1"):
        ttwr.evaluate(0.0, [0.35, -0.58, -math.pi, 0.4 * math.pi], [0, 0])
    with pytest.raises(ttwr.TtwrError, match="non-finite"):
        ttwr.evaluate(0.0, [float("nan"), 0, 0, 0], [0, 0])
    with pytest.raises(ttwr.TtwrError, match="m0_kg"):
        ttwr.evaluate(0.0, [0.42, 0, 1.57, 1.57], [0, 0], params=ttwr.VehicleParams(m0_kg=-1.0))
    with pytest.raises(ttwr.TtwrError, match="speed"):
        ttwr.evaluate(0.0, [0, 0, 0, 0], [0, 0], trajectory=ttwr.Line(vx_mps=0.0))
    with pytest.raises(ttwr.TtwrError, match="unknown scenario"):
        ttwr.simulate("no-such-scenario")
    with pytest.raises(ttwr.TtwrError, match="unknown controller"):
        ttwr.simulate("paper-ideal", controller="pid")
    with pytest.raises(ttwr.TtwrError, match="dt_s"):
        ttwr.Scenario(dt_s=0.0)
    with pytest.raises(ttwr.TtwrError, match="unknown field `no_such_field`"):
        ttwr.Scenario(no_such_field=1)
    with pytest.raises(ttwr.TtwrError, match="built-in trajectory"):
        ttwr.Scenario(trajectory=ttwr.FlatFunction(lambda t: [0.0] * 5, lambda t: [0.0] * 5))
    assert issubclass(ttwr.TtwrError, ValueError)


def test_simulate_returns_arrays_and_metrics() -> None:
    s = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=5.0, windows=[[0.0, 5.0]])
    r = ttwr.simulate(s, controller="fldc")
    assert r.survived and r.failure is None and len(r) == 5001
    assert r.q.shape == (5001, 4) and r.u.shape == (5001, 2) and r.gamma_hat.shape == (5001, 4)
    assert r.t[0] == 0.0 and r.t[-1] == pytest.approx(5.0)
    np.testing.assert_allclose(r.q[0], [0.35, -0.58, 0.4 * math.pi, 0.4 * math.pi])
    w = r.window("0-5")
    assert w is not None and w["rms_ey"] == pytest.approx(np.sqrt(np.mean(r.e[:, 1] ** 2)))
    df = r.to_pandas()
    assert df.shape == (5001, 24) and df.index.name == "t_s"


def test_simulate_reports_the_printed_failures() -> None:
    r = ttwr.simulate("paper-ideal", controller="rafldc")
    assert not r.survived and any(k in (r.failure or "") for k in ("diverged", "limit"))
    r = ttwr.simulate("paper-case2", controller="fldc")
    assert not r.survived and r.metrics["t_end"] == 0.0


def test_simulate_many_keeps_order_and_matches_simulate() -> None:
    s = ttwr.Scenario.builtin("paper-case1").replace(duration_s=3.0)
    runs = [(s, "fldc"), {"scenario": s, "controller": "rafldc-sat"}, (s, "fldc", "sampled")]
    calls: list[int] = []
    results = ttwr.simulate_many(runs, workers=2, progress=lambda: calls.append(1))
    assert [r.controller for r in results] == ["fldc", "rafldc-sat", "fldc"]
    assert results[2].metrics["mode"] == "sampled" and len(calls) == 3
    single = ttwr.simulate(s, controller="rafldc-sat")
    assert single.metrics == results[1].metrics
    np.testing.assert_array_equal(single.q, results[1].q)


def test_scenarios_round_trip(tmp_path) -> None:  # type: ignore[no-untyped-def]
    assert "paper-case3" in ttwr.builtin_names()
    s = ttwr.Scenario.builtin("paper-case3")
    assert s["plant"]["d0_m"] == 0.04
    path = tmp_path / "case3.toml"
    path.write_text(s.to_toml())
    assert ttwr.Scenario.from_toml(path) == s
    assert ttwr.Scenario.resolve(str(path)) == s
    plain = tmp_path / "case3.scenario"
    plain.write_text(s.to_toml())
    assert ttwr.Scenario.resolve(str(plain)) == s
    with pytest.raises(ttwr.TtwrError, match="not found"):
        ttwr.Scenario.from_toml(str(tmp_path / "missing.toml"))
    mine = ttwr.Scenario(
        name="mine",
        duration_s=10.0,
        trajectory=ttwr.Lemniscate(),
        plant=ttwr.VehicleParams(m1_kg=0.5),
        gains=ttwr.ControllerSettings(phi=0.1),
        initial={"q": [0.0, 0.0, 0.6, 0.6]},
    )
    assert mine["trajectory"]["kind"] == "lemniscate" and mine["controller"]["phi"] == 0.1
    r = ttwr.simulate(mine, controller="rafldc-sat")
    assert len(r) == 10001


def test_stepper_closes_a_loop_by_hand() -> None:
    st = ttwr.Stepper("paper-ideal", controller="fldc")
    assert st.t == 0.0 and st.params.d1_m == 0.17
    for _ in range(30):
        out = st.control(st.q, st.u)
        assert out.failure is None and out.q_ref is not None and out.e is not None
        st.advance(0.033)
    assert st.t == pytest.approx(0.99)
    # the same loop in the simulator's sampled mode gives the same state (same code path)
    s = ttwr.Scenario.builtin("paper-ideal").replace(duration_s=0.99)
    r = ttwr.simulate(s, controller="fldc", mode="sampled")
    np.testing.assert_allclose(r.q[-1], st.q, rtol=0, atol=1e-12)
    bad = st.control([float("nan"), 0, 0, 0], [0, 0])
    assert bad.failure is not None and st.failure is not None


def test_stepper_refuses_a_bad_duration_and_stops_at_the_divergence_limits() -> None:
    st = ttwr.Stepper("paper-ideal", controller="fldc")
    for bad in (-0.1, float("nan"), float("inf")):
        with pytest.raises(ttwr.TtwrError, match="duration_s"):
            st.advance(bad)
    assert st.failure is None and st.t == 0.0
    # RAFLDC-sat sampled at 33 ms blows up within a few periods: the stepper stops at the
    # simulator's divergence limits (|v0| <= 20 m/s, ...), not only at a non-finite state
    st = ttwr.Stepper("paper-ideal", controller="rafldc-sat")
    for _ in range(30):
        if st.control(st.q, st.u).failure is not None:
            break
        st.advance(0.033)
    assert st.failure is not None and "diverged: |v0|" in st.failure, st.failure
    assert st.t < 0.5


def test_read_control_log_round_trips_a_simulation(tmp_path) -> None:  # type: ignore[no-untyped-def]
    s = ttwr.Scenario.builtin("paper-case1").replace(duration_s=2.0)
    path = tmp_path / "run.mcap"
    r = ttwr.simulate(s, controller="rafldc-sat", mcap=path)
    back = ttwr.read_control_log(path)
    assert len(back) == len(r) and back.metrics["survived"] == r.survived
    np.testing.assert_array_equal(back.q, r.q)
    np.testing.assert_array_equal(back.tau_cmd, r.tau_cmd)
    assert back.metrics["windows"] == r.metrics["windows"]
    assert set(ttwr.FIELDS) <= set(back.extra)
    (tmp_path / "corrupt.mcap").write_bytes(b"\x89MCAP0\r\n" + b"garbage" * 10)
    with pytest.raises(ttwr.TtwrError, match="corrupt.mcap"):
        ttwr.read_control_log(tmp_path / "corrupt.mcap")
    with pytest.raises(ttwr.TtwrError, match="No such file"):
        ttwr.read_control_log(tmp_path / "missing.mcap")


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), "0.5", None, True])
def test_vehicle_params_refuse_what_is_not_a_finite_number_at_construction(bad: object) -> None:
    with pytest.raises(ttwr.TtwrError, match="`m1_kg`: must be a finite number"):
        ttwr.VehicleParams(m1_kg=bad)  # type: ignore[arg-type]


def test_ntrailer_is_reachable_after_import_ttwr() -> None:
    import subprocess
    import sys

    code = "import ttwr; print(ttwr.ntrailer.__name__)"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "ttwr.ntrailer"


def test_an_unknown_scenario_lists_every_built_in_and_an_ntrailer_one_says_where_it_runs() -> None:
    with pytest.raises(ttwr.TtwrError) as e:
        ttwr.Scenario.resolve("paper-case9")
    for name in [*ttwr.builtin_names(), *ttwr.ntrailer.builtin_names()]:
        assert name in str(e.value)
    chain = ttwr.ntrailer.builtin_names()[0]
    with pytest.raises(ttwr.TtwrError, match="N-trailer scenario: run it with ttwr.ntrailer.run"):
        ttwr.simulate(chain)


def test_the_default_controller_is_robust_everywhere_and_case1_survives() -> None:
    from ttwr._defaults import default_controller
    from ttwr.sweep import SweepSpec

    assert default_controller() == "robust"
    result = ttwr.simulate("paper-case1")
    assert result.controller == "robust" and result.survived
    assert ttwr.Stepper("paper-ideal").controller == "robust"
    assert SweepSpec(scenario="paper-ideal").controllers == ("robust",)
