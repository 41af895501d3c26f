//! The ground side of the uplink: table images sent to the flight core as
//! the begin / chunk / commit / activate frames of `fsw_core::link`, over
//! any frame link (a TCP socket, a serial device, an in-memory store), with
//! per-command acknowledgement, retry of a lost or corrupted frame, and an
//! abort on repeated failure.
//!
//! The protocol has no sequence numbers, so an ambiguous exchange (no
//! reply, a reply that does not decode, a refused frame, or a reply that
//! does not fit the command) is resolved by asking the flight core for its
//! uplink state (`Status`) before anything is sent again: a chunk whose
//! bytes already arrived, or a commit or activation that already happened,
//! is not repeated. Stale replies (the answer to a duplicated frame) are
//! drained before each command.

use std::collections::VecDeque;
use std::io::{Read, Write};
use std::time::{Duration, Instant};

use fsw_core::HostStore;
use fsw_core::link::{Command, MAX_FRAME_LEN, Telemetry, decode_frame, encode_frame};
use fsw_core::store::{DumpChunk, TableKey, UplinkState};
use fsw_core::{Decision, DecisionWorkspace, UplinkError as FlightUplinkError};
use tables::{TableHeader, TableMeta};

/// Why an upload or an exchange failed.
#[derive(Debug, thiserror::Error)]
pub enum UplinkError {
    /// The link itself failed.
    #[error("link: {0}")]
    Io(#[from] std::io::Error),
    /// A command could not be framed.
    #[error("framing a command: {0}")]
    Frame(fsw_core::link::FrameError),
    /// No valid reply after every retry.
    #[error(
        "no valid reply to the {command} after {attempts} attempts{}",
        if *.upload_aborted { "; the upload was aborted and the active table is unchanged" } else { "" }
    )]
    NoReply {
        /// The command, in words.
        command: String,
        /// Attempts made.
        attempts: u32,
        /// Whether this ended an upload (which was then aborted).
        upload_aborted: bool,
    },
    /// The flight core refused a command.
    #[error("the flight core refused the {command}: {reason}")]
    Refused {
        /// The command.
        command: String,
        /// Its reason.
        reason: FlightUplinkError,
    },
    /// The image is not a table image.
    #[error("not a table image: {0}")]
    Image(tables::TableError),
    /// The active table differs from the image.
    #[error(
        "the active {} differs from the image from byte {offset} on",
        slot_words(*.key)
    )]
    Mismatch {
        /// The slot.
        key: TableKey,
        /// First differing byte (or the shorter length).
        offset: usize,
    },
    /// An unexpected reply.
    #[error("the flight core answered the {command} with an unexpected reply ({reply})")]
    Unexpected {
        /// The command.
        command: String,
        /// The reply.
        reply: String,
    },
}

/// A link that carries whole frames (each ending in its zero byte).
pub trait FrameLink {
    /// Send one frame.
    fn send_frame(&mut self, frame: &[u8]) -> Result<(), UplinkError>;
    /// The next frame (without its zero byte) arriving within `timeout`,
    /// or `None`.
    fn receive_frame(&mut self, timeout: Duration) -> Result<Option<Vec<u8>>, UplinkError>;
}

/// A byte stream whose reads can time out.
pub trait TimedStream: Read + Write {
    /// Set the read timeout.
    fn set_timeout(&mut self, timeout: Duration) -> std::io::Result<()>;
}

impl TimedStream for std::net::TcpStream {
    fn set_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        self.set_read_timeout(Some(timeout.max(Duration::from_millis(1))))
    }
}

impl TimedStream for Box<dyn serialport::SerialPort> {
    fn set_timeout(&mut self, timeout: Duration) -> std::io::Result<()> {
        serialport::SerialPort::set_timeout(self.as_mut(), timeout).map_err(std::io::Error::other)
    }
}

/// Frames over a byte stream: split at zero bytes; an over-long frame is
/// dropped up to its zero (resynchronisation).
pub struct StreamLink<S: TimedStream> {
    stream: S,
    pending: Vec<u8>,
    discarding: bool,
}

impl<S: TimedStream> StreamLink<S> {
    /// A link over `stream`.
    pub fn new(stream: S) -> Self {
        StreamLink {
            stream,
            pending: Vec::new(),
            discarding: false,
        }
    }

    /// The frame already buffered, if any.
    fn buffered_frame(&mut self) -> Option<Vec<u8>> {
        while let Some(end) = self.pending.iter().position(|&b| b == 0) {
            let frame: Vec<u8> = self.pending.drain(..=end).collect();
            let discarding = std::mem::replace(&mut self.discarding, false);
            if !discarding && frame.len() > 1 {
                return Some(frame[..frame.len() - 1].to_vec());
            }
        }
        if self.pending.len() > MAX_FRAME_LEN {
            self.pending.clear();
            self.discarding = true;
        }
        None
    }
}

/// A TCP link (e.g. QEMU's UART with `-serial tcp:…`).
pub fn tcp_link(
    address: &str,
    timeout: Duration,
) -> Result<StreamLink<std::net::TcpStream>, UplinkError> {
    use std::net::ToSocketAddrs;
    let mut last = None;
    for addr in address.to_socket_addrs()? {
        match std::net::TcpStream::connect_timeout(&addr, timeout) {
            Ok(stream) => {
                stream.set_nodelay(true)?;
                return Ok(StreamLink::new(stream));
            }
            Err(e) => last = Some(e),
        }
    }
    Err(UplinkError::Io(last.unwrap_or_else(|| {
        std::io::Error::new(
            std::io::ErrorKind::NotFound,
            format!("{address}: no address"),
        )
    })))
}

/// A serial-device link at `baud` (8N1, no flow control).
pub fn serial_link(
    path: &str,
    baud: u32,
) -> Result<StreamLink<Box<dyn serialport::SerialPort>>, UplinkError> {
    let port = serialport::new(path, baud)
        .timeout(Duration::from_millis(100))
        .open()
        .map_err(std::io::Error::other)?;
    Ok(StreamLink::new(port))
}

/// A link chosen at run time (TCP, serial, in memory).
impl<L: FrameLink + ?Sized> FrameLink for Box<L> {
    fn send_frame(&mut self, frame: &[u8]) -> Result<(), UplinkError> {
        (**self).send_frame(frame)
    }

    fn receive_frame(&mut self, timeout: Duration) -> Result<Option<Vec<u8>>, UplinkError> {
        (**self).receive_frame(timeout)
    }
}

impl<S: TimedStream> FrameLink for StreamLink<S> {
    fn send_frame(&mut self, frame: &[u8]) -> Result<(), UplinkError> {
        self.stream.write_all(frame)?;
        self.stream.flush()?;
        Ok(())
    }

    fn receive_frame(&mut self, timeout: Duration) -> Result<Option<Vec<u8>>, UplinkError> {
        let deadline = Instant::now() + timeout;
        let mut buf = [0u8; 512];
        loop {
            if let Some(frame) = self.buffered_frame() {
                return Ok(Some(frame));
            }
            let now = Instant::now();
            if now >= deadline {
                return Ok(None);
            }
            self.stream.set_timeout(deadline - now)?;
            match self.stream.read(&mut buf) {
                Ok(0) => {
                    return Err(UplinkError::Io(std::io::Error::new(
                        std::io::ErrorKind::UnexpectedEof,
                        "the link closed",
                    )));
                }
                Ok(n) => self.pending.extend_from_slice(&buf[..n]),
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock
                            | std::io::ErrorKind::TimedOut
                            | std::io::ErrorKind::Interrupted
                    ) => {}
                Err(e) => return Err(e.into()),
            }
        }
    }
}

/// Faults of an in-memory link, each a probability per frame and
/// direction.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkFaults {
    /// A frame is lost.
    pub drop: f64,
    /// A frame arrives twice.
    pub duplicate: f64,
    /// One byte of a frame is flipped.
    pub corrupt: f64,
}

/// A flight core in memory behind frames (`fsw_core::link::handle_frame`),
/// with injected faults in both directions (seeded).
pub struct MemoryLink {
    /// The flight core's store.
    pub store: HostStore,
    /// Its decision workspace.
    workspace: Box<DecisionWorkspace>,
    faults: LinkFaults,
    state: u64,
    replies: VecDeque<Vec<u8>>,
}

impl MemoryLink {
    /// A link to `store` with `faults`, seeded.
    pub fn new(store: HostStore, faults: LinkFaults, seed: u64) -> Self {
        MemoryLink {
            store,
            workspace: Box::new(DecisionWorkspace::new()),
            faults,
            state: seed ^ 0x9e37_79b9_7f4a_7c15,
            replies: VecDeque::new(),
        }
    }

    fn uniform(&mut self) -> f64 {
        // SplitMix64.
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    /// The frames that arrive of one sent frame (none, one, or two; maybe
    /// corrupted).
    fn deliver(&mut self, frame: &[u8]) -> Vec<Vec<u8>> {
        if self.uniform() < self.faults.drop {
            return Vec::new();
        }
        let copies = if self.uniform() < self.faults.duplicate {
            2
        } else {
            1
        };
        (0..copies)
            .map(|_| {
                let mut copy = frame.to_vec();
                if self.uniform() < self.faults.corrupt && copy.len() > 1 {
                    let at =
                        ((self.uniform() * (copy.len() - 1) as f64) as usize).min(copy.len() - 2);
                    copy[at] ^= 1 << ((self.uniform() * 8.0) as u32).min(7);
                    if copy[at] == 0 {
                        copy[at] = 0x55;
                    }
                }
                copy
            })
            .collect()
    }
}

impl FrameLink for MemoryLink {
    fn send_frame(&mut self, frame: &[u8]) -> Result<(), UplinkError> {
        for mut arrived in self.deliver(frame) {
            let mut reply = vec![0u8; MAX_FRAME_LEN];
            let body = arrived
                .iter()
                .position(|&b| b == 0)
                .map_or(arrived.len(), |end| end + 1);
            let len = fsw_core::link::handle_frame(
                &mut self.store,
                &mut self.workspace,
                &mut arrived[..body],
                &mut reply,
            )
            .map_err(UplinkError::Frame)?;
            reply.truncate(len);
            for copy in self.deliver(&reply) {
                self.replies.push_back(copy);
            }
        }
        Ok(())
    }

    fn receive_frame(&mut self, _timeout: Duration) -> Result<Option<Vec<u8>>, UplinkError> {
        Ok(self.replies.pop_front().map(|mut frame| {
            if frame.last() == Some(&0) {
                frame.pop();
            }
            frame
        }))
    }
}

/// A decoded reply, owning its bytes.
#[derive(Debug, Clone, PartialEq)]
pub enum Reply {
    /// Applied.
    Ack,
    /// Committed: the staged table's header.
    Committed(TableHeader),
    /// Refused.
    Nak(FlightUplinkError),
    /// Dumped bytes.
    DumpData {
        /// Where they are.
        chunk: DumpChunk,
        /// The bytes.
        data: Vec<u8>,
    },
    /// Uplink state and the slot's active table.
    Status {
        /// Uplink state.
        state: UplinkState,
        /// Active table of the slot.
        active: Option<TableMeta>,
    },
    /// A decision.
    Decision(Decision),
    /// The flight core could not decode the command frame.
    FrameRejected(fsw_core::link::FrameError),
}

impl Reply {
    fn of(telemetry: Telemetry<'_>) -> Reply {
        match telemetry {
            Telemetry::Ack => Reply::Ack,
            Telemetry::Committed(h) => Reply::Committed(h),
            Telemetry::Nak(e) => Reply::Nak(e),
            Telemetry::DumpData { chunk, data } => Reply::DumpData {
                chunk,
                data: data.to_vec(),
            },
            Telemetry::Status { state, active } => Reply::Status { state, active },
            Telemetry::Decision(d) => Reply::Decision(d),
            Telemetry::FrameRejected(e) => Reply::FrameRejected(e),
        }
    }

    /// The reply as a line of text.
    pub fn describe(&self) -> String {
        match self {
            Reply::Ack => "ACK".into(),
            Reply::Committed(h) => format!(
                "COMMITTED {:?} id {} version {} ({} bytes)",
                h.kind,
                h.meta.table_id,
                h.meta.table_version,
                h.image_len()
            ),
            Reply::Nak(e) => format!("NAK: {e}"),
            Reply::DumpData { chunk, data } => format!(
                "DUMP {} bytes at {} of {}",
                data.len(),
                chunk.offset,
                chunk.total
            ),
            Reply::Status { state, active } => format!(
                "STATUS {state:?}, active {}",
                active.map_or("none".to_string(), |m| format!(
                    "id {} version {} digest {}",
                    m.table_id,
                    m.table_version,
                    m.provenance_digest
                        .iter()
                        .take(8)
                        .map(|b| format!("{b:02x}"))
                        .collect::<String>()
                ))
            ),
            Reply::Decision(d) => format!(
                "DECISION {:?}: {} (reasons {:#06x}){}",
                d.point,
                if d.go { "GO" } else { "NO-GO" },
                d.reasons.0,
                d.statistics.map_or(String::new(), |s| format!(
                    ", miss {:.2} m, speed {:.4} m/s, angle {:.2}°, footprint {:.2} m, settle {:.3}",
                    s.miss_distance_m,
                    s.mean_touchdown_speed_m_s,
                    s.mean_impact_angle_deg,
                    s.footprint_3sigma_m,
                    s.settle_probability
                ))
            ),
            Reply::FrameRejected(e) => format!("FRAME REJECTED: {e}"),
        }
    }
}

/// Settings of an uplink session.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UplinkSettings {
    /// Bytes per chunk (at most `MAX_CHUNK_LEN`; 0 = the largest).
    pub chunk_len: usize,
    /// How long to wait for a reply.
    pub timeout: Duration,
    /// Attempts per command before the upload is aborted.
    pub attempts: u32,
    /// How long to wait for stale replies before each command.
    pub drain: Duration,
}

impl Default for UplinkSettings {
    fn default() -> Self {
        UplinkSettings {
            chunk_len: 0,
            timeout: Duration::from_millis(2000),
            attempts: 5,
            drain: Duration::from_millis(0),
        }
    }
}

/// The frame of a command.
pub fn command_frame(command: &Command<'_>) -> Result<Vec<u8>, UplinkError> {
    let mut frame = vec![0u8; MAX_FRAME_LEN];
    let len = encode_frame(command, &mut frame).map_err(UplinkError::Frame)?;
    frame.truncate(len);
    Ok(frame)
}

/// The slot an image belongs in (from its header).
pub fn key_of(image: &[u8]) -> Result<TableKey, UplinkError> {
    let header = tables::decode_header(image).map_err(UplinkError::Image)?;
    Ok(TableKey {
        kind: header.kind,
        table_id: header.meta.table_id,
    })
}

/// The whole frame stream that uploads `images` (begin, chunks, commit,
/// activate per image), concatenated.
pub fn encode_uploads(images: &[Vec<u8>], chunk_len: usize) -> Result<Vec<u8>, UplinkError> {
    let mut stream = Vec::new();
    for image in images {
        let key = key_of(image)?;
        for command in fsw_core::link::upload_commands(key, image, chunk_len) {
            stream.extend(command_frame(&command)?);
        }
    }
    Ok(stream)
}

/// A session with the flight core over `link`; `log` receives one line per
/// exchange (command → reply).
pub struct Session<'l, L: FrameLink> {
    link: &'l mut L,
    settings: UplinkSettings,
    log: &'l mut dyn FnMut(&str),
    /// Frames sent, including retries.
    pub frames_sent: usize,
    /// Commands sent again.
    pub retries: usize,
}

/// A slot in words: "surrogate table 0", "settle-boundary table 2".
pub fn slot_words(key: TableKey) -> String {
    let kind = match key.kind {
        tables::TableKind::Surrogate => "surrogate",
        tables::TableKind::Limits => "limits",
        tables::TableKind::SettleBoundary => "settle-boundary",
    };
    format!("{kind} table {}", key.table_id)
}

/// A command in words, for log lines and error messages.
fn name_of(command: &Command<'_>) -> String {
    match command {
        Command::Chunk { offset, data } => {
            format!("chunk of {} bytes at offset {offset}", data.len())
        }
        Command::Begin { key, total } => {
            format!("begin of {} ({total} bytes)", slot_words(*key))
        }
        Command::Commit => "commit".into(),
        Command::Activate { key } => format!("activation of {}", slot_words(*key)),
        Command::Abort => "abort".into(),
        Command::Dump { key, offset, len } => format!(
            "dump of {len} bytes at offset {offset} of the active {}",
            slot_words(*key)
        ),
        Command::Status { key } => format!("status request for {}", slot_words(*key)),
        Command::Decide { point, .. } => format!(
            "{} decision",
            match point {
                tables::DecisionPoint::Deployment => "deployment",
                tables::DecisionPoint::Braking => "braking",
            }
        ),
    }
}

impl<'l, L: FrameLink> Session<'l, L> {
    /// A session.
    pub fn new(link: &'l mut L, settings: UplinkSettings, log: &'l mut dyn FnMut(&str)) -> Self {
        Session {
            link,
            settings,
            log,
            frames_sent: 0,
            retries: 0,
        }
    }

    fn drain(&mut self) -> Result<(), UplinkError> {
        while self.link.receive_frame(self.settings.drain)?.is_some() {}
        Ok(())
    }

    /// Send `command` once and read one reply; `None` when none decodes in
    /// time.
    fn exchange_once(&mut self, command: &Command<'_>) -> Result<Option<Reply>, UplinkError> {
        self.drain()?;
        let frame = command_frame(command)?;
        self.link.send_frame(&frame)?;
        self.frames_sent += 1;
        let Some(mut reply) = self.link.receive_frame(self.settings.timeout)? else {
            return Ok(None);
        };
        Ok(decode_frame::<Telemetry<'_>>(&mut reply)
            .ok()
            .map(Reply::of))
    }

    /// An idempotent command (status, dump, decide) with retries.
    pub fn request(&mut self, command: &Command<'_>) -> Result<Reply, UplinkError> {
        for attempt in 0..self.settings.attempts.max(1) {
            if attempt > 0 {
                self.retries += 1;
            }
            match self.exchange_once(command)? {
                Some(Reply::FrameRejected(_)) | None => continue,
                Some(reply) => {
                    (self.log)(&format!("{} → {}", name_of(command), reply.describe()));
                    return Ok(reply);
                }
            }
        }
        Err(UplinkError::NoReply {
            command: name_of(command),
            attempts: self.settings.attempts.max(1),
            upload_aborted: false,
        })
    }

    fn status(&mut self, key: TableKey) -> Result<(UplinkState, Option<TableMeta>), UplinkError> {
        match self.request(&Command::Status { key })? {
            Reply::Status { state, active } => Ok((state, active)),
            other => Err(UplinkError::Unexpected {
                command: name_of(&Command::Status { key }),
                reply: other.describe(),
            }),
        }
    }

    /// Whether the state shows that `command` of the upload of `image`
    /// (header `meta`) into `key` already took effect.
    fn took_effect(
        command: &Command<'_>,
        key: TableKey,
        meta: &TableMeta,
        state: &UplinkState,
        active: Option<&TableMeta>,
    ) -> bool {
        match (command, state) {
            (
                Command::Begin { total, .. },
                UplinkState::Receiving {
                    key: k, total: t, ..
                },
            ) => *k == key && t == total,
            (
                Command::Chunk { offset, data },
                UplinkState::Receiving {
                    key: k, received, ..
                },
            ) => *k == key && *received as usize >= *offset as usize + data.len(),
            (Command::Commit, UplinkState::Committed { key: k, header }) => {
                *k == key && header.meta == *meta
            }
            (Command::Activate { .. }, UplinkState::Idle) => active == Some(meta),
            _ => false,
        }
    }

    /// Upload `image` into its slot and activate it. On failure the upload
    /// is aborted (the active table stays what it was). The image is
    /// checked on the ground first (header and CRC).
    pub fn upload(&mut self, image: &[u8]) -> Result<TableKey, UplinkError> {
        let key = key_of(image)?;
        let meta = tables::decode_header(image)
            .map_err(UplinkError::Image)?
            .meta;
        self.upload_as(key, &meta, image)
    }

    /// Upload `image` into `key` without the ground's own check: for fault
    /// injection (an image corrupted after it was checked), so that the
    /// flight core's validation is what refuses it.
    pub fn upload_unchecked(
        &mut self,
        key: TableKey,
        meta: &TableMeta,
        image: &[u8],
    ) -> Result<TableKey, UplinkError> {
        self.upload_as(key, meta, image)
    }

    fn upload_as(
        &mut self,
        key: TableKey,
        meta: &TableMeta,
        image: &[u8],
    ) -> Result<TableKey, UplinkError> {
        let result = self.upload_commands(key, meta, image);
        if result.is_err() {
            // Best effort: the flight core drops a partial upload.
            let _ = self.request(&Command::Abort);
        }
        result.map(|()| key).map_err(|e| match e {
            UplinkError::NoReply {
                command, attempts, ..
            } => UplinkError::NoReply {
                command,
                attempts,
                upload_aborted: true,
            },
            other => other,
        })
    }

    fn upload_commands(
        &mut self,
        key: TableKey,
        meta: &TableMeta,
        image: &[u8],
    ) -> Result<(), UplinkError> {
        // A stale upload left by an earlier session is dropped first.
        let (state, _) = self.status(key)?;
        if state != UplinkState::Idle {
            self.request(&Command::Abort)?;
        }
        for command in fsw_core::link::upload_commands(key, image, self.settings.chunk_len) {
            let mut done = false;
            for attempt in 0..self.settings.attempts.max(1) {
                if attempt > 0 {
                    self.retries += 1;
                    // Did the previous attempt take effect after all?
                    let (state, active) = self.status(key)?;
                    if Self::took_effect(&command, key, meta, &state, active.as_ref()) {
                        (self.log)(&format!(
                            "{} → (took effect; reply lost)",
                            name_of(&command)
                        ));
                        done = true;
                        break;
                    }
                }
                match self.exchange_once(&command)? {
                    Some(reply @ (Reply::Ack | Reply::Committed(_))) => {
                        (self.log)(&format!("{} → {}", name_of(&command), reply.describe()));
                        done = true;
                        break;
                    }
                    Some(Reply::Nak(reason)) => {
                        // A NAK may answer a duplicate of a command that
                        // took effect: check before giving up.
                        let (state, active) = self.status(key)?;
                        if Self::took_effect(&command, key, meta, &state, active.as_ref()) {
                            done = true;
                            break;
                        }
                        if matches!(
                            reason,
                            FlightUplinkError::Overlap { .. }
                                | FlightUplinkError::OutOfOrder { .. }
                        ) {
                            continue;
                        }
                        (self.log)(&format!("{} → NAK: {reason}", name_of(&command)));
                        return Err(UplinkError::Refused {
                            command: name_of(&command),
                            reason,
                        });
                    }
                    _ => continue,
                }
            }
            if !done {
                return Err(UplinkError::NoReply {
                    command: name_of(&command),
                    attempts: self.settings.attempts.max(1),
                    upload_aborted: false,
                });
            }
        }
        Ok(())
    }

    /// The active image of `key`, dumped.
    pub fn dump(&mut self, key: TableKey) -> Result<Option<Vec<u8>>, UplinkError> {
        let mut image = Vec::new();
        loop {
            let offset = u32::try_from(image.len()).unwrap_or(u32::MAX);
            match self.request(&Command::Dump {
                key,
                offset,
                len: fsw_core::link::MAX_CHUNK_LEN as u16,
            })? {
                Reply::DumpData { chunk, data } if chunk.offset == offset && !data.is_empty() => {
                    image.extend(data);
                    if image.len() >= chunk.total as usize {
                        return Ok(Some(image));
                    }
                }
                Reply::Nak(FlightUplinkError::NoActiveTable) => return Ok(None),
                other => {
                    return Err(UplinkError::Unexpected {
                        command: format!("dump of the active {}", slot_words(key)),
                        reply: other.describe(),
                    });
                }
            }
        }
    }

    /// Dump the active table of the image's slot and compare byte for byte.
    pub fn verify(&mut self, image: &[u8]) -> Result<TableKey, UplinkError> {
        let key = key_of(image)?;
        let active = self.dump(key)?.unwrap_or_default();
        if active != image {
            let offset = active
                .iter()
                .zip(image)
                .position(|(a, b)| a != b)
                .unwrap_or(active.len().min(image.len()));
            return Err(UplinkError::Mismatch { key, offset });
        }
        Ok(key)
    }

    /// A decision taken by the flight core.
    pub fn decide(
        &mut self,
        point: tables::DecisionPoint,
        navigated: &[f32],
    ) -> Result<Decision, UplinkError> {
        let mut values = heapless::Vec::new();
        for &v in navigated {
            values
                .push(v)
                .map_err(|_| UplinkError::Frame(fsw_core::link::FrameError::TooLong))?;
        }
        match self.request(&Command::Decide {
            point,
            navigated: values,
        })? {
            Reply::Decision(d) => Ok(d),
            other => Err(UplinkError::Unexpected {
                command: name_of(&Command::Decide {
                    point,
                    navigated: heapless::Vec::new(),
                }),
                reply: other.describe(),
            }),
        }
    }
}

/// Serve `store` as a flight core over a byte stream until it closes: each
/// received frame goes to `fsw_core::link::handle_frame` and its reply is
/// written back (the native stand-in of the firmware's UART loop, for tests
/// and the SIL).
pub fn serve_stream<S: Read + Write>(stream: &mut S, store: &mut HostStore) -> std::io::Result<()> {
    let mut pending: Vec<u8> = Vec::new();
    let mut buf = [0u8; 512];
    let mut workspace = Box::new(DecisionWorkspace::new());
    loop {
        let n = match stream.read(&mut buf) {
            Ok(0) => return Ok(()),
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(()),
            Err(e) => return Err(e),
        };
        pending.extend_from_slice(&buf[..n]);
        while let Some(end) = pending.iter().position(|&b| b == 0) {
            let mut frame: Vec<u8> = pending.drain(..=end).collect();
            if frame.len() <= 1 {
                continue;
            }
            let mut reply = vec![0u8; MAX_FRAME_LEN];
            if let Ok(len) =
                fsw_core::link::handle_frame(store, &mut workspace, &mut frame, &mut reply)
            {
                stream.write_all(&reply[..len])?;
                stream.flush()?;
            }
        }
        if pending.len() > 4 * MAX_FRAME_LEN {
            pending.clear();
        }
    }
}
