//! The MCAP log of an N-trailer run: every body in Foxglove's 3D panel (`/tf` and `/scene`, the
//! schemas and entity shapes of [`crate::log::sink`]: a `tractor` frame and `trailer1` …
//! `trailerN`, plus the last trailer's reference) and the chain's state on `/ttwr/chain`
//! (`ttwr.ChainLoop`, protobuf: [`crate::ntrailer::message`]), every `viz_period_s`. The
//! scenario and the summary are MCAP metadata. The file is written beside its destination and
//! moved there when the run ends (`<stem>.partial.mcap` when it stops early), as the
//! single-trailer logs are.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::Path;

use crate::error::SimError;
use crate::log::compression::LogCompression;
use crate::log::sink::file::{LogFile, Placement, create_log, finish_log, json_map};
use crate::log::sink::scene::{
    FRAME_TRANSFORMS_SCHEMA, SCENE_UPDATE_SCHEMA, reference_entity, sampled_path, scene_json, tractor_entity,
    trailer_entity, write_transform,
};
use crate::log::sink::{LIBRARY, SCENE_TOPIC, TF_TOPIC, put_message};
use crate::log::write::McapWriter;
use crate::ntrailer::message::{CHAIN_MESSAGE, ChainEncoder, chain_values};
use crate::ntrailer::run::{ChainRecord, ChainSink, ChainSummary};
use crate::scenario::chain::ChainScenario;

/// The frame of body `body` (0 the tractor).
fn frame(body: usize) -> String {
    if body == 0 { "tractor".to_owned() } else { format!("trailer{body}") }
}

/// Writes one chain run to MCAP.
pub struct ChainMcapSink<W: Write> {
    writer: Option<McapWriter<W>>,
    tf: u16,
    scene: u16,
    chain: u16,
    chain_encoder: ChainEncoder,
    sequence: u32,
    dt_ns: u64,
    frames: Vec<String>,
    text: String,
    metadata: BTreeMap<String, BTreeMap<String, String>>,
    placement: Option<Placement>,
}

impl ChainMcapSink<LogFile> {
    /// Creates the log at `path` (written as a temporary file until the run ends).
    ///
    /// # Errors
    /// I/O and MCAP errors, naming the file.
    pub fn create(path: &Path, s: &ChainScenario, compression: LogCompression) -> Result<Self, SimError> {
        let (mut sink, placement) = create_log(path, |w| Self::new(w, s, compression))?;
        sink.placement = Some(placement);
        Ok(sink)
    }
}

impl<W: Write> ChainMcapSink<W> {
    /// Starts the stream on `w`: schemas, channels, metadata and the static scene.
    ///
    /// # Errors
    /// MCAP and JSON errors.
    pub fn new(w: W, s: &ChainScenario, compression: LogCompression) -> Result<Self, SimError> {
        let mut writer = McapWriter::new(w, compression, LIBRARY)?;
        let tf_schema = writer.add_schema(
            "foxglove.FrameTransforms",
            "jsonschema",
            FRAME_TRANSFORMS_SCHEMA.as_bytes(),
        )?;
        let scene_schema =
            writer.add_schema("foxglove.SceneUpdate", "jsonschema", SCENE_UPDATE_SCHEMA.as_bytes())?;
        let chain_schema =
            writer.add_schema(CHAIN_MESSAGE.schema_name, "protobuf", &CHAIN_MESSAGE.descriptor_set())?;
        let no_meta = BTreeMap::new();
        let tf = writer.add_channel(tf_schema, TF_TOPIC, "json", &no_meta)?;
        let scene = writer.add_channel(scene_schema, SCENE_TOPIC, "json", &no_meta)?;
        let chain = writer.add_channel(chain_schema, CHAIN_MESSAGE.topic, "protobuf", &no_meta)?;
        let mut metadata = BTreeMap::new();
        metadata.insert(
            "ttwr".to_owned(),
            BTreeMap::from([
                ("software".to_owned(), format!("ttwr-sim {}", env!("CARGO_PKG_VERSION"))),
                ("scenario".to_owned(), s.name.clone()),
                ("controller".to_owned(), s.controller.name().to_owned()),
                ("trailers".to_owned(), s.trailers.to_string()),
                ("dt_s".to_owned(), s.dt_s.to_string()),
                ("fields".to_owned(), CHAIN_MESSAGE.fields.join(",")),
            ]),
        );
        metadata.insert("scenario".to_owned(), json_map(&serde_json::to_value(s)?));
        let mut sink = Self {
            writer: Some(writer),
            tf,
            scene,
            chain,
            chain_encoder: ChainEncoder::default(),
            sequence: 0,
            dt_ns: (s.dt_s * 1e9).round() as u64,
            frames: (0..=s.trailers).map(frame).collect(),
            text: String::with_capacity(2048),
            metadata,
            placement: None,
        };
        sink.write_scene(scene, s)?;
        Ok(sink)
    }

    /// Adds `entities` (`foxglove.SceneEntity` JSON, e.g. obstacles) to the static scene: one more
    /// `/scene` message at t = 0.
    ///
    /// # Errors
    /// MCAP and JSON errors.
    pub fn add_entities(&mut self, entities: Vec<serde_json::Value>) -> Result<(), SimError> {
        let bytes = serde_json::to_vec(&serde_json::json!({"deletions": [], "entities": entities}))?;
        let scene = self.scene;
        self.write(scene, 0, &bytes)
    }

    fn write(&mut self, channel: u16, log_time: u64, data: &[u8]) -> Result<(), SimError> {
        put_message(&mut self.writer, &mut self.sequence, channel, log_time, |out| {
            out.extend_from_slice(data)
        })
    }

    fn write_scene(&mut self, channel: u16, s: &ChainScenario) -> Result<(), SimError> {
        let params = ttwr_core::ntrailer::NTrailerParams::<f64, 1>::paper_chain();
        let (b, length) = (params.tractor.b_m, params.trailers[0].length_m);
        let track = &s.track;
        let points = sampled_path(s.duration_s, |t| track.point(t));
        let mut others = vec![tractor_entity(b, 0.0)];
        others.extend((1..=s.trailers).map(|i| trailer_entity(&frame(i), length)));
        others.push(reference_entity());
        let bytes = scene_json(&points, others)?;
        self.write(channel, 0, &bytes)
    }

    /// Finishes the file; a created one goes to its place (`complete`) or beside it.
    fn close(&mut self, complete: bool) -> Result<(), SimError> {
        let Some(w) = self.writer.take() else { return Ok(()) };
        finish_log(w, std::mem::take(&mut self.metadata), self.placement.take(), complete)
    }
}

impl<W: Write> ChainSink for ChainMcapSink<W> {
    fn on_record(&mut self, r: &ChainRecord) -> Result<(), SimError> {
        let t_ns = r.step * self.dt_ns;
        let mut text = std::mem::take(&mut self.text);
        text.clear();
        text.push_str("{\"transforms\":[");
        for body in 0..r.bodies {
            let [x, y, yaw] = r.poses[body];
            write_transform(&mut text, t_ns, &self.frames[body], x, y, yaw);
            text.push(',');
        }
        let [xr, yr, thr] = r.reference_poses[r.bodies - 1];
        write_transform(&mut text, t_ns, "reference", xr, yr, thr);
        text.push_str("]}");
        let tf = self.tf;
        let written = self.write(tf, t_ns, text.as_bytes());
        self.text = text;
        written?;
        // Encoded straight into the writer's open chunk, the encoder borrowed beside the writer.
        let (values, encoder) = (chain_values(r), &mut self.chain_encoder);
        put_message(&mut self.writer, &mut self.sequence, self.chain, t_ns, |out| {
            encoder.encode_into(&values, out);
        })
    }

    fn end(&mut self, summary: &ChainSummary) -> Result<(), SimError> {
        self.metadata.insert("result".to_owned(), json_map(&serde_json::to_value(summary)?));
        self.close(true)
    }
}

impl<W: Write> Drop for ChainMcapSink<W> {
    fn drop(&mut self) {
        // An early exit still leaves a readable file; errors here have nowhere to go.
        let _ = self.close(false);
    }
}
