//! `ttwr-sim recover`: a damaged or unfinished log rewritten as a valid one.

use std::path::PathBuf;

use anyhow::Result;

use super::output::say;

/// Rewrites `file` into `out` (default `<name>.recovered.mcap` beside it) and says what it kept.
pub(crate) fn recover(file: &std::path::Path, out: Option<PathBuf>) -> Result<()> {
    let out = out.unwrap_or_else(|| ttwr_sim::log::default_output(file));
    let r = ttwr_sim::log::recover_file(file, &out)?;
    let state = match &r.problem {
        None => "the source was complete".to_owned(),
        Some(p) => format!("the source was damaged: {p}"),
    };
    // The chunks' compression is said: a recovery that changed it would otherwise go unseen.
    let compression = if r.compression_kept {
        format!("{} chunks, as the source's", r.compression.name())
    } else {
        format!("{} chunks: the source has no chunk ttwr reads", r.compression.name())
    };
    say(&format!(
        "{} messages from {} chunks ({} damaged chunks skipped) written to {} ({compression}); {state}\n",
        r.messages,
        r.chunks,
        r.damaged_chunks,
        out.display()
    ))
}
