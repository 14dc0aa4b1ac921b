//! The `[sensors]` tables of a scenario under hostile values (issue 30, item 7): any value of
//! any type in any field of `[sensors.camera]`, `[sensors.encoders]` and `[sensors.estimator]`
//! is either a scenario that sets up, or one error line naming the field; never a panic.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use ttwr_sim::scenario::Scenario;
use ttwr_sim::scenario::builtins::builtin;
use ttwr_sim::{ControllerChoice, Mode, Simulation};

/// Every field of the three tables, with the table it lives in.
const FIELDS: &[(&str, &str)] = &[
    ("camera", "rate_hz"),
    ("camera", "latency_s"),
    ("camera", "latency_jitter_s"),
    ("camera", "position_noise_m"),
    ("camera", "heading_noise_rad"),
    ("camera", "drop_probability"),
    ("camera", "seed"),
    ("encoders", "counts_per_rev"),
    ("estimator", "acceleration_noise"),
    ("estimator", "disturbance_rate_noise_nm"),
    ("estimator", "disturbance_step_nm"),
    ("estimator", "blind_after_s"),
];

/// A TOML value of any type: floats (every sign and size, and nan/inf), integers, strings,
/// booleans, arrays and inline tables.
fn toml_value() -> impl Strategy<Value = String> {
    let float = prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        (-1e3..1e3f64).prop_map(|v| format!("{v:?}")),
        Just("nan".to_owned()),
        Just("-inf".to_owned()),
        Just("1e308".to_owned()),
    ];
    let scalar = prop_oneof![
        float,
        any::<i64>().prop_map(|v| v.to_string()),
        (0u32..5000).prop_map(|v| v.to_string()),
        "[a-z ]{0,8}".prop_map(|s| format!("\"{s}\"")),
        any::<bool>().prop_map(|b| b.to_string()),
    ];
    prop_oneof![
        4 => scalar.clone(),
        1 => prop::collection::vec(scalar.clone(), 0..4).prop_map(|v| format!("[{}]", v.join(", "))),
        1 => scalar.prop_map(|v| format!("{{ x = {v} }}")),
    ]
}

fn base() -> String {
    builtin("paper-ideal").unwrap().to_toml().unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn any_value_in_any_sensor_field_sets_up_or_is_one_line_naming_it(
        field in prop::sample::select(FIELDS), value in toml_value()
    ) {
        let (table, name) = field;
        let camera = if table == "camera" { String::new() } else { "[sensors.camera]\n".to_owned() };
        let text = format!("{}\n{camera}[sensors.{table}]\n{name} = {value}\n", base());
        match Scenario::from_toml(&text) {
            Ok(s) => {
                // A scenario the parser accepts must set up, or refuse in one line.
                if let Err(e) = Simulation::new(&s, ControllerChoice::Robust, Mode::Sampled) {
                    let e = e.to_string();
                    prop_assert_eq!(e.lines().count(), 1, "{}", e);
                }
            }
            Err(e) => {
                let e = e.to_string();
                prop_assert_eq!(e.lines().count(), 1, "{} = {}: {}", name, value, e);
                prop_assert!(e.contains(name), "{} = {}: {}", name, value, e);
            }
        }
    }
}
