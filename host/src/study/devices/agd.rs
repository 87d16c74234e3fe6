//! `.agd` epoch counts (ActiLife's SQLite database).
//!
//! Tables used: `settings(settingID, settingName, settingValue)` for `epochlength`
//! (s), `startdatetime` (.NET ticks, local), `deviceserial` and, when present, a time
//! zone; `data(dataTimestamp, axis1, axis2, axis3, steps, ...)` with one row per epoch,
//! timestamps in .NET ticks of local time. Axis1 is the device's Y (vertical on the
//! hip), Axis2 its X, Axis3 its Z.

use super::{dotnet_ticks_to_unix_s, DeviceFileError, EpochRecording, Location};
use rusqlite::{Connection, OpenFlags};
use std::collections::HashMap;
use std::path::Path;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// The longest an `.agd` query may run without giving a row, seconds: 30. ActiLife
/// writes plain tables, so every row comes in microseconds; the slowest legitimate
/// wait is the sort before the first `data` row, a few seconds for a year of 1-s
/// epochs (31.6 million rows). A query past this is a hostile schema (a recursive
/// view, a pathological index) and is interrupted with an error.
pub const MAX_AGD_WAIT_S: u64 = 30;

/// SQLite virtual-machine steps between checks of [`MAX_AGD_WAIT_S`]: some
/// microseconds of work, so the check costs nothing and fires promptly.
const PROGRESS_EVERY_OPS: i32 = 100_000;

/// The tables read, which ActiLife writes as plain tables; a view of the same name
/// (which could compute rows without end) is refused.
const AGD_TABLES: [&str; 2] = ["settings", "data"];

/// Setting names that have been seen holding a time zone in `.agd` files.
const TIMEZONE_SETTINGS: [&str; 3] = ["timezone", "TimeZone", "time zone"];

/// Reads an `.agd` file's settings and its `data` rows in timestamp order.
pub fn read_agd(path: &Path) -> Result<EpochRecording, DeviceFileError> {
    if !path.is_file() {
        return Err(DeviceFileError::new(path, "no such file")
            .hint("check the path; an .agd file is exported by ActiLife"));
    }
    let db = Connection::open_with_flags(
        path,
        OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
    )
    .map_err(|e| sqlite_error(path, "cannot open the file as SQLite", e))?;
    // Nothing in the file may write, call the schema's functions, or make SQLite hold
    // more than 64 MiB of page cache and 512 MiB in all (the heap limit is SQLite's,
    // for the process; an .agd of a year of 1-s epochs needs a few MB of it at a time).
    db.execute_batch(
        "PRAGMA query_only = 1; PRAGMA trusted_schema = 0; \
         PRAGMA cache_size = -65536; PRAGMA hard_heap_limit = 536870912;",
    )
    .map_err(|e| sqlite_error(path, "cannot set the reader's limits", e))?;
    let watchdog = guard_queries(path, &db, MAX_AGD_WAIT_S)?;
    check_tables(path, &db)?;

    watchdog.mark();
    let settings = read_settings(path, &db)?;
    let lookup: HashMap<&str, &str> = settings
        .iter()
        .map(|(k, v)| (k.as_str(), v.as_str()))
        .collect();

    let epoch_s = {
        let raw = lookup.get("epochlength").ok_or_else(|| {
            DeviceFileError::new(path, "settings has no 'epochlength' row")
                .at(Location::Setting("epochlength".into()))
                .hint("re-export the file from ActiLife; the epoch length is needed to place epochs in time")
        })?;
        raw.trim()
            .parse::<u32>()
            .ok()
            .filter(|s| *s > 0)
            .ok_or_else(|| {
                DeviceFileError::new(
                    path,
                    format!("epochlength '{raw}': expected a positive whole number of seconds"),
                )
                .at(Location::Setting("epochlength".into()))
            })?
    };
    let start_unix_s = match lookup.get("startdatetime") {
        Some(raw) => Some(
            raw.trim()
                .parse::<i64>()
                .map(dotnet_ticks_to_unix_s)
                .map_err(|_| {
                    DeviceFileError::new(
                        path,
                        format!("startdatetime '{raw}': expected .NET ticks (an integer)"),
                    )
                    .at(Location::Setting("startdatetime".into()))
                })?,
        ),
        None => None,
    };

    let mut rec = EpochRecording {
        epoch_s,
        timezone: TIMEZONE_SETTINGS
            .iter()
            .find_map(|k| lookup.get(k))
            .map(|v| v.trim().to_owned())
            .filter(|v| !v.is_empty()),
        serial: lookup
            .get("deviceserial")
            .map(|v| v.trim().to_owned())
            .filter(|v| !v.is_empty()),
        ..Default::default()
    };
    watchdog.mark();
    read_data(path, &db, &mut rec, &watchdog)?;

    rec.start_unix_s = match (start_unix_s, rec.timestamps_unix_s.first()) {
        (Some(s), _) => s,
        (None, Some(first)) => {
            rec.warnings
                .push("settings has no startdatetime; start taken from the first data row".into());
            *first
        }
        (None, None) => 0.0,
    };
    check_epochs(&mut rec, &lookup);
    rec.settings = settings;
    Ok(rec)
}

/// When the last row came, for the progress handler of [`guard_queries`].
struct Watchdog {
    start: Instant,
    /// Milliseconds from `start` to the last row (or query start).
    last_row: Arc<AtomicU64>,
}

impl Watchdog {
    /// A row has come (or a query starts): the wait starts again.
    fn mark(&self) {
        self.last_row
            .store(self.start.elapsed().as_millis() as u64, Ordering::Relaxed);
    }
}

/// Installs the progress handler that interrupts a query giving no row for
/// `limit_s` ([`MAX_AGD_WAIT_S`]); the returned watchdog is marked at each row.
fn guard_queries(path: &Path, db: &Connection, limit_s: u64) -> Result<Watchdog, DeviceFileError> {
    let start = Instant::now();
    let last_row = Arc::new(AtomicU64::new(0));
    let seen = Arc::clone(&last_row);
    db.progress_handler(
        PROGRESS_EVERY_OPS,
        Some(move || {
            let now = start.elapsed().as_millis() as u64;
            now.saturating_sub(seen.load(Ordering::Relaxed)) > limit_s * 1000
        }),
    )
    .map_err(|e| sqlite_error(path, "cannot set up the SQLite connection", e))?;
    Ok(Watchdog { start, last_row })
}

/// Refuses a file whose `settings` or `data` is not a plain table (a view, which can
/// compute rows without end, or a virtual table).
fn check_tables(path: &Path, db: &Connection) -> Result<(), DeviceFileError> {
    for name in AGD_TABLES {
        let kind: Option<String> = db
            .query_row(
                "SELECT type FROM sqlite_master WHERE lower(name) = ?1 ORDER BY type = 'table' DESC LIMIT 1",
                [name],
                |row| row.get(0),
            )
            .map(Some)
            .or_else(|e| match e {
                rusqlite::Error::QueryReturnedNoRows => Ok(None),
                e => Err(sqlite_error(path, "cannot read the database schema", e)),
            })?;
        let sql: Option<String> = db
            .query_row(
                "SELECT sql FROM sqlite_master WHERE lower(name) = ?1 AND type = 'table'",
                [name],
                |row| row.get(0),
            )
            .ok()
            .flatten();
        let virtual_table = sql.is_some_and(|s| s.to_ascii_uppercase().contains("VIRTUAL"));
        match kind.as_deref() {
            // A missing table is reported by the reader that needs it.
            None => {}
            Some("table") if !virtual_table => {}
            Some(other) => {
                let what = if virtual_table {
                    "virtual table"
                } else {
                    other
                };
                return Err(DeviceFileError::new(
                    path,
                    format!("'{name}' is a {what}, not a table; ActiLife writes settings and data as plain tables"),
                )
                .hint("the file was not written by ActiLife or has been altered; vestib reads only plain tables, so re-export it from ActiLife"));
            }
        }
    }
    Ok(())
}

fn sqlite_error(path: &Path, what: &str, e: rusqlite::Error) -> DeviceFileError {
    if e.sqlite_error_code() == Some(rusqlite::ErrorCode::OperationInterrupted) {
        return DeviceFileError::new(
            path,
            format!("{what}: a query gave no row within the time limit ({MAX_AGD_WAIT_S} s) and was stopped"),
        )
        .caused_by(e)
        .hint("ActiLife's tables answer in milliseconds; this file's schema makes SQLite compute without end (the limit is MAX_AGD_WAIT_S); re-export it from ActiLife");
    }
    DeviceFileError::new(path, what.to_owned())
        .caused_by(e)
        .hint("an .agd file is an SQLite database written by ActiLife; check that this is one and that it is not truncated")
}

fn read_settings(path: &Path, db: &Connection) -> Result<Vec<(String, String)>, DeviceFileError> {
    let mut stmt = db
        .prepare("SELECT settingName, settingValue FROM settings ORDER BY settingID")
        .map_err(|e| sqlite_error(path, "cannot read the settings table", e))?;
    let rows = stmt
        .query_map([], |row| {
            Ok((
                row.get::<_, Option<String>>(0)?.unwrap_or_default(),
                row.get::<_, Option<String>>(1)?.unwrap_or_default(),
            ))
        })
        .map_err(|e| sqlite_error(path, "cannot read the settings table", e))?;
    rows.collect::<Result<Vec<_>, _>>()
        .map_err(|e| sqlite_error(path, "cannot read the settings table", e))
}

fn read_data(
    path: &Path,
    db: &Connection,
    rec: &mut EpochRecording,
    watchdog: &Watchdog,
) -> Result<(), DeviceFileError> {
    let mark = || watchdog.mark();
    let columns: Vec<String> = {
        let mut stmt = db
            .prepare("SELECT name FROM pragma_table_info('data')")
            .map_err(|e| sqlite_error(path, "cannot read the data table's columns", e))?;
        let names = stmt
            .query_map([], |row| row.get::<_, String>(0))
            .and_then(|rows| rows.collect::<Result<Vec<_>, _>>())
            .map_err(|e| sqlite_error(path, "cannot read the data table's columns", e))?;
        names.into_iter().map(|n| n.to_ascii_lowercase()).collect()
    };
    for need in ["datatimestamp", "axis1", "axis2", "axis3"] {
        if !columns.iter().any(|c| c == need) {
            return Err(DeviceFileError::new(
                path,
                format!(
                    "the data table has no '{need}' column (columns: {})",
                    if columns.is_empty() {
                        "none, or no data table".to_owned()
                    } else {
                        columns.join(", ")
                    }
                ),
            )
            .hint("expected an ActiLife .agd with data(dataTimestamp, axis1, axis2, axis3, ...)"));
        }
    }
    let has_steps = columns.iter().any(|c| c == "steps");
    let sql = format!(
        "SELECT dataTimestamp, axis1, axis2, axis3{} FROM data ORDER BY dataTimestamp",
        if has_steps { ", steps" } else { "" }
    );
    let mut stmt = db
        .prepare(&sql)
        .map_err(|e| sqlite_error(path, "cannot read the data table", e))?;
    mark();
    let mut rows = stmt
        .query([])
        .map_err(|e| sqlite_error(path, "cannot read the data table", e))?;
    let mut steps = Vec::new();
    let mut row_no = 0usize;
    while let Some(row) = rows.next().map_err(|e| {
        sqlite_error(path, "cannot read the data table", e).at(Location::Row(row_no + 1))
    })? {
        row_no += 1;
        mark();
        let at = Location::Row(row_no);
        let ticks: i64 = row.get(0).map_err(|e| {
            sqlite_error(path, "dataTimestamp: expected .NET ticks (an integer)", e).at(at.clone())
        })?;
        rec.timestamps_unix_s.push(dotnet_ticks_to_unix_s(ticks));
        let count = |i: usize, name: &str| -> Result<u32, DeviceFileError> {
            let v: Option<f64> = row.get(i).map_err(|e| {
                sqlite_error(path, &format!("{name}: expected a number"), e).at(at.clone())
            })?;
            match v {
                Some(v) if v >= 0.0 && v.fract() == 0.0 && v <= u32::MAX as f64 => Ok(v as u32),
                other => Err(DeviceFileError::new(
                    path,
                    format!("{name} is {other:?}; expected a whole number of counts >= 0"),
                )
                .at(at.clone())
                .hint("the file may have been edited or damaged; re-export it from ActiLife")),
            }
        };
        rec.axis1.push(count(1, "axis1")?);
        rec.axis2.push(count(2, "axis2")?);
        rec.axis3.push(count(3, "axis3")?);
        if has_steps {
            steps.push(count(4, "steps")?);
        }
    }
    rec.steps = has_steps.then_some(steps);
    Ok(())
}

/// Warns when epochs are not `epoch_s` apart or do not match `epochcount`.
fn check_epochs(rec: &mut EpochRecording, settings: &HashMap<&str, &str>) {
    let step = rec.epoch_s as f64;
    let t = &rec.timestamps_unix_s;
    let odd: Vec<usize> = (1..t.len()).filter(|&i| t[i] - t[i - 1] != step).collect();
    if let Some(&first) = odd.first() {
        rec.warnings.push(format!(
            "{} epochs are not {} s after the one before; first: data row {} is {} s after row {}",
            odd.len(),
            rec.epoch_s,
            first + 1,
            t[first] - t[first - 1],
            first
        ));
    }
    if let Some(&first) = t.first() {
        if first != rec.start_unix_s {
            rec.warnings.push(format!(
                "the first epoch starts at {first}, startdatetime says {}",
                rec.start_unix_s
            ));
        }
    }
    if let Some(n) = settings
        .get("epochcount")
        .and_then(|v| v.trim().parse::<usize>().ok())
    {
        if n != rec.len() {
            rec.warnings.push(format!(
                "settings epochcount is {n} but the data table has {} rows",
                rec.len()
            ));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testdata::shared_data;

    #[test]
    fn example5sec_agd_epochs() {
        let Some(path) = shared_data("actigraph/example5sec.agd", "example5sec_agd_epochs") else {
            return;
        };
        let rec = read_agd(&path).unwrap();
        assert!(rec.warnings.is_empty(), "{:?}", rec.warnings);
        assert_eq!(rec.epoch_s, 5);
        assert_eq!(rec.len(), 36);
        assert_eq!(rec.start_unix_s, 1_686_645_240.0);
        assert_eq!(rec.serial.as_deref(), Some("TAS1H52220588"));
        assert_eq!(rec.timezone, None);
        assert_eq!(rec.timestamps_unix_s[0], 1_686_645_240.0);
        assert_eq!(rec.timestamps_unix_s[35], 1_686_645_240.0 + 35.0 * 5.0);
        assert_eq!((rec.axis1[0], rec.axis2[0], rec.axis3[0]), (171, 92, 261));
        assert_eq!((rec.axis1[3], rec.axis2[3], rec.axis3[3]), (262, 508, 486));
        let sum = |v: &[u32]| v.iter().map(|x| *x as u64).sum::<u64>();
        assert_eq!(sum(&rec.axis1), 6_513);
        assert_eq!(sum(&rec.axis2), 10_420);
        assert_eq!(sum(&rec.axis3), 9_018);
        let steps = rec.steps.as_ref().unwrap();
        assert_eq!(steps[..5], [1, 2, 2, 2, 4]);
        assert_eq!(sum(steps), 126);
        assert!(
            (rec.vector_magnitude(0) - (171f64.powi(2) + 92f64.powi(2) + 261f64.powi(2)).sqrt())
                .abs()
                < 1e-9
        );
        assert!(rec
            .settings
            .iter()
            .any(|(k, v)| k == "modenumber" && v == "61"));
    }

    fn tiny_agd(path: &Path, with_steps: bool, rows: &[(i64, f64)]) {
        let db = Connection::open(path).unwrap();
        db.execute_batch(
            "CREATE TABLE settings (settingID INTEGER PRIMARY KEY, settingName VARCHAR(64), settingValue VARCHAR(8192));
             INSERT INTO settings (settingName, settingValue) VALUES ('epochlength', '60'), ('deviceserial', 'MOS2E00000000'), ('timezone', '01:00:00'), ('epochcount', '3');",
        )
        .unwrap();
        let steps = if with_steps { ", steps REAL" } else { "" };
        db.execute_batch(&format!(
            "CREATE TABLE data (dataTimestamp INTEGER, axis1 REAL, axis2 REAL, axis3 REAL{steps});"
        ))
        .unwrap();
        for (ticks, a1) in rows {
            if with_steps {
                db.execute("INSERT INTO data VALUES (?1, ?2, 1, 2, 3)", (ticks, a1))
                    .unwrap();
            } else {
                db.execute("INSERT INTO data VALUES (?1, ?2, 1, 2)", (ticks, a1))
                    .unwrap();
            }
        }
    }

    const T0: i64 = 638_222_420_400_000_000;
    const MIN: i64 = 600_000_000;

    #[test]
    fn rows_come_in_timestamp_order_and_gaps_warn() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("tiny.agd");
        // Inserted out of order, with a one-epoch gap; no startdatetime, no steps.
        tiny_agd(
            &path,
            false,
            &[(T0 + 3 * MIN, 30.0), (T0, 10.0), (T0 + MIN, 20.0)],
        );
        let rec = read_agd(&path).unwrap();
        assert_eq!(rec.epoch_s, 60);
        assert_eq!(rec.axis1, vec![10, 20, 30]);
        assert_eq!(rec.steps, None);
        assert_eq!(rec.timezone.as_deref(), Some("01:00:00"));
        assert_eq!(rec.start_unix_s, 1_686_645_240.0);
        assert_eq!(rec.timestamps_unix_s[2] - rec.timestamps_unix_s[0], 180.0);
        assert_eq!(rec.warnings.len(), 2, "{:?}", rec.warnings);
        assert!(rec.warnings[0].contains("startdatetime"));
        assert!(
            rec.warnings[1].contains("data row 3 is 120 s after row 2"),
            "{}",
            rec.warnings[1]
        );
    }

    /// Issue 18: a `data` that is a recursive view (rows without end) was read until
    /// memory ran out; now it is refused before any query on it.
    #[test]
    fn recursive_view_is_refused_quickly() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("recursive.agd");
        {
            let db = Connection::open(&path).unwrap();
            db.execute_batch(crate::testdata::raw_files::RECURSIVE_AGD_SQL)
                .unwrap();
        }
        let t = Instant::now();
        let e = read_agd(&path).unwrap_err().to_string();
        assert!(t.elapsed().as_secs() < 5);
        assert!(
            e.contains("recursive.agd") && e.contains("'data' is a view"),
            "{e}"
        );
    }

    /// A query that computes without giving a row is interrupted (with a 1 s limit
    /// here instead of MAX_AGD_WAIT_S).
    #[test]
    fn endless_query_is_interrupted() {
        let db = Connection::open_in_memory().unwrap();
        let _dog = guard_queries(Path::new("x.agd"), &db, 1).unwrap();
        let t = Instant::now();
        let r: Result<i64, _> = db.query_row(
            "WITH RECURSIVE r(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM r) SELECT sum(x) FROM r",
            [],
            |row| row.get(0),
        );
        let e = sqlite_error(Path::new("x.agd"), "cannot read", r.unwrap_err());
        assert!(t.elapsed().as_secs() < 5);
        assert!(
            e.to_string()
                .contains("x.agd: cannot read: a query gave no row"),
            "{e}"
        );
    }

    #[test]
    fn bad_values_and_files_are_errors_with_place_and_hint() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("neg.agd");
        tiny_agd(&path, true, &[(T0, 10.0), (T0 + MIN, -4.0)]);
        let e = read_agd(&path).unwrap_err();
        assert!(
            e.to_string()
                .contains("neg.agd, data row 2: axis1 is Some(-4.0)"),
            "{e}"
        );
        assert!(e.hint.is_some());

        let text = dir.path().join("text.agd");
        std::fs::write(
            &text,
            "not a database, just some text that is long enough to not be a header",
        )
        .unwrap();
        let e = read_agd(&text).unwrap_err();
        assert!(e.to_string().contains("text.agd"), "{e}");
        assert!(e.hint.as_deref().unwrap().contains("SQLite"), "{e}");

        let e = read_agd(&dir.path().join("missing.agd")).unwrap_err();
        assert!(e.to_string().contains("missing.agd: no such file"), "{e}");
    }
}
