//! The Foxglove messages of a run's 3D view: `foxglove.FrameTransforms` on `/tf` and
//! `foxglove.SceneUpdate` on `/scene` (JSON), the entities of the tractor, the trailer and the
//! reference path, and the JSON numbers they are written with. Shared by the single-trailer log
//! ([`super::McapSink`]) and the N-trailer log.

use serde_json::json;

use crate::error::SimError;

pub(crate) const FRAME_TRANSFORMS_SCHEMA: &str = r#"{"title":"foxglove.FrameTransforms","type":"object","properties":{"transforms":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}}}}"#;
pub(crate) const SCENE_UPDATE_SCHEMA: &str = r#"{"title":"foxglove.SceneUpdate","type":"object","properties":{"deletions":{"type":"array"},"entities":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object"},"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object"},"frame_locked":{"type":"boolean"},"metadata":{"type":"array"},"arrows":{"type":"array"},"cubes":{"type":"array"},"spheres":{"type":"array"},"cylinders":{"type":"array"},"lines":{"type":"array"},"triangles":{"type":"array"},"texts":{"type":"array"},"models":{"type":"array"}}}}}}"#;

pub(crate) fn stamp(t_ns: u64) -> serde_json::Value {
    json!({"sec": t_ns / 1_000_000_000, "nsec": t_ns % 1_000_000_000})
}

/// A number as JSON: the shortest decimal that reads back as `v` (zmij, the formatter serde_json
/// itself uses; `1e-7` where Rust's `Display` writes `0.0000001`, both JSON numbers): with
/// `Display` the log writer is about an eighth slower.
/// Non-finite values, which JSON cannot hold, become null.
pub(crate) fn write_number(out: &mut String, v: f64) {
    if v.is_finite() {
        out.push_str(zmij::Buffer::new().format_finite(v));
    } else {
        out.push_str("null");
    }
}

/// One `foxglove.FrameTransform` (world → `child`) as JSON, without allocating.
pub(crate) fn write_transform(out: &mut String, t_ns: u64, child: &str, x: f64, y: f64, yaw: f64) {
    use std::fmt::Write as _;
    let (s, c) = (0.5 * yaw).sin_cos();
    let _ = write!(
        out,
        "{{\"timestamp\":{{\"sec\":{},\"nsec\":{}}},\"parent_frame_id\":\"world\",\"child_frame_id\":\"{child}\",\"translation\":{{\"x\":",
        t_ns / 1_000_000_000,
        t_ns % 1_000_000_000,
    );
    write_number(out, x);
    out.push_str(",\"y\":");
    write_number(out, y);
    out.push_str(",\"z\":0.0},\"rotation\":{\"x\":0.0,\"y\":0.0,\"z\":");
    write_number(out, s);
    out.push_str(",\"w\":");
    write_number(out, c);
    out.push_str("}}");
}

pub(crate) fn color(r: f64, g: f64, b: f64, a: f64) -> serde_json::Value {
    json!({"r": r, "g": g, "b": b, "a": a})
}

pub(crate) fn pose(x: f64, y: f64, z: f64) -> serde_json::Value {
    json!({"position": {"x": x, "y": y, "z": z}, "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}})
}

pub(crate) fn entity(
    frame: &str,
    id: &str,
    cubes: serde_json::Value,
    lines: serde_json::Value,
    spheres: serde_json::Value,
) -> serde_json::Value {
    json!({
        "timestamp": stamp(0), "frame_id": frame, "id": id, "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": true, "metadata": [], "arrows": [], "cubes": cubes, "spheres": spheres,
        "cylinders": [], "lines": lines, "triangles": [], "texts": [], "models": [],
    })
}

/// A line strip through `points` in the entity's frame.
pub(crate) fn line(points: serde_json::Value, c: serde_json::Value, thickness: f64) -> serde_json::Value {
    json!({"type": 0, "pose": pose(0.0, 0.0, 0.0), "thickness": thickness, "scale_invariant": false,
           "points": points, "color": c, "colors": [], "indices": []})
}

/// A 4 cm high box centred at (x, y) of the entity's frame.
fn cube(x: f64, y: f64, sx: f64, sy: f64, c: serde_json::Value) -> serde_json::Value {
    json!({"pose": pose(x, y, 0.02), "size": {"x": sx, "y": sy, "z": 0.04}, "color": c})
}

/// A trailer in frame `frame` (its axle midpoint): a box and its hitch bar of `length_m` forward.
pub(crate) fn trailer_entity(frame: &str, length_m: f64) -> serde_json::Value {
    entity(
        frame,
        frame,
        json!([cube(0.04, 0.0, 0.10, 0.10, color(0.8, 0.2, 0.2, 0.8))]),
        json!([line(
            json!([{"x": 0.0, "y": 0.0, "z": 0.03}, {"x": length_m, "y": 0.0, "z": 0.03}]),
            color(0.9, 0.9, 0.9, 1.0),
            0.008
        )]),
        json!([]),
    )
}

/// The tractor in frame `tractor`: body, two wheels of half track `b_m`, and the off-axle bar
/// of `d0_m` back to the hitch.
pub(crate) fn tractor_entity(b_m: f64, d0_m: f64) -> serde_json::Value {
    entity(
        "tractor",
        "tractor",
        json!([
            cube(0.03, 0.0, 0.10, 2.0 * b_m - 0.02, color(0.2, 0.4, 0.9, 0.8)),
            cube(0.0, b_m, 0.052, 0.012, color(0.1, 0.1, 0.1, 1.0)),
            cube(0.0, -b_m, 0.052, 0.012, color(0.1, 0.1, 0.1, 1.0))
        ]),
        json!([line(
            json!([{"x": 0.0, "y": 0.0, "z": 0.03}, {"x": -d0_m, "y": 0.0, "z": 0.03}]),
            color(0.9, 0.9, 0.9, 1.0),
            0.008
        )]),
        json!([]),
    )
}

/// The reference point in frame `reference`: a green sphere.
pub(crate) fn reference_entity() -> serde_json::Value {
    entity(
        "reference",
        "reference",
        json!([]),
        json!([]),
        json!([{"pose": pose(0.0, 0.0, 0.01), "size": {"x": 0.02, "y": 0.02, "z": 0.02}, "color": color(0.1, 0.9, 0.2, 1.0)}]),
    )
}

/// The reference path `xy(t)` sampled every 50 ms over `duration_s` (at most 20,000 points).
pub(crate) fn sampled_path(duration_s: f64, xy: impl Fn(f64) -> (f64, f64)) -> Vec<(f64, f64)> {
    let n = ((duration_s / 0.05).ceil() as usize).clamp(2, 20_000);
    (0..=n).map(|i| xy(duration_s * i as f64 / n as f64)).collect()
}

/// Stands for the reference path's points while the scene is serialized: [`scene_json`]
/// writes the points in its place.
const PATH_POINTS_MARK: &str = "ttwr:reference-path-points";

/// The reference path (world frame), its points to be written by [`scene_json`].
fn path_entity() -> serde_json::Value {
    entity(
        "world",
        "reference-path",
        json!([]),
        json!([line(json!(PATH_POINTS_MARK), color(0.1, 0.8, 0.2, 0.6), 0.004)]),
        json!([]),
    )
}

/// The static scene (`foxglove.SceneUpdate` JSON): the reference path through `path` (world
/// frame), then `others`. The path's points are written by hand into the serialized scene, as
/// serde_json writes them (`{"x":…,"y":…,"z":0.0}`, shortest round-trip numbers): as a
/// `serde_json::Value` each point allocated a map and three keys, and building the scene held
/// the simulation thread back before a logged run could start.
///
/// # Errors
/// JSON errors.
pub(crate) fn scene_json(
    path: &[(f64, f64)],
    others: impl IntoIterator<Item = serde_json::Value>,
) -> Result<Vec<u8>, SimError> {
    let mut entities = vec![path_entity()];
    entities.extend(others);
    let text = serde_json::to_string(&json!({"deletions": [], "entities": entities}))?;
    let mark = format!("\"{PATH_POINTS_MARK}\"");
    let Some((before, after)) = text.split_once(&mark) else {
        return Err(SimError::Io(std::io::Error::other("the scene's JSON lost the reference path's place")));
    };
    let mut out = String::with_capacity(text.len() + 48 * path.len());
    out.push_str(before);
    out.push('[');
    for (i, &(x, y)) in path.iter().enumerate() {
        if i > 0 {
            out.push(',');
        }
        out.push_str("{\"x\":");
        write_number(&mut out, x);
        out.push_str(",\"y\":");
        write_number(&mut out, y);
        out.push_str(",\"z\":0.0}");
    }
    out.push(']');
    out.push_str(after);
    Ok(out.into_bytes())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every finite number is written as a JSON number that reads back to the same bits (signs,
    /// subnormals, extremes, integers, the angles and positions of a run), and the others as
    /// null; a whole transform is valid JSON.
    #[test]
    fn numbers_are_json_and_read_back_bit_for_bit() {
        let mut values =
            vec![0.0, -0.0, 1.0, -1.0, 0.1, 1e-7, 1e21, 123_456_789.0, f64::MAX, f64::MIN_POSITIVE];
        values.extend([f64::from_bits(1), -f64::from_bits(3), std::f64::consts::PI, 2.0f64.powi(53) + 2.0]);
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        for _ in 0..20_000 {
            // A xorshift stream of bit patterns: every exponent and mantissa.
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            values.push(f64::from_bits(x));
        }
        for v in values.into_iter().filter(|v| v.is_finite()) {
            let mut out = String::new();
            write_number(&mut out, v);
            // JSON's grammar by serde_json; the value by Rust's correctly rounded parser (serde_json's
            // default one may be off by an ulp, as is its documented trade-off).
            let json: serde_json::Value =
                serde_json::from_str(&out).unwrap_or_else(|e| unreachable!("{out}: {e}"));
            assert!(json.is_number(), "{out} is not a number");
            let back: f64 = out.parse().unwrap_or_else(|e| unreachable!("{out}: {e}"));
            assert_eq!(back.to_bits(), v.to_bits(), "{v:e} written as {out}");
        }
        for v in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut out = String::new();
            write_number(&mut out, v);
            assert_eq!(out, "null");
        }
        let mut out = String::new();
        write_transform(&mut out, 1_500_000_000, "tractor", 1e-9, -3.25, 0.5);
        let t: serde_json::Value = serde_json::from_str(&out).unwrap_or_else(|e| unreachable!("{out}: {e}"));
        assert_eq!(t["translation"]["x"].as_f64(), Some(1e-9));
        assert_eq!(t["timestamp"]["sec"].as_u64(), Some(1));
        assert_eq!(t["timestamp"]["nsec"].as_u64(), Some(500_000_000));
    }

    /// The scene with its path written by hand is, byte for byte, the scene serde_json writes
    /// from a `Value` tree with a map per point (as the log was written before), for a path
    /// through integers, signed zeros, tiny, huge and non-finite numbers and a trajectory's
    /// points, and with no other entity or several.
    #[test]
    fn the_scene_is_what_serde_json_writes_from_values() {
        let mut path =
            vec![(0.0, -0.0), (1.0, 2.5), (1e-7, 1e21), (f64::NAN, f64::INFINITY), (f64::MIN_POSITIVE, -3.0)];
        path.extend(sampled_path(50.0, |t| (0.5 * (0.3 * t).sin(), -1.25 * (0.15 * t).cos())));
        for others in
            [vec![], vec![trailer_entity("trailer", 0.3), tractor_entity(0.1, 0.05), reference_entity()]]
        {
            let points: Vec<serde_json::Value> =
                path.iter().map(|&(x, y)| json!({"x": x, "y": y, "z": 0.0})).collect();
            let by_values = entity(
                "world",
                "reference-path",
                json!([]),
                json!([line(json!(points), color(0.1, 0.8, 0.2, 0.6), 0.004)]),
                json!([]),
            );
            let mut entities = vec![by_values];
            entities.extend(others.iter().cloned());
            let want =
                serde_json::to_vec(&json!({"deletions": [], "entities": entities})).unwrap_or_default();
            let got = scene_json(&path, others).unwrap_or_default();
            assert!(!want.is_empty());
            assert_eq!(String::from_utf8_lossy(&got), String::from_utf8_lossy(&want));
        }
    }
}
