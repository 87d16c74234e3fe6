//! The parameters of a sweep: `NAME=LO:HI[:N]` as given ([`Vary`]), the scene key it
//! names ([`Param`]: a dotted path into the scene's TOML document, or an [`ALIASES`]
//! entry), and the one setter that writes a value there ([`set_number`]) before the
//! scene is parsed. Values are applied to the document, not to the parsed scene, so
//! the scene parser checks every run exactly as it checks a file (unknown keys, ranges,
//! derived values such as the cupula's short time constant from the viscosity).
//!
//! A path walks tables by key. In an array of tables (`[[otoconia]]`) a number picks
//! one entry (`otoconia.0.radius_um`) and a key applies to every entry
//! (`otoconia.radius_um`). A missing table on the way is created (`[endolymph]`, so
//! `endolymph.viscosity_pa_s` works on a scene without one); a missing array of tables
//! is an error (there is no otoconium to give a radius to).

use std::fmt;
use std::str::FromStr;

/// A name for a scene key that sweeps use often.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Alias {
    /// The short name (`viscosity`).
    pub name: &'static str,
    /// The dotted path it stands for (`endolymph.viscosity_pa_s`).
    pub path: &'static str,
    /// What it is, for `--help` and errors.
    pub what: &'static str,
}

/// The aliases of `--vary`, the one table of them (`--help` lists it).
pub const ALIASES: &[Alias] = &[
    Alias {
        name: "viscosity",
        path: "endolymph.viscosity_pa_s",
        what: "endolymph viscosity, Pa s",
    },
    Alias {
        name: "long_time_constant",
        path: "cupula.long_time_constant_s",
        what: "the cupula's long time constant, s",
    },
    Alias {
        name: "T_l",
        path: "cupula.long_time_constant_s",
        what: "the cupula's long time constant, s",
    },
    Alias {
        name: "radius",
        path: "otoconia.radius_um",
        what: "every otoconium's radius, um",
    },
    Alias {
        name: "count",
        path: "otoconia.count",
        what: "otoconia per [[otoconia]] entry, rounded to an integer",
    },
    Alias {
        name: "start",
        path: "otoconia.s_mm",
        what: "every otoconium's start, mm of arc from the cupula",
    },
    Alias {
        name: "hold",
        path: "motion.hold_s",
        what: "the maneuver's holds, s",
    },
    Alias {
        name: "transition",
        path: "motion.transition_s",
        what: "the maneuver's moves between positions, s: its speed",
    },
    Alias {
        name: "duct_radius",
        path: "labyrinth.duct_radius_um",
        what: "the ducts' radius, um",
    },
];

/// Keys whose values are integers in a scene: a swept value is rounded to the nearest.
pub const INTEGER_KEYS: &[&str] = &["count"];

/// Keys of a scene that are arrays of tables (`[[otoconia]]`); a path through one
/// that the scene lacks is an error rather than a table created.
pub const ARRAYS_OF_TABLES: &[&str] = &["otoconia"];

/// Keys that replace another key of the same table, their alternative in the scene
/// format: an otoconium starts `at` a named place or at `s_mm`, not both.
pub const REPLACES: &[(&str, &str)] = &[("s_mm", "at")];

/// Unit suffixes of scene keys, longest first: a column is named with its unit.
const UNIT_SUFFIXES: &[&str] = &[
    "_kg_m3", "_deg_s", "_pa_s", "_um", "_mm", "_pl", "_hz", "_deg", "_s", "_m",
];

/// Most parameters one sweep varies.
pub const MAX_PARAMS: usize = 16;

/// One `--vary NAME=LO:HI[:N]`, as given.
#[derive(Clone, Debug, PartialEq)]
pub struct Vary {
    /// The parameter's name: an alias or a dotted path.
    pub name: String,
    /// Lowest value, in the key's unit.
    pub lo: f64,
    /// Highest value.
    pub hi: f64,
    /// Grid points (`:N`), when given.
    pub points: Option<usize>,
}

/// Why a `--vary` cannot be read.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum VaryError {
    /// Not `NAME=LO:HI[:N]`.
    #[error("`{0}`: expected NAME=LO:HI or NAME=LO:HI:N, e.g. radius=5:15:3")]
    Form(String),
    /// A name with characters a scene key cannot have.
    #[error(
        "`{0}`: a parameter is an alias or a dotted path of scene keys (letters, digits, \
         `_`, `-`, entry numbers), e.g. endolymph.viscosity_pa_s or otoconia.0.radius_um"
    )]
    Name(String),
    /// LO or HI is not a finite number.
    #[error("`{spec}`: {which} `{text}` is not a finite number")]
    Number {
        /// The whole flag value.
        spec: String,
        /// `LO` or `HI`.
        which: &'static str,
        /// What was given.
        text: String,
    },
    /// N is not a whole number of at least 1.
    #[error("`{spec}`: N = `{text}`: give the number of grid points, a whole number >= 1")]
    Points {
        /// The whole flag value.
        spec: String,
        /// What was given.
        text: String,
    },
    /// LO above HI.
    #[error("`{spec}`: LO = {lo} is above HI = {hi}; give the range low to high")]
    Reversed {
        /// The whole flag value.
        spec: String,
        /// LO.
        lo: f64,
        /// HI.
        hi: f64,
    },
}

impl FromStr for Vary {
    type Err = VaryError;

    fn from_str(s: &str) -> Result<Self, VaryError> {
        let spec = s.trim();
        let (name, range) = spec
            .split_once('=')
            .ok_or_else(|| VaryError::Form(spec.into()))?;
        let name = name.trim();
        let valid = |c: char| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.');
        if name.is_empty() || !name.chars().all(valid) {
            return Err(VaryError::Name(name.into()));
        }
        let parts: Vec<&str> = range.split(':').map(str::trim).collect();
        let (lo, hi, n) = match parts.as_slice() {
            [lo, hi] => (*lo, *hi, None),
            [lo, hi, n] => (*lo, *hi, Some(*n)),
            _ => return Err(VaryError::Form(spec.into())),
        };
        let number = |which: &'static str, text: &str| {
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| VaryError::Number {
                    spec: spec.into(),
                    which,
                    text: text.into(),
                })
        };
        let (lo, hi) = (number("LO", lo)?, number("HI", hi)?);
        let points = match n {
            None => None,
            Some(text) => Some(text.parse::<usize>().ok().filter(|n| *n >= 1).ok_or_else(
                || VaryError::Points {
                    spec: spec.into(),
                    text: text.into(),
                },
            )?),
        };
        if lo > hi {
            return Err(VaryError::Reversed {
                spec: spec.into(),
                lo,
                hi,
            });
        }
        Ok(Vary {
            name: name.into(),
            lo,
            hi,
            points,
        })
    }
}

impl fmt::Display for Vary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}={}:{}", self.name, self.lo, self.hi)?;
        match self.points {
            Some(n) => write!(f, ":{n}"),
            None => Ok(()),
        }
    }
}

/// One step of a [`ScenePath`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segment {
    /// A key of a table.
    Key(String),
    /// An entry of an array of tables, from 0.
    Index(usize),
}

/// A dotted path into a scene's TOML document (`otoconia.0.radius_um`).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ScenePath(pub Vec<Segment>);

impl ScenePath {
    /// The path of `text`: keys separated by dots, entry numbers as digits; it starts
    /// with a key and ends with one.
    fn parse(text: &str) -> Option<Self> {
        let segments: Vec<Segment> = text
            .split('.')
            .map(|s| match s.parse::<usize>() {
                Ok(i) if s.chars().all(|c| c.is_ascii_digit()) => Some(Segment::Index(i)),
                _ if !s.is_empty() => Some(Segment::Key(s.to_string())),
                _ => None,
            })
            .collect::<Option<_>>()?;
        match (segments.first(), segments.last()) {
            (Some(Segment::Key(_)), Some(Segment::Key(_))) if segments.len() >= 2 => {
                Some(Self(segments))
            }
            _ => None,
        }
    }

    /// The last key (`radius_um`).
    pub fn key(&self) -> &str {
        match self.0.last() {
            Some(Segment::Key(k)) => k,
            _ => "",
        }
    }

    /// The keys without entry numbers (`otoconia.radius_um` of `otoconia.0.radius_um`).
    fn keys(&self) -> Vec<&str> {
        self.0
            .iter()
            .filter_map(|s| match s {
                Segment::Key(k) => Some(k.as_str()),
                Segment::Index(_) => None,
            })
            .collect()
    }

    /// Whether setting both paths could set the same value: the same keys, and no two
    /// different entry numbers at the same place.
    pub fn overlaps(&self, other: &ScenePath) -> bool {
        if self.keys() != other.keys() {
            return false;
        }
        let indices = |p: &ScenePath| -> Vec<Option<usize>> {
            let mut out = Vec::new();
            for (i, s) in p.0.iter().enumerate() {
                if let Segment::Key(_) = s {
                    out.push(match p.0.get(i + 1) {
                        Some(Segment::Index(n)) => Some(*n),
                        _ => None,
                    });
                }
            }
            out
        };
        indices(self)
            .iter()
            .zip(indices(other))
            .all(|(a, b)| match (a, b) {
                (Some(a), Some(b)) => *a == b,
                _ => true,
            })
    }
}

impl fmt::Display for ScenePath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            if i > 0 {
                f.write_str(".")?;
            }
            match s {
                Segment::Key(k) => f.write_str(k)?,
                Segment::Index(n) => write!(f, "{n}")?,
            }
        }
        Ok(())
    }
}

/// A swept parameter: what was asked and the scene key it sets.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The `--vary` as given.
    pub vary: Vary,
    /// The key it sets.
    pub path: ScenePath,
    /// Its column in `sweep.csv`: the name as given, with the key's unit appended when
    /// the name does not end with it (`radius` -> `radius_um`).
    pub column: String,
    /// The key holds an integer ([`INTEGER_KEYS`]): values are rounded.
    pub integer: bool,
}

/// A `--vary` name that is neither an alias nor a dotted path.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "--vary {name}=...: `{name}` is not a parameter; give a dotted path into the scene \
     (endolymph.viscosity_pa_s, cupula.long_time_constant_s, otoconia.radius_um, \
     otoconia.0.radius_um, motion.hold_s) or one of the aliases {}",
    alias_names()
)]
pub struct UnknownParam {
    /// The name given.
    pub name: String,
}

/// The aliases' names, comma separated.
pub fn alias_names() -> String {
    ALIASES
        .iter()
        .map(|a| a.name)
        .collect::<Vec<_>>()
        .join(", ")
}

impl Param {
    /// The parameter `vary` names: an alias, else a dotted path.
    pub fn resolve(vary: &Vary) -> Result<Self, UnknownParam> {
        let unknown = || UnknownParam {
            name: vary.name.clone(),
        };
        let path = match ALIASES.iter().find(|a| a.name == vary.name) {
            Some(a) => ScenePath::parse(a.path).ok_or_else(unknown)?,
            None => ScenePath::parse(&vary.name).ok_or_else(unknown)?,
        };
        let key = path.key();
        let column = match UNIT_SUFFIXES.iter().find(|u| key.ends_with(*u)) {
            Some(unit) if !vary.name.ends_with(unit) => format!("{}{unit}", vary.name),
            _ => vary.name.clone(),
        };
        Ok(Param {
            integer: INTEGER_KEYS.contains(&key),
            vary: vary.clone(),
            path,
            column,
        })
    }

    /// `value` as the key takes it: rounded for an integer key.
    pub fn applied(&self, value: f64) -> f64 {
        if self.integer {
            value.round()
        } else {
            value
        }
    }

    /// `value` (already [`Self::applied`]) as a TOML value of the key's type.
    pub fn toml_value(&self, value: f64) -> toml::Value {
        if self.integer {
            // Bounded by the range check of the flag (finite); the scene parser
            // bounds the count itself.
            toml::Value::Integer(value.round().clamp(i64::MIN as f64, i64::MAX as f64) as i64)
        } else {
            toml::Value::Float(value)
        }
    }
}

/// Why a value cannot be set at a path of a scene.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PathError {
    /// A step of the path is a value, not a table.
    #[error("`{path}`: `{at}` is {found}, not a table")]
    NotATable {
        /// The whole path.
        path: String,
        /// The part that is not a table.
        at: String,
        /// What it is (`a number`, `an array of strings`).
        found: String,
    },
    /// An entry number into a table.
    #[error("`{path}`: `{at}` is a table, not an array of tables; drop the entry number")]
    IndexIntoTable {
        /// The whole path.
        path: String,
        /// The table.
        at: String,
    },
    /// An entry number past the end.
    #[error(
        "`{path}`: the scene has {len} [[{at}]] entr{}; entry numbers run from 0 to {}",
        if *len == 1 { "y" } else { "ies" },
        len.saturating_sub(1)
    )]
    NoSuchEntry {
        /// The whole path.
        path: String,
        /// The array.
        at: String,
        /// Its length.
        len: usize,
    },
    /// An array of tables the scene does not have, or has empty.
    #[error("`{path}`: the scene has no [[{at}]]; add one to the scene to vary its keys")]
    NoEntries {
        /// The whole path.
        path: String,
        /// The array.
        at: String,
    },
    /// The key holds something other than a number.
    #[error("`{path}` holds {found} in the scene; only numeric keys can be varied")]
    NotANumber {
        /// The whole path.
        path: String,
        /// What it holds.
        found: String,
    },
}

/// Sets `value` at `path` in the scene document `doc`: through every entry of an array
/// of tables unless an entry number picks one, creating missing tables on the way; a
/// key that replaces another ([`REPLACES`]) removes it from its table.
pub fn set_number(
    doc: &mut toml::Table,
    path: &ScenePath,
    value: &toml::Value,
) -> Result<(), PathError> {
    set_in_table(doc, &path.0, path, 0, value)
}

fn set_in_table(
    table: &mut toml::Table,
    rest: &[Segment],
    path: &ScenePath,
    depth: usize,
    value: &toml::Value,
) -> Result<(), PathError> {
    let whole = || path.to_string();
    let at = |n: usize| ScenePath(path.0[..n].to_vec()).to_string();
    let key = match rest.first() {
        Some(Segment::Key(k)) => k,
        Some(Segment::Index(_)) => {
            return Err(PathError::IndexIntoTable {
                path: whole(),
                at: at(depth),
            })
        }
        None => return Ok(()),
    };
    if rest.len() == 1 {
        if let Some(old) = table.get(key) {
            if !matches!(old, toml::Value::Integer(_) | toml::Value::Float(_)) {
                return Err(PathError::NotANumber {
                    path: whole(),
                    found: describe(old),
                });
            }
        }
        table.insert(key.clone(), value.clone());
        for (k, replaced) in REPLACES {
            if k == key {
                table.remove(*replaced);
            }
        }
        return Ok(());
    }
    if !table.contains_key(key.as_str()) {
        if ARRAYS_OF_TABLES.contains(&key.as_str()) {
            return Err(PathError::NoEntries {
                path: whole(),
                at: at(depth + 1),
            });
        }
        table.insert(key.clone(), toml::Value::Table(toml::Table::new()));
    }
    match table.get_mut(key.as_str()) {
        Some(toml::Value::Table(sub)) => set_in_table(sub, &rest[1..], path, depth + 1, value),
        Some(toml::Value::Array(entries)) => {
            set_in_array(entries, &rest[1..], path, depth + 1, value)
        }
        Some(other) => Err(PathError::NotATable {
            path: whole(),
            at: at(depth + 1),
            found: describe(other),
        }),
        None => Ok(()),
    }
}

fn set_in_array(
    entries: &mut [toml::Value],
    rest: &[Segment],
    path: &ScenePath,
    depth: usize,
    value: &toml::Value,
) -> Result<(), PathError> {
    let whole = || path.to_string();
    let at = |n: usize| ScenePath(path.0[..n].to_vec()).to_string();
    let not_tables = |v: &toml::Value| PathError::NotATable {
        path: whole(),
        at: at(depth),
        found: format!("an array of {}", plural(v)),
    };
    match rest.first() {
        Some(Segment::Index(i)) => {
            let len = entries.len();
            match entries.get_mut(*i) {
                Some(toml::Value::Table(t)) => set_in_table(t, &rest[1..], path, depth + 1, value),
                Some(other) => Err(not_tables(other)),
                None => Err(PathError::NoSuchEntry {
                    path: whole(),
                    at: at(depth),
                    len,
                }),
            }
        }
        _ => {
            if entries.is_empty() {
                return Err(PathError::NoEntries {
                    path: whole(),
                    at: at(depth),
                });
            }
            for e in entries.iter_mut() {
                match e {
                    toml::Value::Table(t) => set_in_table(t, rest, path, depth, value)?,
                    other => return Err(not_tables(other)),
                }
            }
            Ok(())
        }
    }
}

/// What a TOML value is, for errors: `a string ("epley")`, `a number`, `a table`.
fn describe(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => format!("a string (\"{s}\")"),
        toml::Value::Integer(_) | toml::Value::Float(_) => "a number".into(),
        toml::Value::Boolean(b) => format!("a boolean ({b})"),
        toml::Value::Datetime(_) => "a date".into(),
        toml::Value::Array(_) => "an array".into(),
        toml::Value::Table(_) => "a table".into(),
    }
}

/// The kind of value, plural: `strings`, `numbers`.
fn plural(v: &toml::Value) -> &'static str {
    match v {
        toml::Value::String(_) => "strings",
        toml::Value::Integer(_) | toml::Value::Float(_) => "numbers",
        toml::Value::Boolean(_) => "booleans",
        toml::Value::Datetime(_) => "dates",
        toml::Value::Array(_) => "arrays",
        toml::Value::Table(_) => "tables",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = "[scene]\nname = \"t\"\n[labyrinth]\ncanals = [\"right\"]\n\
        [[otoconia]]\ncanal = \"right-posterior\"\nradius_um = 7.5\nat = \"lowest\"\n\
        [[otoconia]]\ncanal = \"right-posterior\"\nradius_um = 10\n\
        [motion]\nkind = \"maneuver\"\nname = \"dix-hallpike\"\nside = \"right\"\n";

    fn doc() -> toml::Table {
        SCENE.parse().unwrap()
    }

    fn param(spec: &str) -> Param {
        Param::resolve(&spec.parse().unwrap()).unwrap()
    }

    fn set(doc: &mut toml::Table, spec: &str, v: f64) -> Result<(), PathError> {
        let p = param(spec);
        set_number(doc, &p.path, &p.toml_value(p.applied(v)))
    }

    #[test]
    fn vary_reads_name_range_and_points() {
        let v: Vary = " radius = 5 : 15 : 3 ".parse().unwrap();
        assert_eq!(
            v,
            Vary {
                name: "radius".into(),
                lo: 5.0,
                hi: 15.0,
                points: Some(3)
            }
        );
        assert_eq!(v.to_string(), "radius=5:15:3");
        let v: Vary = "endolymph.viscosity_pa_s=8.5e-4:1e-3".parse().unwrap();
        assert_eq!((v.lo, v.hi, v.points), (8.5e-4, 1e-3, None));
        assert_eq!("x=-2:-1".parse::<Vary>().unwrap().lo, -2.0);
        let err = |s: &str| s.parse::<Vary>().unwrap_err().to_string();
        assert!(
            err("radius").contains("expected NAME=LO:HI"),
            "{}",
            err("radius")
        );
        assert!(err("radius=5").contains("expected NAME=LO:HI"));
        assert!(err("radius=1:2:3:4").contains("expected NAME=LO:HI"));
        assert!(err("radius=15:5").contains("LO = 15 is above HI = 5"));
        assert!(err("radius=5:15:0").contains("N = `0`"));
        assert!(err("radius=5:15:2.5").contains("N = `2.5`"));
        assert!(err("radius=nan:15").contains("LO `nan` is not a finite number"));
        assert!(err("radius=1:inf").contains("HI `inf`"));
        assert!(err("rad ius=1:2").contains("dotted path"));
        assert!(err("=1:2").contains("dotted path"));
    }

    #[test]
    fn aliases_resolve_and_columns_carry_the_unit() {
        let p = param("radius=5:15");
        assert_eq!(p.path.to_string(), "otoconia.radius_um");
        assert_eq!(p.column, "radius_um");
        assert!(!p.integer);
        assert_eq!(param("viscosity=1:2").column, "viscosity_pa_s");
        assert_eq!(param("T_l=4:6").column, "T_l_s");
        assert_eq!(param("T_l=4:6").path, param("long_time_constant=4:6").path);
        assert_eq!(param("start=1:2").column, "start_mm");
        assert_eq!(param("hold=1:2").column, "hold_s");
        assert_eq!(param("duct_radius=100:200").column, "duct_radius_um");
        let c = param("count=1:10");
        assert!(c.integer);
        assert_eq!((c.column.as_str(), c.applied(3.5)), ("count", 4.0));
        assert_eq!(c.toml_value(4.0), toml::Value::Integer(4));
        let p = param("otoconia.0.radius_um=1:2");
        assert_eq!(p.column, "otoconia.0.radius_um");
        assert_eq!(p.path.0[1], Segment::Index(0));
        // Every alias names a path.
        for a in ALIASES {
            assert!(ScenePath::parse(a.path).is_some(), "{}", a.path);
        }
        let e = Param::resolve(&"foo=1:2".parse().unwrap()).unwrap_err();
        assert!(
            e.to_string().contains("`foo` is not a parameter") && e.to_string().contains("T_l"),
            "{e}"
        );
        for bad in ["otoconia.0=1:2", "0.radius=1:2", "a..b=1:2"] {
            assert!(Param::resolve(&bad.parse().unwrap()).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_key_of_every_entry_or_of_one() {
        let mut d = doc();
        set(&mut d, "radius=5:15", 12.0).unwrap();
        let radii = |d: &toml::Table| -> Vec<toml::Value> {
            d["otoconia"]
                .as_array()
                .unwrap()
                .iter()
                .map(|o| o["radius_um"].clone())
                .collect()
        };
        assert_eq!(
            radii(&d),
            [toml::Value::Float(12.0), toml::Value::Float(12.0)]
        );
        set(&mut d, "otoconia.1.radius_um=1:20", 3.0).unwrap();
        assert_eq!(
            radii(&d),
            [toml::Value::Float(12.0), toml::Value::Float(3.0)]
        );
        // An integer key gets an integer; an absent key is added.
        set(&mut d, "count=1:10", 2.6).unwrap();
        assert_eq!(d["otoconia"][0]["count"], toml::Value::Integer(3));
        assert_eq!(d["otoconia"][1]["count"], toml::Value::Integer(3));
        // s_mm replaces `at`.
        set(&mut d, "start=1:5", 2.5).unwrap();
        assert!(d["otoconia"][0].get("at").is_none());
        assert_eq!(d["otoconia"][0]["s_mm"], toml::Value::Float(2.5));
        // The rest of the document is untouched.
        assert_eq!(d["otoconia"][0]["canal"].as_str(), Some("right-posterior"));
        assert_eq!(d["motion"]["name"].as_str(), Some("dix-hallpike"));
    }

    #[test]
    fn missing_tables_are_created_and_missing_arrays_are_errors() {
        let mut d = doc();
        assert!(d.get("endolymph").is_none());
        set(&mut d, "viscosity=1e-3:2e-3", 9e-4).unwrap();
        assert_eq!(d["endolymph"]["viscosity_pa_s"], toml::Value::Float(9e-4));
        set(&mut d, "motion.hold_s=1:2", 20.0).unwrap();
        assert_eq!(d["motion"]["hold_s"], toml::Value::Float(20.0));
        let mut bare: toml::Table = "[scene]\nname = \"b\"\n".parse().unwrap();
        let e = set(&mut bare, "radius=1:2", 1.5).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`otoconia.radius_um`: the scene has no [[otoconia]]; add one to the scene to vary its keys"
        );
    }

    #[test]
    fn paths_that_do_not_fit_the_document_are_named() {
        let mut d = doc();
        let e = set(&mut d, "otoconia.2.radius_um=1:2", 1.5).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`otoconia.2.radius_um`: the scene has 2 [[otoconia]] entries; entry numbers run from 0 to 1"
        );
        let e = set(&mut d, "motion.name=1:2", 1.5).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`motion.name` holds a string (\"dix-hallpike\") in the scene; only numeric keys can be varied"
        );
        let e = set(&mut d, "otoconia.radius_um.x=1:2", 1.5).unwrap_err();
        assert_eq!(
            e.to_string(),
            "`otoconia.radius_um.x`: `otoconia.radius_um` is a number, not a table"
        );
        let e = set(&mut d, "labyrinth.canals.x=1:2", 1.5).unwrap_err();
        assert!(e.to_string().contains("an array of strings"), "{e}");
        let e = set(&mut d, "motion.0.hold_s=1:2", 1.5).unwrap_err();
        assert!(e.to_string().contains("`motion` is a table"), "{e}");
    }

    #[test]
    fn overlapping_paths_are_seen() {
        let p = |s: &str| param(&format!("{s}=1:2")).path;
        assert!(p("radius").overlaps(&p("otoconia.radius_um")));
        assert!(p("radius").overlaps(&p("otoconia.1.radius_um")));
        assert!(!p("otoconia.0.radius_um").overlaps(&p("otoconia.1.radius_um")));
        assert!(!p("radius").overlaps(&p("count")));
        assert!(p("T_l").overlaps(&p("long_time_constant")));
    }
}
