//! The plan's MCAP log (`plan.mcap`): the obstacles, the last axle's planned path and every
//! body's footprint along it (every 5 cm, forward segments green, reverse ones orange) in
//! Foxglove's 3D panel (`/scene`), and the plan itself as data on `/ttwr/plan` (JSON: the
//! summary numbers, the obstacles, each body's pose every 2 cm) for scripts and figures.

use std::collections::BTreeMap;
use std::path::Path;

use serde_json::{Value, json};
use ttwr_core::plan::{ConvexPolygon, Plan, PlanProblem, PlanReport};
use ttwr_core::reference::Direction;

use crate::error::SimError;
use crate::log::LogCompression;
use crate::log::sink::file::{create_log, finish_log};
use crate::log::sink::scene::{SCENE_UPDATE_SCHEMA, color, entity, line};
use crate::log::sink::{LIBRARY, SCENE_TOPIC};
use crate::log::write::McapWriter;

/// The plan as data.
pub const PLAN_TOPIC: &str = "/ttwr/plan";

/// The spacing of the footprints drawn in the scene \[m\].
const FOOTPRINT_STEP_M: f64 = 0.05;
/// The spacing of the poses on `/ttwr/plan` \[m\].
const DATA_STEP_M: f64 = 0.02;

fn points(corners: &[[f64; 2]], z: f64) -> Value {
    let mut v: Vec<Value> = corners.iter().map(|p| json!({"x": p[0], "y": p[1], "z": z})).collect();
    if let Some(first) = v.first().cloned() {
        v.push(first);
    }
    Value::Array(v)
}

/// Obstacle `k` as a scene entity: its outline, 5 cm high walls drawn as two outlines.
pub fn obstacle_entity(k: usize, o: &ConvexPolygon) -> Value {
    let c = color(0.55, 0.55, 0.6, 1.0);
    entity(
        "world",
        &format!("obstacle{k}"),
        json!([]),
        json!([line(points(&o.vertices, 0.0), c.clone(), 0.006), line(points(&o.vertices, 0.05), c, 0.006)]),
        json!([]),
    )
}

/// Writes the log of `plan` for `problem`, with its check `report`, to `path` (a temporary
/// file until complete).
///
/// # Errors
/// I/O, MCAP and JSON errors, naming the file.
pub fn write_plan_log(
    path: &Path,
    problem: &PlanProblem,
    plan: &Plan,
    report: &PlanReport,
) -> Result<(), SimError> {
    let (mut w, placement) =
        create_log(path, |w| Ok(McapWriter::new(w, LogCompression::default(), LIBRARY)?))?;
    let written = (|| -> Result<(), SimError> {
        let scene_schema =
            w.add_schema("foxglove.SceneUpdate", "jsonschema", SCENE_UPDATE_SCHEMA.as_bytes())?;
        let plan_schema =
            w.add_schema("ttwr.Plan", "jsonschema", br#"{"title":"ttwr.Plan","type":"object"}"#)?;
        let no_meta = BTreeMap::new();
        let scene = w.add_channel(scene_schema, SCENE_TOPIC, "json", &no_meta)?;
        let data = w.add_channel(plan_schema, PLAN_TOPIC, "json", &no_meta)?;
        let mut entities: Vec<Value> =
            problem.obstacles.iter().enumerate().map(|(k, o)| obstacle_entity(k, o)).collect();
        let dense = plan.dense(FOOTPRINT_STEP_M);
        let path_points: Vec<Value> =
            dense.iter().map(|d| json!({"x": d.q[0], "y": d.q[1], "z": 0.01})).collect();
        let mut outlines = vec![line(Value::Array(path_points), color(0.2, 0.4, 0.9, 1.0), 0.004)];
        for d in &dense {
            let c = match d.direction {
                Direction::Forward => color(0.2, 0.7, 0.3, 0.6),
                Direction::Reverse => color(0.9, 0.5, 0.1, 0.6),
            };
            for body in 0..=plan.trailers() {
                let rect = problem.footprints.body(body).at(d.bodies[body]);
                outlines.push(line(points(&rect.corners(), 0.002), c.clone(), 0.002));
            }
        }
        entities.push(entity("world", "plan", json!([]), Value::Array(outlines), json!([])));
        let bytes = serde_json::to_vec(&json!({"deletions": [], "entities": entities}))?;
        w.message(scene, 0, 0, &bytes)?;
        let samples: Vec<Value> = plan
            .dense(DATA_STEP_M)
            .iter()
            .map(|d| {
                json!({"segment": d.segment, "s_m": d.s_m, "reverse": d.direction == Direction::Reverse,
                       "bodies": &d.bodies[..=plan.trailers()], "hitch_rad": &d.hitch_rad[..plan.trailers()]})
            })
            .collect();
        let message = json!({
            "trailers": plan.trailers(),
            "segments": plan.segments.len(),
            "cusps": plan.cusps(),
            "length_m": plan.length_m,
            "expansions": plan.expansions,
            "min_clearance_m": report.min_clearance_m,
            "max_abs_hitch_rad": report.max_abs_hitch_rad,
            "goal": [problem.goal.x_m, problem.goal.y_m, problem.goal.heading_rad],
            "obstacles": problem.obstacles.iter().map(|o| &o.vertices).collect::<Vec<_>>(),
            "footprints": (0..=plan.trailers()).map(|b| {
                let f = problem.footprints.body(b);
                [f.front_m, f.rear_m, f.half_width_m]
            }).collect::<Vec<_>>(),
            "samples": samples,
        });
        w.message(data, 1, 0, &serde_json::to_vec(&message)?)?;
        Ok(())
    })();
    match written {
        Ok(()) => finish_log(w, BTreeMap::new(), Some(placement), true),
        Err(e) => {
            let _ = finish_log(w, BTreeMap::new(), Some(placement), false);
            Err(e)
        }
    }
}
