//! The MCAP log of a run: every control loop on `/ttwr/control` (protobuf `ttwr.ControlLoop`),
//! and Foxglove's well-known `foxglove.FrameTransforms` on `/tf` and `foxglove.SceneUpdate` on
//! `/scene` (JSON) so that the robot moves in Foxglove's 3D panel. Scenario, parameters, gains,
//! software version and the run's result are MCAP metadata.
//!
//! [`McapSink`] writes on the simulation's thread, through [`crate::log::write::McapWriter`];
//! [`ThreadedMcapSink`] runs the same sink on a writer thread fed through a bounded queue (what
//! `ttwr-sim` and the Python bindings use), and writes the same bytes.

use serde_json::json;
use std::collections::BTreeMap;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use ttwr_core::flat::FlatOutput;

mod estimate;
mod record_queue;
mod threaded;

use crate::log::compression::LogCompression;
pub use estimate::{
    CAMERA_FIELDS, CAMERA_TOPIC, ESTIMATE_FIELDS, ESTIMATE_TOPIC, EstimateValues, estimate_values,
};
pub use threaded::ThreadedMcapSink;

use crate::error::SimError;
use crate::log::atomic;
use crate::log::control_message::{self, CONTROL_FIELDS, control_values};
use crate::log::write::{McapWriter, MessageTee};
use crate::log::writeback::WritebackFile;
use crate::record::summary::Summary;
use crate::record::{EstimateRecord, LoopRecord, SampleRecord, Sink};
use crate::sim::Simulation;

/// What a log file is written through: a buffer for the small records, and a file that starts
/// the write-back of its data as they come (`WritebackFile`).
pub type LogFile = BufWriter<WritebackFile>;

/// The library named in every ttwr log's MCAP header.
pub(crate) const LIBRARY: &str = concat!("ttwr-sim ", env!("CARGO_PKG_VERSION"));

/// Topic of the per-loop control message.
pub const CONTROL_TOPIC: &str = "/ttwr/control";
/// Topic of the frame transforms.
pub const TF_TOPIC: &str = "/tf";
/// Topic of the scene.
pub const SCENE_TOPIC: &str = "/scene";

pub(crate) const FRAME_TRANSFORMS_SCHEMA: &str = r#"{"title":"foxglove.FrameTransforms","type":"object","properties":{"transforms":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer"}}},"parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}}},"rotation":{"type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}}}}}}}}"#;
pub(crate) const SCENE_UPDATE_SCHEMA: &str = r#"{"title":"foxglove.SceneUpdate","type":"object","properties":{"deletions":{"type":"array"},"entities":{"type":"array","items":{"type":"object","properties":{"timestamp":{"type":"object"},"frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":{"type":"object"},"frame_locked":{"type":"boolean"},"metadata":{"type":"array"},"arrows":{"type":"array"},"cubes":{"type":"array"},"spheres":{"type":"array"},"cylinders":{"type":"array"},"lines":{"type":"array"},"triangles":{"type":"array"},"texts":{"type":"array"},"models":{"type":"array"}}}}}}"#;

/// Writes one run to an MCAP file. The writer is finished in [`Sink::end`], and also when the
/// sink is dropped early, so that a file is always finished and readable. A file made by
/// [`McapSink::create`] is written as `<stem>.incomplete.mcap` and renamed to `path` when the run
/// ends, or to `<stem>.partial.mcap` when it stops early (an error or a signal), so that a
/// complete log already at `path` is never replaced by a partial one; a killed process leaves
/// the `.incomplete` file, which `ttwr-sim recover` rewrites as a valid log.
pub struct McapSink<W: Write> {
    writer: Option<McapWriter<W>>,
    control: u16,
    /// The control messages' encoder, which keeps the last message's layout.
    control_encoder: control_message::Encoder,
    tf: u16,
    scene: u16,
    /// The estimator's and the camera's channels, for a run through sensors.
    estimate: Option<(u16, u16)>,
    sequence: u32,
    dt_ns: u64,
    viz_every: u64,
    text: String,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    geometry: Geometry,
    placement: Option<Placement>,
    /// Time and γ̂ of the last sample, for an interrupted run's `result`.
    last: Option<(f64, nalgebra::Vector4<f64>)>,
}

/// Where a created file is written and where it goes once finished.
pub(crate) struct Placement {
    pub(crate) tmp: PathBuf,
    pub(crate) dest: PathBuf,
}

#[derive(Debug, Clone, Copy)]
struct Geometry {
    d1: f64,
    d0: f64,
    b: f64,
}

fn ns(step: u64, dt_ns: u64) -> u64 {
    step * dt_ns
}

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
fn line(points: serde_json::Value, c: serde_json::Value, thickness: f64) -> serde_json::Value {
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

impl McapSink<LogFile> {
    /// Creates the file at `path` for `sim`.
    ///
    /// # Errors
    /// I/O and MCAP errors.
    pub fn create<F: FlatOutput<f64> + Clone>(
        path: &Path,
        sim: &Simulation<F>,
        compression: LogCompression,
    ) -> Result<Self, SimError> {
        Self::create_with_tee(path, sim, compression, None)
    }

    /// As [`McapSink::create`], every channel and message also handed to `tee`
    /// ([`McapSink::with_tee`]).
    ///
    /// # Errors
    /// I/O and MCAP errors.
    pub fn create_with_tee<F: FlatOutput<f64> + Clone>(
        path: &Path,
        sim: &Simulation<F>,
        compression: LogCompression,
        tee: Option<Box<dyn MessageTee>>,
    ) -> Result<Self, SimError> {
        let (mut sink, placement) = create_log(path, |w| Self::with_tee(w, sim, compression, tee))?;
        sink.placement = Some(placement);
        Ok(sink)
    }
}

/// Creates a log file for `path` under a temporary name and starts a writer on it with `start`;
/// the writer's [`Placement`] says where the file goes once finished ([`finish_log`]). A writer
/// that cannot start leaves no file behind. The one way every ttwr log begins.
pub(crate) fn create_log<S>(
    path: &Path,
    start: impl FnOnce(LogFile) -> Result<S, SimError>,
) -> Result<(S, Placement), SimError> {
    let (file, tmp) = atomic::create_temp(path)?;
    // The buffer gathers the small records; a chunk (hundreds of KiB) is larger and goes to the
    // file without being copied into it: a 1 MiB buffer took each chunk in and copied it out
    // again, a few per cent of a logged run (docs/performance.md).
    match start(BufWriter::with_capacity(64 << 10, WritebackFile::new(file))) {
        Ok(sink) => Ok((sink, Placement { tmp, dest: path.to_owned() })),
        Err(e) => {
            let _ = std::fs::remove_file(&tmp);
            Err(SimError::in_file(path, e))
        }
    }
}

impl<W: Write> McapSink<W> {
    /// Starts an MCAP stream on `w` for `sim`: schemas, channels, metadata, and the static scene.
    ///
    /// # Errors
    /// MCAP and JSON errors.
    pub fn new<F: FlatOutput<f64> + Clone>(w: W, sim: &Simulation<F>) -> Result<Self, SimError> {
        Self::with_compression(w, sim, LogCompression::default())
    }

    /// As [`McapSink::new`] with the given chunk compression.
    ///
    /// # Errors
    /// MCAP and JSON errors.
    pub fn with_compression<F: FlatOutput<f64> + Clone>(
        w: W,
        sim: &Simulation<F>,
        compression: LogCompression,
    ) -> Result<Self, SimError> {
        Self::with_tee(w, sim, compression, None)
    }

    /// As [`McapSink::with_compression`], the writer also handing every channel and message to
    /// `tee` ([`McapWriter::set_tee`]; the live view): the same bytes either way.
    ///
    /// # Errors
    /// MCAP and JSON errors.
    pub fn with_tee<F: FlatOutput<f64> + Clone>(
        w: W,
        sim: &Simulation<F>,
        compression: LogCompression,
        tee: Option<Box<dyn MessageTee>>,
    ) -> Result<Self, SimError> {
        let mut writer = McapWriter::new(w, compression, LIBRARY)?;
        if let Some(tee) = tee {
            writer.set_tee(tee);
        }
        let control_schema = writer.add_schema(
            control_message::SCHEMA_NAME,
            "protobuf",
            &control_message::descriptor_set(),
        )?;
        let tf_schema = writer.add_schema(
            "foxglove.FrameTransforms",
            "jsonschema",
            FRAME_TRANSFORMS_SCHEMA.as_bytes(),
        )?;
        let scene_schema =
            writer.add_schema("foxglove.SceneUpdate", "jsonschema", SCENE_UPDATE_SCHEMA.as_bytes())?;
        let no_meta = BTreeMap::new();
        let control = writer.add_channel(control_schema, CONTROL_TOPIC, "protobuf", &no_meta)?;
        let tf = writer.add_channel(tf_schema, TF_TOPIC, "json", &no_meta)?;
        let scene = writer.add_channel(scene_schema, SCENE_TOPIC, "json", &no_meta)?;
        let s = sim.scenario();
        let estimate = match &s.sensors {
            Some(_) => {
                let mut channel = |name: &str, topic: &str, fields: &[&str]| -> Result<u16, SimError> {
                    let schema = estimate::json_schema(name, fields);
                    let id = writer.add_schema(name, "jsonschema", schema.as_bytes())?;
                    Ok(writer.add_channel(id, topic, "json", &no_meta)?)
                };
                let est = channel(estimate::ESTIMATE_SCHEMA_NAME, ESTIMATE_TOPIC, &ESTIMATE_FIELDS)?;
                let cam = channel(estimate::CAMERA_SCHEMA_NAME, CAMERA_TOPIC, &CAMERA_FIELDS)?;
                Some((est, cam))
            }
            None => None,
        };
        let dt_ns = (s.dt_s * 1e9).round() as u64;
        let viz_every = (s.viz_period_s / s.dt_s).round().max(1.0) as u64;
        let mut metadata = BTreeMap::new();
        metadata.insert(
            "ttwr".to_owned(),
            BTreeMap::from([
                ("software".to_owned(), format!("ttwr-sim {}", env!("CARGO_PKG_VERSION"))),
                ("scenario".to_owned(), s.name.clone()),
                ("controller".to_owned(), sim.choice().name().to_owned()),
                ("mode".to_owned(), sim.mode().name().to_owned()),
                ("dt_s".to_owned(), s.dt_s.to_string()),
                ("fields".to_owned(), CONTROL_FIELDS.join(",")),
            ]),
        );
        metadata.insert("scenario_toml".to_owned(), BTreeMap::from([("toml".to_owned(), s.to_toml()?)]));
        metadata.insert("plant_params".to_owned(), json_map(&serde_json::to_value(s.plant)?));
        metadata.insert("controller".to_owned(), json_map(&serde_json::to_value(&s.controller)?));
        let geometry = Geometry { d1: s.plant.d1_m, d0: s.plant.d0_m, b: s.plant.b_m };
        let mut sink = Self {
            writer: Some(writer),
            control,
            control_encoder: control_message::Encoder::default(),
            tf,
            scene,
            estimate,
            sequence: 0,
            dt_ns,
            viz_every,
            text: String::with_capacity(1024),
            metadata,
            geometry,
            placement: None,
            last: None,
        };
        sink.write_scene(sim)?;
        Ok(sink)
    }

    /// Writes the next message of `channel`, its data appended by `encode` to the writer's chunk.
    fn write(
        &mut self,
        channel: u16,
        log_time: u64,
        encode: impl FnOnce(&mut Vec<u8>),
    ) -> Result<(), SimError> {
        put_message(&mut self.writer, &mut self.sequence, channel, log_time, encode)
    }

    fn write_scene<F: FlatOutput<f64> + Clone>(&mut self, sim: &Simulation<F>) -> Result<(), SimError> {
        let g = self.geometry;
        let s = sim.scenario();
        let flat = sim.controller().flat();
        let points = sampled_path(s.duration_s, |t| {
            let f = flat.sample(t);
            (f.x[0], f.y[0])
        });
        let others = [trailer_entity("trailer", g.d1), tractor_entity(g.b, g.d0), reference_entity()];
        let bytes = scene_json(&points, others)?;
        let ch = self.scene;
        self.write(ch, 0, |out| out.extend_from_slice(&bytes))
    }

    fn write_transforms(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        let g = self.geometry;
        let t_ns = ns(r.step, self.dt_ns);
        let (x, y, th1, th0) = (r.q[0], r.q[1], r.q[2], r.q[3]);
        let p0x = x + g.d1 * th1.cos() + g.d0 * th0.cos();
        let p0y = y + g.d1 * th1.sin() + g.d0 * th0.sin();
        let (xr, yr, th1r) = (r.q_ref[0], r.q_ref[1], r.q_ref[2]);
        // Written by hand into a reused buffer: a serde_json::Value tree would allocate dozens of
        // times per message.
        let mut text = std::mem::take(&mut self.text);
        text.clear();
        text.push_str("{\"transforms\":[");
        for (i, (child, x, y, yaw)) in
            [("trailer", x, y, th1), ("tractor", p0x, p0y, th0), ("reference", xr, yr, th1r)]
                .into_iter()
                .enumerate()
        {
            if i > 0 {
                text.push(',');
            }
            write_transform(&mut text, t_ns, child, x, y, yaw);
        }
        text.push_str("]}");
        let ch = self.tf;
        let res = self.write(ch, t_ns, |out| out.extend_from_slice(text.as_bytes()));
        self.text = text;
        res
    }

    /// Finishes the file as complete (idempotent).
    ///
    /// # Errors
    /// MCAP and I/O errors.
    pub fn finish(&mut self) -> Result<(), SimError> {
        self.close(true)
    }

    /// Finishes the file; a created one goes to its place (`complete`) or beside it.
    fn close(&mut self, complete: bool) -> Result<(), SimError> {
        let Some(w) = self.writer.take() else { return Ok(()) };
        finish_log(w, std::mem::take(&mut self.metadata), self.placement.take(), complete)
    }
}

/// Finishes an MCAP log: its metadata records, the summary section, a flush. A file created
/// under a temporary name ([`Placement`]) then goes to its place when `complete`, or beside it
/// tagged `interrupted` (a signal asked the run to stop) or `partial`; a file that could not be
/// finished is removed and the error names its destination. The one way every ttwr log ends
/// (the single-trailer and the N-trailer logs).
pub(crate) fn finish_log<W: std::io::Write>(
    mut w: McapWriter<W>,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    placement: Option<Placement>,
    complete: bool,
) -> Result<(), SimError> {
    let written = (|| -> Result<(), SimError> {
        for (name, map) in &metadata {
            w.write_metadata(name, map)?;
        }
        w.finish()?;
        Ok(())
    })();
    let Some(p) = placement else { return written };
    match written {
        Ok(()) if complete => atomic::place(&p.tmp, &p.dest),
        Ok(()) => atomic::place(&p.tmp, &atomic::tagged_path(&p.dest, incomplete_tag())),
        Err(e) => {
            let _ = std::fs::remove_file(&p.tmp);
            Err(SimError::in_file(&p.dest, e))
        }
    }
}

/// The tag of a log that did not complete: `interrupted` when a signal asked the run to stop,
/// else `partial`.
pub fn incomplete_tag() -> &'static str {
    if crate::interrupt::requested().is_some() { "interrupted" } else { "partial" }
}

/// Writes the next message of `channel` to `writer` (none once finished), numbered by
/// `sequence`, its data appended by `encode` to the writer's chunk: [`McapSink`]'s writing, apart
/// from the sink so that an encoder of the sink's can be borrowed beside it.
fn put_message<W: Write>(
    writer: &mut Option<McapWriter<W>>,
    sequence: &mut u32,
    channel: u16,
    log_time: u64,
    encode: impl FnOnce(&mut Vec<u8>),
) -> Result<(), SimError> {
    *sequence = sequence.wrapping_add(1);
    if let Some(w) = writer.as_mut() {
        w.message_with(channel, *sequence, log_time, log_time, encode)?;
    }
    Ok(())
}

pub(crate) fn json_map(v: &serde_json::Value) -> BTreeMap<String, String> {
    match v {
        serde_json::Value::Object(m) => m.iter().map(|(k, v)| (k.clone(), v.to_string())).collect(),
        other => BTreeMap::from([("value".to_owned(), other.to_string())]),
    }
}

impl<W: Write> McapSink<W> {
    /// Writes the control message of the loop at `step` with these field values
    /// ([`control_values`]): the part of [`Sink::on_loop`] after the signal check, what
    /// the writer thread does with a loop record (public so that a benchmark can time the
    /// writer alone).
    ///
    /// # Errors
    /// MCAP and I/O errors.
    pub fn write_loop(&mut self, step: u64, values: &[f64; CONTROL_FIELDS.len()]) -> Result<(), SimError> {
        let (channel, log_time, encoder) = (self.control, ns(step, self.dt_ns), &mut self.control_encoder);
        // Encoded straight into the writer's open chunk, the encoder borrowed beside the writer.
        put_message(&mut self.writer, &mut self.sequence, channel, log_time, |out| {
            encoder.encode_into(values, out);
        })
    }

    /// Notes the sample and writes its transforms when the 3D view is due: the part of
    /// [`Sink::on_sample`] after the signal check, what the writer thread does with a sample
    /// record (public for the same benchmark).
    ///
    /// # Errors
    /// MCAP and I/O errors.
    pub fn write_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        self.note_sample(r.t_s, r.gamma_hat);
        if r.step.is_multiple_of(self.viz_every) {
            self.write_transforms(r)?;
        }
        Ok(())
    }

    /// Writes the estimator's message of `step` and the camera's, if a pose was delivered
    /// (`estimate_values`; nothing for a run without sensors): the part of
    /// [`Sink::on_estimate`] the writer thread does.
    ///
    /// # Errors
    /// MCAP and I/O errors.
    pub fn write_estimate(&mut self, step: u64, t_s: f64, values: &EstimateValues) -> Result<(), SimError> {
        let Some((estimate_channel, camera_channel)) = self.estimate else {
            return Ok(());
        };
        let t_ns = ns(step, self.dt_ns);
        let mut text = std::mem::take(&mut self.text);
        text.clear();
        estimate::write_message_json(&mut text, t_s, &ESTIMATE_FIELDS, &values.estimate);
        let mut res = self.write(estimate_channel, t_ns, |out| out.extend_from_slice(text.as_bytes()));
        if let (Ok(()), Some(camera)) = (&res, &values.camera) {
            text.clear();
            estimate::write_message_json(&mut text, t_s, &CAMERA_FIELDS, camera);
            res = self.write(camera_channel, t_ns, |out| out.extend_from_slice(text.as_bytes()));
        }
        self.text = text;
        res
    }

    /// Notes the time and γ̂ of the latest sample: what an interrupted run's `result` says.
    fn note_sample(&mut self, t_s: f64, gamma_hat: nalgebra::Vector4<f64>) {
        self.last = Some((t_s, gamma_hat));
    }

    /// Records in the `result` metadata that `signal` stopped the run at `t_s`, as a failed run
    /// (`survived` false, `interrupted` true, the time in `t_end` and `failure`, γ̂ then, and
    /// no window metrics).
    fn mark_interrupted(&mut self, signal: i32, t_s: f64, gamma_hat: &nalgebra::Vector4<f64>) -> SimError {
        let e = SimError::Interrupted { signal, t_s: Some(t_s) };
        let ttwr = self.metadata.get("ttwr").cloned().unwrap_or_default();
        let name = |k: &str| serde_json::Value::from(ttwr.get(k).cloned().unwrap_or_default());
        let result = json!({
            "scenario": name("scenario"), "controller": name("controller"), "mode": name("mode"),
            "survived": false, "interrupted": true, "t_end": t_s, "failure": e.to_string(),
            "gamma_hat": gamma_hat.as_slice(), "windows": {},
        });
        self.metadata.insert("result".to_owned(), json_map(&result));
        e
    }
}

impl<W: Write> Sink for McapSink<W> {
    fn on_loop(&mut self, r: &LoopRecord<'_>) -> Result<(), SimError> {
        if let Some(signal) = crate::interrupt::requested() {
            return Err(self.mark_interrupted(signal, r.t_s, &r.gamma_hat));
        }
        self.write_loop(r.step, &control_values(r))
    }

    // The 3D view follows the plant at its own rate, whatever the controller's.
    fn on_sample(&mut self, r: &SampleRecord) -> Result<(), SimError> {
        if let Some(signal) = crate::interrupt::requested() {
            return Err(self.mark_interrupted(signal, r.t_s, &r.gamma_hat));
        }
        self.write_sample(r)
    }

    fn on_estimate(&mut self, r: &EstimateRecord<'_>) -> Result<(), SimError> {
        self.write_estimate(r.step, r.t_s, &estimate_values(r))
    }

    fn end(&mut self, summary: &Summary) -> Result<(), SimError> {
        self.metadata.insert("result".to_owned(), json_map(&serde_json::to_value(summary)?));
        self.finish()
    }
}

impl<W: Write> Drop for McapSink<W> {
    fn drop(&mut self) {
        // An early exit must still leave a readable file; errors here have nowhere to go. A run
        // that another sink stopped on a signal is marked interrupted here.
        if let (Some(signal), Some((t, g))) = (crate::interrupt::requested(), self.last)
            && self.writer.is_some()
            && !self.metadata.contains_key("result")
        {
            let _ = self.mark_interrupted(signal, t, &g);
        }
        let _ = self.close(false);
    }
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
