//! The live view's server: the Foxglove SDK's WebSocket server, and the tee that publishes
//! each channel and message of the log on it as the log's writer writes them.

use std::net::SocketAddr;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};

use super::LiveOptions;
use super::pace::Pacer;
use crate::error::SimError;
use crate::log::sink::{CONTROL_TOPIC, SCENE_TOPIC};
use crate::log::write::{MessageTee, TeeSchema};

/// Messages queued per client before the SDK drops the oldest: ~8 s of a 1 kHz run at real
/// time, so that only a client that really falls behind loses any.
const CLIENT_BACKLOG: usize = 8192;

/// How long clients still connected when the run ends get to receive what is queued for them
/// before the server closes: the SDK drops a client's queue when it stops.
const DRAIN: Duration = Duration::from_secs(1);

/// How long the run waits for the server to close its connections: a client that stops
/// reading would otherwise hold the run until it goes away.
const CLOSE: Duration = Duration::from_secs(2);

/// A message kept to be sent again: its channel, bytes and log time \[ns\].
type Kept = (Arc<RawChannel>, Vec<u8>, u64);

/// What the server's listener and the tee share.
#[derive(Default)]
struct Shared {
    /// Whether a client has subscribed to `/ttwr/control` (what `wait_s` waits for).
    control_subscribed: Mutex<bool>,
    subscribed: Condvar,
    /// The scene's channel and its message (with log time), sent again to each client that
    /// subscribes after it went out: the scene is written once, at the start of the log.
    scene: Mutex<Option<Kept>>,
}

/// A lock, whether or not another thread panicked holding it (the data are plain values).
fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Hears the clients' subscriptions.
struct Listener(Arc<Shared>);

impl ServerListener for Listener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        if channel.topic() == CONTROL_TOPIC {
            *lock(&self.0.control_subscribed) = true;
            self.0.subscribed.notify_all();
        }
        if channel.topic() == SCENE_TOPIC
            && let Some((scene, bytes, t_ns)) = lock(&self.0.scene).as_ref()
        {
            scene.log_with_meta_to_sink(bytes, PartialMetadata::with_log_time(*t_ns), client.sink_id());
        }
    }
}

/// A running live server. [`LiveServer::close`] (or dropping it) stops it.
pub struct LiveServer {
    context: Arc<Context>,
    handle: Option<WebSocketServerHandle>,
    shared: Arc<Shared>,
    options: LiveOptions,
}

impl LiveServer {
    /// Binds `options.addr` and serves; says `live: serving on ws://IP:PORT` on stderr.
    ///
    /// # Errors
    /// [`SimError::Live`] when the address cannot be bound.
    pub fn start(options: &LiveOptions) -> Result<Self, SimError> {
        // A context of its own per run: its channels are this run's only, and go with it.
        let context = Context::new();
        let shared = Arc::new(Shared::default());
        let handle = WebSocketServer::new()
            .context(&context)
            .name(concat!("ttwr-sim ", env!("CARGO_PKG_VERSION")))
            .bind(options.addr.ip().to_string(), options.addr.port())
            .message_backlog_size(CLIENT_BACKLOG)
            .listener(Arc::new(Listener(Arc::clone(&shared))))
            .start_blocking()
            .map_err(|e| bind_error(options, &e))?;
        let bound = SocketAddr::new(options.addr.ip(), handle.port());
        eprintln!("live: serving on ws://{bound}");
        Ok(Self { context, handle: Some(handle), shared, options: options.clone() })
    }

    /// The tee that publishes the log's channels and messages on this server, paced.
    pub fn tee(&self) -> Box<dyn MessageTee> {
        Box::new(LiveTee {
            context: Arc::clone(&self.context),
            shared: Arc::clone(&self.shared),
            channels: Vec::new(),
            scene: None,
            pacer: Pacer::new(self.options.speed),
            wait_s: self.options.wait_s,
            started: false,
        })
    }

    /// Stops the server: clients still connected first get 1 s to receive what is queued
    /// for them; with none connected it stops at once.
    pub fn close(mut self) {
        self.stop();
    }

    fn stop(&mut self) {
        let Some(handle) = self.handle.take() else { return };
        if handle.client_count() > 0 {
            std::thread::sleep(DRAIN);
        }
        // The SDK's stop sends each client a close frame and waits for it to go out, which never
        // happens for a client that stopped reading (its socket is full): the wait is on a
        // thread of its own, and the run waits for it at most CLOSE.
        let shutdown = handle.stop();
        let (done, stopped) = std::sync::mpsc::channel();
        let waiter = std::thread::Builder::new().name("ttwr-live-close".to_owned()).spawn(move || {
            shutdown.wait_blocking();
            let _ = done.send(());
        });
        if waiter.is_ok() && stopped.recv_timeout(CLOSE).is_err() {
            eprintln!(
                "live: a client did not take the server's close within {} s; left to the system",
                CLOSE.as_secs()
            );
        }
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.stop();
    }
}

/// The one line of an address that cannot be served.
fn bind_error(options: &LiveOptions, e: &foxglove::FoxgloveError) -> SimError {
    let reason = match e {
        foxglove::FoxgloveError::Bind(io) if io.kind() == std::io::ErrorKind::AddrInUse => {
            "address in use (another server listens there: stop it, or pick another port, e.g. \
             127.0.0.1:0 for any free one)"
                .to_owned()
        }
        foxglove::FoxgloveError::Bind(io) => format!("cannot listen there: {io}"),
        other => format!("cannot start the live server: {other}"),
    };
    SimError::Live { option: options.option.to_owned(), addr: options.addr.to_string(), reason }
}

/// Publishes what the log's writer writes: each log channel as a raw channel of the same
/// topic, encoding and schema, each message as the same bytes with the same log time.
struct LiveTee {
    context: Arc<Context>,
    shared: Arc<Shared>,
    /// The raw channel of log channel `id` at `id` (none: it could not be made).
    channels: Vec<Option<Arc<RawChannel>>>,
    /// The log's id of the scene's channel.
    scene: Option<u16>,
    pacer: Pacer,
    wait_s: f64,
    /// Whether the first message went out (the wait for a client is before it).
    started: bool,
}

impl LiveTee {
    /// Waits up to `wait_s` for a client to subscribe to `/ttwr/control` (a signal stops the
    /// wait), saying so on stderr.
    fn wait_for_client(&self) {
        if self.wait_s <= 0.0 {
            return;
        }
        eprintln!("live: waiting up to {} s for a client to subscribe to {CONTROL_TOPIC}", self.wait_s);
        // Options made in code skip the parser's check: a wait that is no duration is none.
        let deadline = Instant::now() + Duration::try_from_secs_f64(self.wait_s).unwrap_or_default();
        let mut subscribed = lock(&self.shared.control_subscribed);
        while !*subscribed && crate::interrupt::requested().is_none() {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                eprintln!("live: no client after {} s; running", self.wait_s);
                return;
            }
            // In slices, so that a signal is seen within 100 ms.
            let slice = left.min(Duration::from_millis(100));
            subscribed = match self.shared.subscribed.wait_timeout(subscribed, slice) {
                Ok((guard, _)) => guard,
                Err(poisoned) => poisoned.into_inner().0,
            };
        }
    }
}

impl MessageTee for LiveTee {
    fn channel(&mut self, id: u16, topic: &str, message_encoding: &str, schema: Option<TeeSchema<'_>>) {
        let schema = schema.map(|s| Schema::new(s.name, s.encoding, s.data.to_vec()));
        let channel = self
            .context
            .channel_builder(topic)
            .message_encoding(message_encoding)
            .schema(schema)
            .build_raw()
            .inspect_err(|e| eprintln!("warning: live: {topic} is not served: {e}"))
            .ok();
        let slot = usize::from(id);
        if self.channels.len() <= slot {
            self.channels.resize(slot + 1, None);
        }
        self.channels[slot] = channel;
        if topic == SCENE_TOPIC {
            self.scene = Some(id);
        }
    }

    fn message(&mut self, channel: u16, log_time_ns: u64, data: &[u8]) {
        if !self.started {
            self.started = true;
            self.wait_for_client();
        }
        self.pacer.wait_for(log_time_ns);
        let Some(Some(raw)) = self.channels.get(usize::from(channel)) else { return };
        let meta = PartialMetadata::with_log_time(log_time_ns);
        if self.scene == Some(channel) {
            // Kept and sent under one lock, so that a client subscribing meanwhile gets the
            // scene from here or from the listener, not neither.
            let mut scene = lock(&self.shared.scene);
            *scene = Some((Arc::clone(raw), data.to_vec(), log_time_ns));
            raw.log_with_meta(data, meta);
        } else {
            raw.log_with_meta(data, meta);
        }
    }
}
