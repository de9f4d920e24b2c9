//! Typed output for programs: what a node says for people on its console, it
//! also writes, one JSON object a line, to its `report_file` (the ripgrep
//! `--json` model), so scripts and tests read records, not sentences.
//!
//! Each line is an object with a `"type"` (`"episode"`, `"generation"`,
//! `"finished"`, `"program"`, `"served"`, ...) and that record's fields; a
//! line is written whole and flushed, so a reader following the file as it
//! grows never sees half a record. The file goes through [`crate::roots`]
//! like every file a node writes (inside `file_roots`, an existing file
//! refused unless the node replaces files).

use serde::Serialize;
use std::io::Write as _;
use std::sync::Mutex;

/// The name of the parameter every node takes for its report file.
pub const REPORT_FILE: &str = "report_file";

/// The parameter, as every node's table declares it.
pub const REPORT_FILE_PARAM: crate::params::ParamSpec = crate::params::param(
    REPORT_FILE,
    crate::params::Kind::Text(""),
    crate::params::Acts::AtStartup,
    "file the node writes its records to for programs, one JSON object a line (docs/NODES.md \"Typed output\"); empty: none",
);

/// A node's report file, if it writes one.
#[derive(Default)]
pub struct Report {
    file: Option<Mutex<std::fs::File>>,
}

impl Report {
    /// Opens `path` for the node's records (empty: none are written).
    pub fn open(path: &str, overwrite: bool) -> anyhow::Result<Report> {
        if path.is_empty() {
            return Ok(Report::default());
        }
        let file = crate::roots::output_stream(path, overwrite)
            .map_err(|e| anyhow::anyhow!("{REPORT_FILE}: {e}"))?;
        Ok(Report::to(file))
    }

    /// Records to `file`, opened by the caller.
    pub fn to(file: std::fs::File) -> Report {
        Report { file: Some(Mutex::new(file)) }
    }

    /// Writes `record` as one line `{"type": kind, ...its fields}`. A record
    /// that cannot be written is said once on the log, and the node runs on.
    pub fn write(&self, kind: &str, record: &impl Serialize) {
        let Some(file) = &self.file else { return };
        let line = match serde_json::to_value(record) {
            Ok(serde_json::Value::Object(fields)) => {
                let mut line = serde_json::Map::new();
                line.insert("type".into(), kind.into());
                line.extend(fields);
                serde_json::Value::Object(line)
            }
            Ok(other) => serde_json::json!({ "type": kind, "value": other }),
            Err(e) => return log::warn!("{REPORT_FILE}: a {kind} record does not serialise: {e}"),
        };
        let mut text = line.to_string();
        text.push('\n');
        let mut file = file.lock().unwrap_or_else(|p| p.into_inner());
        if let Err(e) = file.write_all(text.as_bytes()).and_then(|()| file.flush()) {
            log::warn!("{REPORT_FILE}: writing a {kind} record: {e}");
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Serialize)]
    struct Episode {
        trial: u32,
        cost: f64,
    }

    #[test]
    fn each_record_is_one_line_with_its_type() {
        let dir = std::env::temp_dir().join(format!("telecube-report-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("report.jsonl");
        let _ = std::fs::remove_file(&path);
        let report = Report::to(std::fs::File::create(&path).unwrap());
        report.write("episode", &Episode { trial: 1, cost: 22.5 });
        report.write("winner", &"(Move 4)");
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert_eq!(lines[0], serde_json::json!({"type": "episode", "trial": 1, "cost": 22.5}));
        assert_eq!(lines[1], serde_json::json!({"type": "winner", "value": "(Move 4)"}));
        assert!(Report::open("", false).unwrap().file.is_none(), "empty: no report");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
