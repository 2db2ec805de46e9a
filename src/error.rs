//! The library's error type: every bad input is named, with the field and, where known, the item.

use std::path::{Path, PathBuf};

/// Errors from wakesteer's library code. Binaries wrap them with `anyhow` context.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An input value is out of its domain (NaN, out of range, wrong length, ...).
    #[error("invalid {field}: {reason}")]
    Invalid { field: String, reason: String },

    /// A file could not be read or written. The I/O error is part of the message and
    /// deliberately not a `source`: a chain printer (anyhow's `{:#}`) would print it twice.
    #[error("{}: {error}", path.display())]
    Io {
        path: PathBuf,
        error: std::io::Error,
    },

    /// A file was read but its contents do not parse.
    #[error("{}: {reason}", path.display())]
    Parse { path: PathBuf, reason: String },

    /// DDS or ROS 2 refused or failed: what was being done, and the middleware's reason.
    #[error("{what}: {reason}")]
    Ros { what: String, reason: String },
}

impl Error {
    /// Shorthand for [`Error::Invalid`].
    pub fn invalid(field: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::Invalid {
            field: field.into(),
            reason: reason.into(),
        }
    }

    /// Maps an I/O failure on `path` to [`Error::Io`], for `map_err`.
    pub fn io(path: impl Into<PathBuf>) -> impl FnOnce(std::io::Error) -> Self {
        let path = path.into();
        move |error| Error::Io { path, error }
    }

    /// Maps a middleware failure while doing `what` to [`Error::Ros`], for `map_err`. The
    /// middleware's errors have no `Display`, hence their debug text.
    pub fn ros<E: std::fmt::Debug>(what: impl std::fmt::Display) -> impl FnOnce(E) -> Self {
        move |e| Error::Ros {
            what: what.to_string(),
            reason: format!("{e:?}"),
        }
    }

    /// Prefixes the field name with its context, e.g. `yaw[3]` becomes `case "x": yaw[3]`.
    pub fn within(self, context: impl std::fmt::Display) -> Self {
        match self {
            Error::Invalid { field, reason } => Error::Invalid {
                field: format!("{context}: {field}"),
                reason,
            },
            other => other,
        }
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Checks that every value is finite, naming the first offender as `name[i]`.
pub fn ensure_finite(name: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::invalid(
            format!("{name}[{i}]"),
            format!("{} is not a finite number", values[i]),
        )),
        None => Ok(()),
    }
}

/// Reads a whole file, mapping the failure to [`Error::Io`] with its path.
pub fn read_file(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(Error::io(path))
}

/// Reads a whole file as bytes. A regular file is read in blocks in parallel, so that the
/// copy and the page faults of a large one are spread over the cores.
pub fn read_bytes(path: &std::path::Path) -> Result<Vec<u8>> {
    use rayon::prelude::*;
    use std::io::{Read, Seek};
    use std::os::unix::fs::FileExt;
    const BLOCK: usize = 1 << 20;
    let mut file = std::fs::File::open(path).map_err(Error::io(path))?;
    let meta = file.metadata().map_err(Error::io(path))?;
    let len = if meta.is_file() {
        meta.len() as usize
    } else {
        0
    };
    let mut bytes = vec![0; len];
    bytes
        .par_chunks_mut(BLOCK)
        .enumerate()
        .try_for_each(|(k, block)| file.read_exact_at(block, (k * BLOCK) as u64))
        .map_err(Error::io(path))?;
    // Whatever is past the length first seen: the stream of a non-regular file, or a
    // regular one that grew.
    file.seek(std::io::SeekFrom::Start(bytes.len() as u64))
        .and_then(|_| file.read_to_end(&mut bytes))
        .map_err(Error::io(path))?;
    Ok(bytes)
}

/// Reads a YAML file into `T`; a syntax or schema error names the file and quotes its line.
pub fn read_yaml<T: serde::de::DeserializeOwned>(path: &std::path::Path) -> Result<T> {
    let text = read_file(path)?;
    serde_norway::from_str(&text).map_err(|e| Error::Parse {
        path: path.to_owned(),
        reason: quote_line(&e.to_string(), &text, e.location().map(|l| l.line())),
    })
}

/// Reads a JSON file into `T`; a syntax or schema error names the file and quotes its line.
pub fn read_json<T: serde::de::DeserializeOwned>(path: &std::path::Path) -> Result<T> {
    let text = read_file(path)?;
    serde_json::from_str(&text).map_err(|e| Error::Parse {
        path: path.to_owned(),
        reason: quote_line(&e.to_string(), &text, Some(e.line())),
    })
}

/// Refuses a list of input files that names one file twice (the same path, or two paths to
/// one file): its data would count twice.
pub fn check_distinct_files<'a>(
    field: &str,
    paths: impl IntoIterator<Item = &'a Path>,
) -> Result<()> {
    let same_file = |a: &Path, b: &Path| {
        a == b || std::fs::canonicalize(a).ok() == std::fs::canonicalize(b).ok()
    };
    let mut seen: Vec<&Path> = Vec::new();
    for p in paths {
        if seen.iter().any(|earlier| same_file(earlier, p)) {
            return Err(Error::invalid(
                field,
                format!("{} is given more than once", p.display()),
            ));
        }
        seen.push(p);
    }
    Ok(())
}

/// A parser's message with the line it points at (1-based) quoted after it.
pub fn quote_line(message: &str, text: &str, line: Option<usize>) -> String {
    match line.and_then(|l| Some((l, text.lines().nth(l.checked_sub(1)?)?))) {
        Some((l, quoted)) => format!("{message}\n  line {l}: {}", quoted.trim_end()),
        None => message.to_string(),
    }
}

/// Writes a whole file atomically: to a temporary name beside it, renamed when complete, so
/// that a failure leaves no half-written file. Maps the failure to [`Error::Io`].
pub fn write_file(path: &Path, contents: impl AsRef<[u8]>) -> Result<()> {
    write_file_with(path, |out| {
        out.write_all(contents.as_ref())
            .map_err(|e| Error::io(path)(e))
    })
}

/// [`write_file`] for output made as it is written: `write` streams into a buffered
/// temporary file, renamed into place once `write` succeeds (removed if it fails).
pub fn write_file_with(
    path: &Path,
    write: impl FnOnce(&mut dyn std::io::Write) -> Result<()>,
) -> Result<()> {
    check_output(path)?;
    let partial = partial_path(path);
    let written = std::fs::File::create(&partial)
        .map_err(Error::io(path))
        .and_then(|file| {
            let mut out = std::io::BufWriter::new(file);
            write(&mut out)?;
            out.into_inner()
                .map(drop)
                .map_err(|e| Error::io(path)(e.into_error()))
        })
        .and_then(|()| std::fs::rename(&partial, path).map_err(Error::io(path)));
    if written.is_err() {
        let _ = std::fs::remove_file(&partial);
    }
    written
}

/// The hidden name beside `path` that an output is built under before it is renamed into
/// place (unique to this process).
pub(crate) fn partial_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or("out".into(), |n| n.to_string_lossy());
    path.with_file_name(format!(".{name}.partial-{}", std::process::id()))
}

/// Refuses, before any work, an output file that cannot be written: its folder must exist
/// and it must not be a folder. Commands check every output first, so that a bad path is
/// refused before anything is written.
pub fn check_output(path: &Path) -> Result<()> {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let problem = if !folder.is_dir() {
        Some(format!("no folder {} to write it in", folder.display()))
    } else if path.is_dir() {
        Some("is a folder, not a file".to_string())
    } else {
        None
    };
    match problem {
        Some(reason) => Err(Error::Parse {
            path: path.to_owned(),
            reason: format!("cannot write here: {reason}"),
        }),
        None => Ok(()),
    }
}

/// Refuses, before any work, an output folder that cannot be made: the nearest existing
/// path above it (or itself) must be a folder.
pub fn check_output_dir(path: &Path) -> Result<()> {
    let existing = path
        .ancestors()
        .find(|a| a.as_os_str().is_empty() || a.exists());
    match existing {
        Some(a) if !a.as_os_str().is_empty() && !a.is_dir() => Err(Error::Parse {
            path: path.to_owned(),
            reason: format!("cannot make this folder: {} is a file", a.display()),
        }),
        _ => Ok(()),
    }
}
