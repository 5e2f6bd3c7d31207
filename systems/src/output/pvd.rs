//! ParaView `.pvd` collection: a list of (time, part, file) entries, rewritten atomically on every addition.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::atomic::write_atomic;
use super::OutputError;

/// One dataset of a `.pvd` collection.
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Simulation time (s).
    pub time: f64,
    /// Part number, for several datasets at one time (e.g. particles = 0, walls = 1).
    pub part: u32,
    /// File name relative to the `.pvd` file's folder.
    pub file: String,
}

/// A `.pvd` time series that is rewritten atomically each time an entry is added,
/// so a viewer can open it while the simulation is running.
#[derive(Debug, Clone)]
pub struct PvdSeries {
    /// Path of the `.pvd` file.
    path: PathBuf,
    /// Entries in the order they were added.
    entries: Vec<PvdEntry>,
}

impl PvdSeries {
    /// A new, empty series to be written at `path` (nothing is written until the first `add`).
    pub fn new(path: impl Into<PathBuf>) -> Self {
        PvdSeries {
            path: path.into(),
            entries: Vec::new(),
        }
    }

    /// The series at `path` as a run killed part-way left it, continued: the entries
    /// already written with a time up to `before` (s), the restart's, are kept and the file rewritten
    /// with them; later ones (written after the restart a run continues from) are
    /// dropped, to be written again. A missing file is an empty series.
    pub fn continue_up_to(path: impl Into<PathBuf>, before: f64) -> Result<Self, OutputError> {
        let path = path.into();
        let text = match std::fs::read_to_string(&path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(PvdSeries::new(path)),
            Err(e) => return Err(OutputError::io(&path, e)),
        };
        let mut entries = Vec::new();
        for (i, line) in text.lines().enumerate() {
            if !line.trim_start().starts_with("<DataSet") {
                continue;
            }
            let bad = |what: &str| {
                OutputError::invalid(
                    format!("'{}' line {}", path.display(), i + 1),
                    format!("{what}: the series cannot be continued; run again from the start"),
                )
            };
            let time: f64 = attribute(line, "timestep")
                .and_then(|t| t.parse().ok())
                .ok_or_else(|| bad("no readable timestep"))?;
            let part: u32 = attribute(line, "part")
                .and_then(|t| t.parse().ok())
                .ok_or_else(|| bad("no readable part"))?;
            let file = attribute(line, "file").ok_or_else(|| bad("no file"))?;
            if time <= before {
                entries.push(PvdEntry {
                    time,
                    part,
                    file: xml_unescape(file),
                });
            }
        }
        write_atomic(&path, pvd_text(&entries).as_bytes())?;
        Ok(PvdSeries { path, entries })
    }

    /// The `.pvd` file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The entries so far.
    pub fn entries(&self) -> &[PvdEntry] {
        &self.entries
    }

    /// Adds `file` (relative to the `.pvd` folder) at `time` as part 0 and rewrites the `.pvd`.
    pub fn add(&mut self, time: f64, file: &str) -> Result<(), OutputError> {
        self.add_part(time, 0, file)
    }

    /// Adds `file` at `time` as `part` and rewrites the `.pvd` atomically.
    ///
    /// Errors if `time` is not finite, earlier than the last entry's time, or if
    /// `file` is empty or absolute; on error the series is unchanged.
    pub fn add_part(&mut self, time: f64, part: u32, file: &str) -> Result<(), OutputError> {
        let what = format!("'{}'", self.path.display());
        if !time.is_finite() {
            return Err(OutputError::invalid(
                what,
                format!("time {time} is not finite"),
            ));
        }
        if let Some(last) = self.entries.last() {
            if time < last.time {
                return Err(OutputError::invalid(
                    what,
                    format!("time {time} s is earlier than the previous entry's {} s: add entries in time order", last.time),
                ));
            }
        }
        if file.is_empty() || Path::new(file).is_absolute() {
            return Err(OutputError::invalid(
                what,
                format!("file name '{file}' must be non-empty and relative to the .pvd folder"),
            ));
        }
        self.entries.push(PvdEntry {
            time,
            part,
            file: file.to_owned(),
        });
        let result = write_atomic(&self.path, pvd_text(&self.entries).as_bytes());
        if result.is_err() {
            self.entries.pop();
        }
        result
    }
}

/// The XML text of a `.pvd` collection with these entries.
pub fn pvd_text(entries: &[PvdEntry]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for e in entries {
        let _ = writeln!(
            s,
            "    <DataSet timestep=\"{:?}\" group=\"\" part=\"{}\" file=\"{}\"/>",
            e.time,
            e.part,
            xml_escape(&e.file)
        );
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}

/// The value of attribute `name` in one XML element's line (`name="value"`).
fn attribute<'a>(line: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = line.find(&key)? + key.len();
    let len = line[start..].find('"')?;
    Some(&line[start..start + len])
}

/// Undoes [`xml_escape`].
fn xml_unescape(s: &str) -> String {
    s.replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&apos;", "'")
        .replace("&amp;", "&")
}

/// Escapes the five XML special characters for use inside an attribute value.
pub(crate) fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            c => out.push(c),
        }
    }
    out
}
