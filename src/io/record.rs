//! MCAP recordings the ROS 2 world can read (rosbag2's MCAP conventions, docs/ros.md):
//! profile `ros2`, one `ros2msg` schema per type with its dependencies, one `cdr` channel per
//! topic with its QoS, small zstd chunks flushed at every decision so that a killed process
//! loses at most the last decision period, and the controller's configuration and seed in a
//! metadata record so that a replay needs nothing but the file. Files rotate by size or time.
//! A recording that cannot be written (a full disk) does not stop the session: the file ends
//! where the disk filled, messages are counted as lost, and every 10 s of log time a new file
//! is tried, which opens with a `recording_gap` metadata record.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use byteorder::LittleEndian;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::io::msgs;

/// Version of what wakesteer puts in its recordings (metadata keys, topics, message types).
pub const RECORDING_FORMAT_VERSION: u32 = 2;
/// The metadata record holding the session: configuration, seed, versions.
pub const SESSION_METADATA: &str = "wakesteer";
/// The metadata record a file resumed after a failure opens with: `from` and `to` (log time
/// [ns]), `reason`, and `lost` (messages not recorded).
pub const RECORDING_GAP: &str = "recording_gap";
/// Log time between attempts to record again after a failure [ns].
const RETRY_NS: u64 = 10_000_000_000;

/// The 4-byte CDR encapsulation header: plain CDR, little endian (XCDR1).
const CDR_LE: [u8; 4] = [0, 1, 0, 0];

/// A topic's QoS, as recorded in `offered_qos_profiles`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Qos {
    pub depth: u32,
    pub transient_local: bool,
}

impl Qos {
    /// rosbag2's YAML list of offered QoS profiles (Humble's numeric enums: keep last = 1,
    /// reliable = 1, transient local = 1 / volatile = 2, automatic liveliness = 1).
    fn offered_profiles_yaml(&self) -> String {
        let infinite = "\n    sec: 2147483647\n    nsec: 4294967295";
        format!(
            "- history: 1\n  depth: {}\n  reliability: 1\n  durability: {}\n  deadline:{infinite}\n  lifespan:{infinite}\n  liveliness: 1\n  liveliness_lease_duration:{infinite}\n  avoid_ros_namespace_conventions: false\n",
            self.depth,
            if self.transient_local { 1 } else { 2 }
        )
    }
}

/// One recorded topic: its name, ROS type and QoS.
#[derive(Debug, Clone, PartialEq)]
pub struct Topic {
    pub name: String,
    pub type_name: &'static str,
    pub qos: Qos,
    /// What only a simulation knows (the plant's truth): its channel says so in its
    /// metadata, `wakesteer.simulation_only: "true"`, and nothing that learns from
    /// operation reads it.
    pub simulation_only: bool,
}

/// The channel metadata key that marks a simulation-only topic.
pub const SIMULATION_ONLY: &str = "wakesteer.simulation_only";

/// When to start a new file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rotation {
    pub max_bytes: u64,
    /// Of log time [ns].
    pub max_duration_ns: u64,
}

/// Serialises a message as ROS 2 does on the wire: the encapsulation header `00 01 00 00`
/// (plain CDR, little endian), then the CDR body.
pub fn to_cdr<T: Serialize>(msg: &T) -> Result<Vec<u8>> {
    let mut out = CDR_LE.to_vec();
    cdr_encoding::to_writer::<_, LittleEndian, _>(&mut out, msg)
        .map_err(|e| Error::invalid("message", format!("CDR encoding failed: {e}")))?;
    Ok(out)
}

/// Decodes a CDR message with its encapsulation header. This is the decoder rustdds uses: every
/// length is checked against the bytes left, so a corrupt length fails without allocating.
pub fn from_cdr<T: serde::de::DeserializeOwned>(bytes: &[u8]) -> Result<T> {
    if bytes.len() < 4 || bytes[..2] != CDR_LE[..2] {
        return Err(Error::invalid("message", "not little-endian plain CDR"));
    }
    cdr_encoding::from_bytes::<T, LittleEndian>(&bytes[4..])
        .map(|(msg, _)| msg)
        .map_err(|e| Error::invalid("message", format!("CDR decoding failed: {e}")))
}

struct Open {
    writer: mcap::Writer<BufWriter<Guarded>>,
    path: PathBuf,
    channels: BTreeMap<String, u16>,
    first_log: Option<u64>,
    last_log: u64,
    bytes: u64,
    counts: BTreeMap<String, u64>,
}

/// A file that refuses every write after its first failure: the MCAP writer, dropped after a
/// failure, tries to finish its file, and must not append to a chunk it half wrote.
struct Guarded {
    file: File,
    failed: bool,
}

impl Guarded {
    fn check(&self) -> std::io::Result<()> {
        match self.failed {
            true => Err(std::io::Error::other(
                "an earlier write to this file failed",
            )),
            false => Ok(()),
        }
    }

    fn guard<T>(&mut self, r: std::io::Result<T>) -> std::io::Result<T> {
        self.failed |= r.is_err();
        r
    }
}

impl Write for Guarded {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.check()?;
        let r = self.file.write(buf);
        self.guard(r)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.check()?;
        let r = self.file.flush();
        self.guard(r)
    }
}

impl Seek for Guarded {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.check()?;
        let r = self.file.seek(pos);
        self.guard(r)
    }
}

/// An MCAP error with its causes ("I/O error from writing" says nothing of a full disk).
fn mcap_reason(e: &mcap::McapError) -> String {
    let mut reason = format!("MCAP: {e}");
    let mut cause = std::error::Error::source(e);
    while let Some(c) = cause {
        reason += &format!(": {c}");
        cause = c.source();
    }
    reason
}

/// Why the recording stopped, since when [log ns], the messages lost since, and when a new
/// file was last tried.
struct Failure {
    reason: String,
    since: u64,
    lost: u64,
    tried: u64,
}

/// The metadata key of a session naming the session recorded before it in the same
/// directory (a restarted node's recording links to the one it follows).
pub const PREVIOUS_SESSION: &str = "previous_session";

/// A name for a new session of `stem` in `dir`, started at `unix_seconds`: `STEM_SECONDS`, or
/// `STEM_SECONDS-K` when a session of that second is there already (a node restarted at
/// once overwrites nothing); and the newest session of `stem` already in `dir`, if any.
pub fn next_session(dir: &Path, stem: &str, unix_seconds: u64) -> (String, Option<String>) {
    // (seconds, K) of each session's first file, `STEM_SECONDS[-K]_000.mcap`.
    let parse = |name: &str| -> Option<(u64, u64)> {
        let rest = name.strip_prefix(stem)?.strip_prefix('_')?;
        let rest = rest.strip_suffix("_000.mcap")?;
        let (secs, k) = rest.split_once('-').unwrap_or((rest, "0"));
        Some((secs.parse().ok()?, k.parse().ok()?))
    };
    let sessions: Vec<(u64, u64)> = std::fs::read_dir(dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| parse(e.file_name().to_str()?))
        .collect();
    let name = |(secs, k): (u64, u64)| match k {
        0 => format!("{stem}_{secs}"),
        k => format!("{stem}_{secs}-{k}"),
    };
    let k = (0..)
        .find(|k| !sessions.contains(&(unix_seconds, *k)))
        .expect("a free name");
    (
        name((unix_seconds, k)),
        sessions.into_iter().max().map(name),
    )
}

/// Writes a session's recording, rotating files.
pub struct Recorder {
    dir: PathBuf,
    prefix: String,
    topics: Vec<Topic>,
    session: BTreeMap<String, String>,
    rotation: Rotation,
    file_index: u32,
    open: Option<Open>,
    sequence: u32,
    written: Vec<PathBuf>,
    failure: Option<Failure>,
}

impl Recorder {
    /// Starts `dir/PREFIX_000.mcap`. `session` goes into every file's metadata.
    pub fn create(
        dir: &Path,
        prefix: &str,
        topics: Vec<Topic>,
        session: BTreeMap<String, String>,
        rotation: Rotation,
    ) -> Result<Self> {
        std::fs::create_dir_all(dir).map_err(Error::io(dir))?;
        let mut r = Recorder {
            dir: dir.to_owned(),
            prefix: prefix.to_owned(),
            topics,
            session,
            rotation,
            file_index: 0,
            open: None,
            sequence: 0,
            written: Vec::new(),
            failure: None,
        };
        r.open_next()?;
        Ok(r)
    }

    /// Why the recording is not being written, and what it has lost since (none while it is).
    pub fn failure(&self) -> Option<String> {
        self.failure.as_ref().map(|f| {
            format!(
                "recording failed: {}; {} messages not recorded since, retrying every {} s",
                f.reason,
                f.lost,
                RETRY_NS / 1_000_000_000
            )
        })
    }

    /// After a failure, tries a new file if the last try was 10 s of log time ago or more
    /// (or the log time went back); it opens with a [`RECORDING_GAP`] record.
    pub fn resume(&mut self, log_ns: u64) {
        let Some(f) = &mut self.failure else { return };
        if log_ns.abs_diff(f.tried) < RETRY_NS {
            return;
        }
        f.tried = log_ns;
        let gap = BTreeMap::from([
            ("from".to_string(), f.since.to_string()),
            ("to".to_string(), log_ns.to_string()),
            ("reason".to_string(), f.reason.clone()),
            ("lost".to_string(), f.lost.to_string()),
        ]);
        let opened = self.open_next().and_then(|()| {
            let open = self.open.as_mut().expect("just opened");
            let r = open.writer.write_metadata(&mcap::records::Metadata {
                name: RECORDING_GAP.into(),
                metadata: gap,
            });
            let r = r.and_then(|()| open.writer.flush());
            r.map_err(|e| self.mcap_err(e))
        });
        match opened {
            Ok(()) => {
                let lost = self.failure.take().map_or(0, |f| f.lost);
                let path = self.written.last().expect("a file");
                tracing::warn!(
                    "recording resumed in {} ({lost} messages lost)",
                    path.display()
                );
            }
            Err(e) => {
                tracing::debug!("recording still failing: {e}");
                self.abandon();
            }
        }
    }

    /// Stops writing after `e` at `log_ns`: the file ends where it failed.
    fn fail(&mut self, log_ns: u64, e: Error) {
        tracing::warn!(
            "recording failed: {e}; control goes on, retrying every {} s",
            RETRY_NS / 1_000_000_000
        );
        self.abandon();
        self.failure = Some(Failure {
            reason: e.to_string(),
            since: log_ns,
            lost: 0,
            tried: log_ns,
        });
    }

    /// Drops the open file; one that holds nothing but its header is removed.
    fn abandon(&mut self) {
        if let Some(open) = self.open.take() {
            let empty = open.counts.is_empty();
            let path = open.path.clone();
            drop(open);
            if empty {
                let _ = std::fs::remove_file(&path);
                self.written.retain(|p| *p != path);
                self.file_index -= 1;
            }
        }
    }

    fn mcap_err(&self, e: mcap::McapError) -> Error {
        let path = self
            .open
            .as_ref()
            .map_or_else(|| self.dir.clone(), |o| o.path.clone());
        Error::Parse {
            path,
            reason: mcap_reason(&e),
        }
    }

    /// Opens the next file; one that fails on the way is removed.
    fn open_next(&mut self) -> Result<()> {
        let path = self
            .dir
            .join(format!("{}_{:03}.mcap", self.prefix, self.file_index));
        match self.open_file(&path) {
            Ok(open) => {
                self.file_index += 1;
                self.written.push(path);
                self.open = Some(open);
                Ok(())
            }
            Err(e) => {
                let _ = std::fs::remove_file(&path);
                Err(e)
            }
        }
    }

    /// A new file at `path`: header, schemas, channels and the session, flushed.
    fn open_file(&self, path: &Path) -> Result<Open> {
        let file = File::create(path).map_err(Error::io(path))?;
        let file = Guarded {
            file,
            failed: false,
        };
        let err = |e: mcap::McapError| Error::Parse {
            path: path.to_owned(),
            reason: mcap_reason(&e),
        };
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("wakesteer ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            // In the calling thread: mcap's default starts a zstd worker per physical core,
            // each with buffers of megabytes (tens of them on 2 cores), for chunks of
            // 256 KiB that a worker cannot split, and the workers take cores from the optimiser.
            .compression_threads(0)
            .chunk_size(Some(256 * 1024))
            .create(BufWriter::new(file))
            .map_err(err)?;
        let mut channels = BTreeMap::new();
        for t in &self.topics {
            let schema = writer
                .add_schema(
                    t.type_name,
                    "ros2msg",
                    msgs::ros2msg_schema(t.type_name).as_bytes(),
                )
                .map_err(err)?;
            let mut meta = BTreeMap::from([(
                "offered_qos_profiles".to_string(),
                t.qos.offered_profiles_yaml(),
            )]);
            if t.simulation_only {
                meta.insert(SIMULATION_ONLY.into(), "true".into());
            }
            let id = writer
                .add_channel(schema, &t.name, "cdr", &meta)
                .map_err(err)?;
            channels.insert(t.name.clone(), id);
        }
        writer
            .write_metadata(&mcap::records::Metadata {
                name: SESSION_METADATA.into(),
                metadata: self.session.clone(),
            })
            .map_err(err)?;
        writer.flush().map_err(err)?;
        Ok(Open {
            writer,
            path: path.to_owned(),
            channels,
            first_log: None,
            last_log: 0,
            bytes: 0,
            counts: BTreeMap::new(),
        })
    }

    /// Records `msg` on `topic`, received (or decided) at `log_ns`, stamped `publish_ns`.
    /// Only a topic that is not recorded is an error: a failure to write is the recorder's
    /// to report ([`Recorder::failure`]) and to recover from.
    pub fn write<T: Serialize>(
        &mut self,
        topic: &str,
        log_ns: u64,
        publish_ns: u64,
        msg: &T,
    ) -> Result<()> {
        if !self.topics.iter().any(|t| t.name == topic) {
            return Err(Error::invalid(
                "topic",
                format!("{topic:?} is not a recorded topic"),
            ));
        }
        let data = to_cdr(msg)?;
        self.resume(log_ns);
        if self.failure.is_none() {
            if let Err(e) = self.write_cdr(topic, log_ns, publish_ns, &data) {
                self.fail(log_ns, e);
            }
        }
        if let Some(f) = &mut self.failure {
            f.lost += 1;
        }
        Ok(())
    }

    fn write_cdr(&mut self, topic: &str, log_ns: u64, publish_ns: u64, data: &[u8]) -> Result<()> {
        let due = self.open.as_ref().is_some_and(|o| {
            o.bytes >= self.rotation.max_bytes
                || o.first_log
                    .is_some_and(|f| log_ns.saturating_sub(f) >= self.rotation.max_duration_ns)
        });
        if due {
            self.finish_file()?;
            self.open_next()?;
        }
        self.sequence = self.sequence.wrapping_add(1);
        let open = self.open.as_mut().expect("a file is open");
        let header = mcap::records::MessageHeader {
            channel_id: open.channels[topic],
            sequence: self.sequence,
            log_time: log_ns,
            publish_time: publish_ns,
        };
        let r = open.writer.write_to_known_channel(&header, data);
        r.map_err(|e| self.mcap_err(e))?;
        let open = self.open.as_mut().expect("a file is open");
        // Log time may go back (a restarted simulation): the file spans both timelines.
        open.first_log = Some(open.first_log.map_or(log_ns, |f| f.min(log_ns)));
        open.last_log = open.last_log.max(log_ns);
        open.bytes += data.len() as u64;
        *open.counts.entry(topic.to_owned()).or_default() += 1;
        Ok(())
    }

    /// Closes the current chunk and hands it to the OS: a crash after this loses nothing
    /// written before it. Called after every decision.
    pub fn flush(&mut self) {
        let r = self.open.as_mut().map(|o| (o.writer.flush(), o.last_log));
        if let Some((Err(e), last_log)) = r {
            let e = self.mcap_err(e);
            self.fail(last_log, e);
        }
    }

    fn finish_file(&mut self) -> Result<()> {
        let Some(mut open) = self.open.take() else {
            return Ok(());
        };
        let bag = self.bag_metadata(&open);
        let err = |e: mcap::McapError| Error::Parse {
            path: open.path.clone(),
            reason: mcap_reason(&e),
        };
        open.writer
            .write_metadata(&mcap::records::Metadata {
                name: "rosbag2".into(),
                metadata: BTreeMap::from([("serialized_metadata".to_string(), bag)]),
            })
            .map_err(err)?;
        open.writer.finish().map_err(err)?;
        Ok(())
    }

    /// rosbag2's bag information for one file, so that `ros2 bag info` reads it.
    fn bag_metadata(&self, open: &Open) -> String {
        let start = open.first_log.unwrap_or(0);
        let duration = open.last_log.saturating_sub(start);
        let total: u64 = open.counts.values().sum();
        let name = open
            .path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let mut topics = String::new();
        for t in &self.topics {
            let qos = t.qos.offered_profiles_yaml().replace('\n', "\\n");
            topics += &format!(
                "    - topic_metadata:\n        name: {}\n        type: {}\n        serialization_format: cdr\n        offered_qos_profiles: \"{qos}\"\n      message_count: {}\n",
                t.name,
                t.type_name,
                open.counts.get(&t.name).copied().unwrap_or(0)
            );
        }
        format!(
            "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: mcap\n  duration:\n    nanoseconds: {duration}\n  starting_time:\n    nanoseconds_since_epoch: {start}\n  message_count: {total}\n  topics_with_message_count:\n{topics}  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - {name}\n  files:\n    - path: {name}\n      starting_time:\n        nanoseconds_since_epoch: {start}\n      duration:\n        nanoseconds: {duration}\n      message_count: {total}\n"
        )
    }

    /// Finishes the last file (summary, indexes, rosbag2 metadata); returns every file written.
    /// A file that cannot be finished keeps what was flushed to it.
    pub fn finish(mut self) -> Vec<PathBuf> {
        if let Err(e) = self.finish_file() {
            tracing::warn!("recording not finished: {e}");
        }
        std::mem::take(&mut self.written)
    }
}
