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
use std::io::Write;
use std::path::Path;
use ttwr_core::flat::FlatOutput;

mod estimate;
pub(crate) mod file;
mod record_queue;
pub(crate) mod scene;
mod threaded;

use crate::log::compression::LogCompression;
pub use estimate::{
    CAMERA_FIELDS, CAMERA_TOPIC, ESTIMATE_FIELDS, ESTIMATE_TOPIC, EstimateValues, estimate_values,
};
pub use file::{LogFile, incomplete_tag};
use file::{Placement, create_log, finish_log, json_map};
use scene::{
    FRAME_TRANSFORMS_SCHEMA, SCENE_UPDATE_SCHEMA, reference_entity, sampled_path, scene_json, tractor_entity,
    trailer_entity, write_transform,
};
pub use threaded::ThreadedMcapSink;

use crate::error::SimError;
use crate::log::control_message::{self, CONTROL_FIELDS, control_values};
use crate::log::write::{McapWriter, MessageTee};
use crate::record::summary::Summary;
use crate::record::{EstimateRecord, LoopRecord, SampleRecord, Sink};
use crate::sim::Simulation;

/// The library named in every ttwr log's MCAP header.
pub(crate) const LIBRARY: &str = concat!("ttwr-sim ", env!("CARGO_PKG_VERSION"));

pub use crate::log::control_message::CONTROL_TOPIC;
/// Topic of the frame transforms.
pub const TF_TOPIC: &str = "/tf";
/// Topic of the scene.
pub const SCENE_TOPIC: &str = "/scene";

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

#[derive(Debug, Clone, Copy)]
struct Geometry {
    d1: f64,
    d0: f64,
    b: f64,
}

fn ns(step: u64, dt_ns: u64) -> u64 {
    step * dt_ns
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

    /// Adds `entities` (`foxglove.SceneEntity` JSON, e.g. obstacles) to the static scene: one more
    /// `/scene` message at t = 0.
    ///
    /// # Errors
    /// MCAP and JSON errors.
    pub fn add_entities(&mut self, entities: Vec<serde_json::Value>) -> Result<(), SimError> {
        let bytes = serde_json::to_vec(&serde_json::json!({"deletions": [], "entities": entities}))?;
        let ch = self.scene;
        self.write(ch, 0, |out| out.extend_from_slice(&bytes))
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

/// Writes the next message of `channel` to `writer` (none once finished), numbered by
/// `sequence`, its data appended by `encode` to the writer's chunk: the sinks' writing
/// ([`McapSink`]'s and the N-trailer's), apart from a sink so that an encoder of the sink's can
/// be borrowed beside it.
pub(crate) fn put_message<W: Write>(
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
