//! `ttwr-sim run … --live`: a real WebSocket client (the Foxglove protocol, subprotocol
//! `foxglove.sdk.v1`) subscribes before the first message (`--live-wait`) and gets every
//! message of the log, in order, byte for byte; an address in use is one error line and writes
//! nothing; a client leaving mid-run changes nothing in the log.

#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::collections::BTreeMap;
use std::io::{BufRead, BufReader};
use std::net::{TcpListener, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::Duration;

use ttwr_sim::log::{Event, scan};
use tungstenite::client::IntoClientRequest;
use tungstenite::protocol::WebSocket;
use tungstenite::{Message, http::HeaderValue};

/// The log's messages per topic: (log time \[ns\], bytes), in file order.
type Messages = BTreeMap<String, Vec<(u64, Vec<u8>)>>;

/// The messages of an MCAP file per topic, read back with the crate's own reader.
fn log_messages(path: &Path) -> Messages {
    let bytes = std::fs::read(path).unwrap();
    let mut topics = BTreeMap::new();
    let mut out = Messages::new();
    let end = scan(&bytes, &mut |e| match e {
        Event::Channel(c) => {
            topics.insert(c.id, c.topic);
        }
        Event::Message(m) => {
            out.entry(topics[&m.channel_id].clone()).or_default().push((m.log_time, m.data.to_vec()));
        }
        _ => {}
    })
    .unwrap();
    assert!(end.complete && end.problem.is_none(), "{end:?}");
    out
}

/// `ttwr-sim run paper-ideal --out <dir>/<name> ARGS…` started, its stderr read on a thread:
/// the child, the served address once said, and the thread that returns the whole stderr.
fn start_live(dir: &Path, name: &str, args: &[&str]) -> (Child, mpsc::Receiver<String>, JoinHandle<String>) {
    let out = dir.join(name);
    let mut child = Command::new(env!("CARGO_BIN_EXE_ttwr-sim"))
        .args(["run", "paper-ideal", "--out", out.to_str().unwrap()])
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let stderr = child.stderr.take().unwrap();
    let (tx, rx) = mpsc::channel();
    let reader = std::thread::spawn(move || {
        let mut all = String::new();
        for line in BufReader::new(stderr).lines() {
            let line = line.unwrap();
            if let Some(addr) = line.strip_prefix("live: serving on ws://") {
                let _ = tx.send(addr.to_owned());
            }
            all.push_str(&line);
            all.push('\n');
        }
        all
    });
    (child, rx, reader)
}

/// A Foxglove WebSocket client of `addr`, its reads bounded so that a test cannot hang.
fn connect(addr: &str) -> WebSocket<TcpStream> {
    let stream = TcpStream::connect(addr).unwrap();
    stream.set_read_timeout(Some(Duration::from_secs(30))).unwrap();
    let mut request = format!("ws://{addr}").into_client_request().unwrap();
    request.headers_mut().insert("Sec-WebSocket-Protocol", HeaderValue::from_static("foxglove.sdk.v1"));
    let (ws, response) = tungstenite::client(request, stream).unwrap();
    assert_eq!(
        response.headers().get("Sec-WebSocket-Protocol").and_then(|v| v.to_str().ok()),
        Some("foxglove.sdk.v1")
    );
    ws
}

/// Reads the server's JSON until every topic of `topics` is advertised: topic → channel id.
fn advertised(ws: &mut WebSocket<TcpStream>, topics: &[&str]) -> BTreeMap<String, u64> {
    let mut ids = BTreeMap::new();
    while !topics.iter().all(|t| ids.contains_key(*t)) {
        let Message::Text(text) = ws.read().unwrap() else { continue };
        let v: serde_json::Value = serde_json::from_str(text.as_str()).unwrap();
        if v["op"] == "advertise" {
            for c in v["channels"].as_array().unwrap() {
                ids.insert(c["topic"].as_str().unwrap().to_owned(), c["id"].as_u64().unwrap());
            }
        }
    }
    ids
}

/// Subscribes to `topics` in one `subscribe` op, subscription id i + 1 for `topics[i]`
/// (`/ttwr/control` last: the run starts when it is subscribed).
fn subscribe(ws: &mut WebSocket<TcpStream>, ids: &BTreeMap<String, u64>, topics: &[&str]) {
    let subs: Vec<serde_json::Value> = topics
        .iter()
        .enumerate()
        .map(|(i, t)| serde_json::json!({"id": i + 1, "channelId": ids[*t]}))
        .collect();
    let op = serde_json::json!({"op": "subscribe", "subscriptions": subs});
    ws.send(Message::text(op.to_string())).unwrap();
}

/// One binary message frame: opcode 0x01, subscription id (u32), log time (u64), payload.
fn message_frame(bytes: &[u8]) -> Option<(u32, u64, Vec<u8>)> {
    if bytes.len() < 13 || bytes[0] != 0x01 {
        return None;
    }
    let sub = u32::from_le_bytes(bytes[1..5].try_into().ok()?);
    let t = u64::from_le_bytes(bytes[5..13].try_into().ok()?);
    Some((sub, t, bytes[13..].to_vec()))
}

/// Every control message of a 50 s paper-ideal run at 10 times real time reaches a client that
/// subscribed before the first message, in order, with the log's log times and bytes; so do
/// the transforms and the scene; the log is the one a run without `--live` writes.
#[test]
fn a_subscribed_client_gets_every_message_of_the_log() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, addr, stderr) =
        start_live(dir.path(), "live.mcap", &["--live", "127.0.0.1:0", "--speed", "10", "--live-wait", "60"]);
    let addr = addr.recv_timeout(Duration::from_secs(60)).expect("the server says its address");
    let mut ws = connect(&addr);
    let topics = ["/scene", "/tf", "/ttwr/control"];
    let ids = advertised(&mut ws, &topics);
    subscribe(&mut ws, &ids, &topics);
    let started = std::time::Instant::now();
    let mut got = Messages::new();
    loop {
        match ws.read() {
            Ok(Message::Binary(b)) => {
                if let Some((sub, t, data)) = message_frame(&b) {
                    got.entry(topics[sub as usize - 1].to_owned()).or_default().push((t, data));
                }
            }
            Ok(Message::Close(_)) | Err(tungstenite::Error::ConnectionClosed) => break,
            Ok(_) => {}
            Err(e) => panic!("{e}"),
        }
    }
    let elapsed = started.elapsed();
    let status = child.wait().unwrap();
    let err = stderr.join().unwrap();
    assert!(status.success(), "{err}");
    // Paced: 50 s of simulated time at 10 times real time takes about 5 s, not the ~0.3 s of an
    // unpaced run.
    assert!(elapsed >= Duration::from_secs_f64(4.5), "{elapsed:?}");
    let want = log_messages(&dir.path().join("live.mcap"));
    for topic in topics {
        let (w, g) = (&want[topic], got.get(topic).map(Vec::as_slice).unwrap_or_default());
        assert_eq!(w.len(), g.len(), "{topic}: {} in the log, {} received", w.len(), g.len());
        assert!(w.as_slice() == g, "{topic}: the messages received differ from the log's");
    }
    assert_eq!(want["/ttwr/control"].len(), 50_001);
    assert_live_log_is_a_plain_runs(dir.path());
}

/// Whether the child exited with success.
fn wait_ok(mut child: Child) -> bool {
    child.wait().unwrap().success()
}

/// The two runs' logs and summaries are byte for byte the same.
/// Runs the same scenario without `--live` into `plain.mcap` and checks that the live run's
/// `live.mcap` and summary are byte for byte the same.
fn assert_live_log_is_a_plain_runs(dir: &Path) {
    let (plain, _, plain_err) = start_live(dir, "plain.mcap", &[]);
    assert!(wait_ok(plain), "{}", plain_err.join().unwrap());
    assert_same_run(dir, "plain", "live");
}

fn assert_same_run(dir: &Path, a: &str, b: &str) {
    for ext in ["mcap", "summary.json"] {
        let (pa, pb) = (dir.join(format!("{a}.{ext}")), dir.join(format!("{b}.{ext}")));
        assert!(std::fs::read(&pa).unwrap() == std::fs::read(&pb).unwrap(), "{pa:?} differs from {pb:?}");
    }
}

/// A client that leaves mid-run: the run goes on to the end, and its log and summary are the
/// ones of a run without `--live`.
#[test]
fn a_client_leaving_mid_run_changes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let (child, addr, stderr) =
        start_live(dir.path(), "live.mcap", &["--live", "127.0.0.1:0", "--speed", "25", "--live-wait", "60"]);
    let addr = addr.recv_timeout(Duration::from_secs(60)).expect("the server says its address");
    let mut ws = connect(&addr);
    let topics = ["/tf", "/ttwr/control"];
    let ids = advertised(&mut ws, &topics);
    subscribe(&mut ws, &ids, &topics);
    let mut control = 0;
    while control < 200 {
        if let Message::Binary(b) = ws.read().unwrap()
            && message_frame(&b).is_some_and(|(sub, _, _)| sub == 2)
        {
            control += 1;
        }
    }
    // Gone without a goodbye: the socket is dropped mid-stream.
    drop(ws);
    assert!(wait_ok(child), "{}", stderr.join().unwrap());
    assert_live_log_is_a_plain_runs(dir.path());
}

/// A client that subscribes to everything and then reads nothing, at `--speed max`: the SDK
/// drops what it cannot take, the run ends in seconds (not when the client goes), and the log
/// and summary are the ones of a run without `--live`.
#[test]
fn a_client_that_stops_reading_does_not_hold_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let (mut child, addr, stderr) = start_live(
        dir.path(),
        "live.mcap",
        &["--live", "127.0.0.1:0", "--speed", "max", "--live-wait", "60"],
    );
    let addr = addr.recv_timeout(Duration::from_secs(60)).expect("the server says its address");
    let mut ws = connect(&addr);
    let topics = ["/scene", "/tf", "/ttwr/control"];
    let ids = advertised(&mut ws, &topics);
    subscribe(&mut ws, &ids, &topics);
    let started = std::time::Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if started.elapsed() > Duration::from_secs(30) {
            child.kill().unwrap();
            panic!("the run waited for a client that reads nothing");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    assert!(status.success(), "{}", stderr.join().unwrap());
    drop(ws);
    assert_live_log_is_a_plain_runs(dir.path());
}

/// An address already in use: one error line naming `--live` and the address, a failing exit
/// code, and neither log nor summary written.
#[test]
fn an_address_in_use_is_one_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let taken = TcpListener::bind("127.0.0.1:0").unwrap();
    let addr = taken.local_addr().unwrap().to_string();
    let (mut child, _, stderr) = start_live(dir.path(), "live.mcap", &["--live", &addr]);
    let status = child.wait().unwrap();
    let err = stderr.join().unwrap();
    assert!(!status.success());
    let lines: Vec<&str> = err.lines().collect();
    assert_eq!(lines.len(), 1, "{err}");
    assert!(lines[0].starts_with(&format!("error: --live {addr}: address in use")), "{err}");
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "{left:?}");
}

/// Bad `--live`, `--speed`, `--live-wait` values: one line naming the flag, before anything runs.
#[test]
fn bad_live_flags_are_one_line_naming_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    for (args, flag) in [
        (vec!["--live", "localhost"], "--live"),
        (vec!["--live", "127.0.0.1:0", "--speed", "0"], "--speed"),
        (vec!["--live", "127.0.0.1:0", "--speed", "fast"], "--speed"),
        (vec!["--live", "127.0.0.1:0", "--live-wait", "-1"], "--live-wait"),
    ] {
        let (mut child, _, stderr) = start_live(dir.path(), "bad.mcap", &args);
        let status = child.wait().unwrap();
        let err = stderr.join().unwrap();
        assert!(!status.success());
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with(&format!("error: invalid {flag}: ")), "{args:?}: {err}");
    }
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "{left:?}");
}
