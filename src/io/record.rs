//! MCAP recordings the ROS 2 world can read (rosbag2's MCAP conventions, docs/ros.md):
//! profile `ros2`, one `ros2msg` schema per type with its dependencies, one `cdr` channel per
//! topic with its QoS, small zstd chunks flushed at every decision so that a killed process
//! loses at most the last decision period, and the controller's configuration and seed in a
//! metadata record so that a replay needs nothing but the file. Files rotate by size or time.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use byteorder::LittleEndian;
use serde::Serialize;

use crate::error::{Error, Result};
use crate::io::msgs;

/// Version of what wakesteer puts in its recordings (metadata keys, topics).
pub const RECORDING_FORMAT_VERSION: u32 = 1;
/// The metadata record holding the session: configuration, seed, versions.
pub const SESSION_METADATA: &str = "wakesteer";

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
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    channels: BTreeMap<String, u16>,
    first_log: Option<u64>,
    last_log: u64,
    bytes: u64,
    counts: BTreeMap<String, u64>,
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
        };
        r.open_next()?;
        Ok(r)
    }

    fn mcap_err(&self, e: mcap::McapError) -> Error {
        let path = self
            .open
            .as_ref()
            .map_or_else(|| self.dir.clone(), |o| o.path.clone());
        Error::Parse {
            path,
            reason: format!("MCAP: {e}"),
        }
    }

    fn open_next(&mut self) -> Result<()> {
        let path = self
            .dir
            .join(format!("{}_{:03}.mcap", self.prefix, self.file_index));
        self.file_index += 1;
        let file = File::create(&path).map_err(Error::io(&path))?;
        let mut writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("wakesteer ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(256 * 1024))
            .create(BufWriter::new(file))
            .map_err(|e| Error::Parse {
                path: path.clone(),
                reason: format!("MCAP: {e}"),
            })?;
        let mut channels = BTreeMap::new();
        let err = |e: mcap::McapError| Error::Parse {
            path: path.clone(),
            reason: format!("MCAP: {e}"),
        };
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
        self.open = Some(Open {
            writer,
            path: path.clone(),
            channels,
            first_log: None,
            last_log: 0,
            bytes: 0,
            counts: BTreeMap::new(),
        });
        self.written.push(path);
        Ok(())
    }

    /// Records `msg` on `topic`, received (or decided) at `log_ns`, stamped `publish_ns`.
    pub fn write<T: Serialize>(
        &mut self,
        topic: &str,
        log_ns: u64,
        publish_ns: u64,
        msg: &T,
    ) -> Result<()> {
        let data = to_cdr(msg)?;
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
        let sequence = self.sequence;
        let open = self.open.as_mut().expect("a file is open");
        let Some(&channel_id) = open.channels.get(topic) else {
            return Err(Error::invalid(
                "topic",
                format!("{topic:?} is not a recorded topic"),
            ));
        };
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence,
            log_time: log_ns,
            publish_time: publish_ns,
        };
        let r = open.writer.write_to_known_channel(&header, &data);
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
    pub fn flush(&mut self) -> Result<()> {
        let r = self.open.as_mut().map(|o| o.writer.flush());
        match r {
            Some(Err(e)) => Err(self.mcap_err(e)),
            _ => Ok(()),
        }
    }

    fn finish_file(&mut self) -> Result<()> {
        let Some(mut open) = self.open.take() else {
            return Ok(());
        };
        let bag = self.bag_metadata(&open);
        let err = |e: mcap::McapError| Error::Parse {
            path: open.path.clone(),
            reason: format!("MCAP: {e}"),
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
    pub fn finish(mut self) -> Result<Vec<PathBuf>> {
        self.finish_file()?;
        Ok(std::mem::take(&mut self.written))
    }
}
