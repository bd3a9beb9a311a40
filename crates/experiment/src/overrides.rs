//! `--set KEY=V1,V2,...`: overrides of configuration keys from the command line, and the
//! grid of configurations they span (the cells of `atta sweep`).
//!
//! A key is any `section.key` that `atta config` prints; a value is written as in a
//! configuration file (`0.02`, `7`, `"nest"` or plain `nest`, `["nest", "cache"]`). A
//! value is applied to the configuration through the same deserialiser and the same
//! validation as a configuration file, so a bad value gets the file's message, with the
//! flag named where the file would name the file and line. An unknown key names the
//! closest valid one. Nothing here does IO.

use serde::{Deserialize, Serialize};

use crate::config::{Config, ConfigFileError, Setup};

pub use crate::spelling::{closest, unknown_field_hint};

/// A `--set` flag that cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum OverrideError {
    /// Not `KEY=V1,V2,...`.
    #[error("--set {flag}: {message}")]
    Syntax {
        /// The flag's argument, as given.
        flag: String,
        /// What is wrong.
        message: String,
    },
    /// The key is not a configuration key.
    #[error("--set {flag}: unknown key `{key}`{hint} (`atta config` prints every key)")]
    UnknownKey {
        /// The flag's argument.
        flag: String,
        /// The key.
        key: String,
        /// ", did you mean `section.key`?" or empty.
        hint: String,
    },
    /// The same key in two `--set` flags.
    #[error("--set {key} is given twice; put all its values in one flag: --set {key}=V1,V2,...")]
    Duplicate {
        /// The key.
        key: String,
    },
    /// A wrong type or an out-of-range value (the configuration file's message).
    #[error(transparent)]
    Config(#[from] ConfigFileError),
    /// More cells than a sweep may have.
    #[error("the --set flags span {cells} cells; a sweep may have at most {max} (each cell is a whole study)")]
    TooManyCells {
        /// Cells of the grid (saturated).
        cells: String,
        /// [`MAX_CELLS`].
        max: usize,
    },
}

/// Cells a grid may have.
pub const MAX_CELLS: usize = 10_000;

/// Every `section.key` of the configuration, in the order `atta config` prints them.
pub fn known_keys() -> Vec<String> {
    // The printed defaults: they also list the keys a resolved configuration writes only
    // when they differ from their defaults.
    let table: toml::Table = toml::from_str(crate::DEFAULT_TOML).expect("defaults parse");
    let mut keys = Vec::new();
    for (section, body) in &table {
        if let Some(t) = body.as_table() {
            keys.extend(t.keys().map(|k| format!("{section}.{k}")));
        }
    }
    keys
}

/// The closest configuration key to a misspelled `key`: by spelling, else the same key
/// name in another section (`world.grasp_reach` → `robot.grasp_reach`).
fn suggest_key(key: &str, known: &[String]) -> Option<String> {
    let refs: Vec<&str> = known.iter().map(String::as_str).collect();
    if let Some(c) = closest(key, &refs) {
        return Some(c.to_string());
    }
    let name = key.rsplit('.').next().unwrap_or(key);
    let names: Vec<&str> = known
        .iter()
        .map(|k| k.rsplit('.').next().unwrap_or(k))
        .collect();
    closest(name, &names).and_then(|n| {
        known
            .iter()
            .find(|k| k.rsplit('.').next() == Some(n))
            .cloned()
    })
}

/// One value of a key, as parsed from the flag.
#[derive(Clone, Debug, PartialEq)]
pub struct Value {
    /// The TOML value.
    pub value: toml::Value,
    /// Its text as written in a configuration file (`0.02`, `"nest"`, `[0.2, 0.4]`).
    pub text: String,
}

/// One `--set KEY=V1,V2,...` flag: a key and the values it takes.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// `section.key`.
    pub key: String,
    /// The values, in the order given (at least one, no two equal).
    pub values: Vec<Value>,
}

/// Splits at commas that are not inside brackets or quotes.
fn split_values(list: &str) -> Vec<&str> {
    let (mut depth, mut quote, mut start) = (0i32, None, 0);
    let mut out = Vec::new();
    for (i, ch) in list.char_indices() {
        match (quote, ch) {
            (Some(q), c) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(ch),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(&list[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    out.push(&list[start..]);
    out
}

/// Parses one value as TOML; a bare word (`nest`) is a string.
fn parse_value(raw: &str) -> Option<toml::Value> {
    let raw = raw.trim();
    if raw.is_empty() {
        return None;
    }
    if raw.contains(['\n', '\r']) {
        return None;
    }
    if let Ok(mut t) = toml::from_str::<toml::Table>(&format!("v = {raw}")) {
        return if t.len() == 1 { t.remove("v") } else { None };
    }
    let bare = raw
        .chars()
        .all(|c| c.is_alphanumeric() || matches!(c, '_' | '-' | '.'));
    bare.then(|| toml::Value::String(raw.to_string()))
}

impl Axis {
    /// Parses `KEY=V1,V2,...` (the argument of one `--set`), checking the key exists and
    /// each value parses; types and ranges are checked by [`Grid::setups`].
    pub fn parse(flag: &str) -> Result<Axis, OverrideError> {
        let syntax = |message: &str| OverrideError::Syntax {
            flag: flag.to_string(),
            message: message.to_string(),
        };
        let Some((key, list)) = flag.split_once('=') else {
            return Err(syntax(
                "expected KEY=V1,V2,... (e.g. robot.grasp_reach=0.01,0.02)",
            ));
        };
        let key = key.trim().to_string();
        let known = known_keys();
        if !known.contains(&key) {
            let hint = suggest_key(&key, &known)
                .map(|k| format!(", did you mean `{k}`?"))
                .unwrap_or_default();
            return Err(OverrideError::UnknownKey {
                flag: flag.to_string(),
                key,
                hint,
            });
        }
        let mut values: Vec<Value> = Vec::new();
        for raw in split_values(list) {
            let Some(value) = parse_value(raw) else {
                return Err(syntax(&format!(
                    "`{}` is not a value (write it as in a configuration file: 0.02, 7, nest, [\"nest\", \"cache\"])",
                    raw.trim()
                )));
            };
            let text = value.to_string();
            if values.iter().any(|v| v.value == value) {
                return Err(syntax(&format!("value {text} is given twice")));
            }
            values.push(Value { value, text });
        }
        Ok(Axis { key, values })
    }
}

/// One cell of a grid: a value for every axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Cell {
    /// 1-based position in the grid (the first axis varies slowest).
    pub index: usize,
    /// (key, value as written in a configuration file), one per axis.
    pub values: Vec<(String, String)>,
}

impl Cell {
    /// The `--set` flags that make this cell, for messages: `robot.v_max=0.2 …`.
    pub fn label(&self) -> String {
        self.values
            .iter()
            .map(|(k, v)| format!("{k}={v}"))
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// The cell's folder name: `NN-key=value+key=value`, with the index zero-padded to
    /// `width` digits and every character outside `[A-Za-z0-9._=+-]` of a value left out
    /// (commas inside arrays become `-`), so names are portable and sort in grid order.
    pub fn folder_name(&self, width: usize) -> String {
        let parts: Vec<String> = self
            .values
            .iter()
            .map(|(k, v)| {
                let v: String = v
                    .chars()
                    .filter_map(|c| match c {
                        ',' => Some('-'),
                        c if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') => Some(c),
                        _ => None,
                    })
                    .collect();
                let short = k.rsplit('.').next().unwrap_or(k);
                format!("{short}={v}")
            })
            .collect();
        format!("{:0width$}-{}", self.index, parts.join("+"))
    }
}

/// The grid of all combinations of the values of several `--set` flags.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// The axes, in flag order.
    pub axes: Vec<Axis>,
}

impl Grid {
    /// Parses the arguments of the `--set` flags (at least one; no key twice).
    pub fn parse(flags: &[String]) -> Result<Grid, OverrideError> {
        let mut axes: Vec<Axis> = Vec::new();
        for f in flags {
            let axis = Axis::parse(f)?;
            if axes.iter().any(|a| a.key == axis.key) {
                return Err(OverrideError::Duplicate { key: axis.key });
            }
            axes.push(axis);
        }
        let cells = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.values.len()));
        if cells.is_none_or(|n| n > MAX_CELLS) {
            return Err(OverrideError::TooManyCells {
                cells: cells.map_or_else(|| "more than 2^64".into(), |n| n.to_string()),
                max: MAX_CELLS,
            });
        }
        Ok(Grid { axes })
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.axes.iter().map(|a| a.values.len()).product()
    }

    /// Whether the grid has no cell (never after [`Grid::parse`] with a flag).
    pub fn is_empty(&self) -> bool {
        self.axes.is_empty() || self.len() == 0
    }

    /// The cells, the first axis varying slowest.
    pub fn cells(&self) -> Vec<Cell> {
        let mut cells = vec![Vec::new()];
        for axis in &self.axes {
            cells = cells
                .into_iter()
                .flat_map(|prefix: Vec<(String, String)>| {
                    axis.values.iter().map(move |v| {
                        let mut c = prefix.clone();
                        c.push((axis.key.clone(), v.text.clone()));
                        c
                    })
                })
                .collect();
        }
        cells
            .into_iter()
            .enumerate()
            .map(|(i, values)| Cell {
                index: i + 1,
                values,
            })
            .collect()
    }

    /// Digits of the largest cell index (at least 2), for folder names.
    pub fn index_width(&self) -> usize {
        self.len().to_string().len().max(2)
    }

    /// `base` with the values of `cell` applied, validated: the configuration of the
    /// cell. Errors are the configuration file's, naming the flags instead of a file.
    pub fn setup(&self, base: &Config, cell: &Cell) -> Result<Setup, OverrideError> {
        let origin = format!("--set {}", cell.label());
        let mut table = toml::Table::try_from(base).expect("config serialises");
        for (axis, (_, text)) in self.axes.iter().zip(&cell.values) {
            let value = axis
                .values
                .iter()
                .find(|v| &v.text == text)
                .expect("cell values come from the axes");
            let (section, key) = axis.key.split_once('.').expect("known keys are dotted");
            // Sections written only when not at their defaults (`[model]`) may be absent.
            table
                .entry(section)
                .or_insert_with(|| toml::Value::Table(toml::Table::new()))
                .as_table_mut()
                .expect("known sections are tables")
                .insert(key.to_string(), value.value.clone());
        }
        let config =
            Config::deserialize(toml::Value::Table(table)).map_err(|e| ConfigFileError::Parse {
                origin: origin.clone(),
                message: e.message().trim_end().replace('\n', "; "),
            })?;
        Ok(config.validate(&origin, None)?)
    }

    /// The configuration of every cell, in grid order; the first cell that is invalid
    /// is the error.
    pub fn setups(&self, base: &Config) -> Result<Vec<(Cell, Setup)>, OverrideError> {
        self.cells()
            .into_iter()
            .map(|c| self.setup(base, &c).map(|s| (c, s)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn flags(f: &[&str]) -> Vec<String> {
        f.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn known_keys_are_the_printed_defaults() {
        let keys = known_keys();
        assert!(keys.contains(&"robot.grasp_reach".to_string()));
        assert!(keys.contains(&"world.slide_accel".to_string()));
        assert!(keys.contains(&"generalist.robot_start".to_string()));
        // Every key appears in `atta config` as `key = …` in its section.
        for k in &keys {
            assert!(
                crate::config::locate_key(crate::DEFAULT_TOML, k).is_some(),
                "{k} not in the defaults"
            );
        }
    }

    #[test]
    fn misspelled_keys_name_the_closest_valid_key() {
        for (typo, want) in [
            ("robot.grasp_rech", "robot.grasp_reach"),
            ("robot.gasp_reach", "robot.grasp_reach"),
            ("world.slide_acel", "world.slide_accel"),
            ("world.grasp_reach", "robot.grasp_reach"),
            ("sensor.ir_noise_sd", "sensors.ir_noise_sd"),
        ] {
            let err = Axis::parse(&format!("{typo}=1")).unwrap_err().to_string();
            assert!(
                err.contains(&format!("unknown key `{typo}`, did you mean `{want}`?")),
                "{err}"
            );
        }
        let err = Axis::parse("nothing.like_this=1").unwrap_err().to_string();
        assert!(
            err.contains("unknown key `nothing.like_this`") && !err.contains("did you mean"),
            "{err}"
        );
    }

    #[test]
    fn serde_unknown_field_messages_get_a_hint() {
        let m = "unknown field `slide_acel`, expected one of `length`, `slide_accel`, `width`";
        assert_eq!(unknown_field_hint(m), "; did you mean `slide_accel`?");
        let m = "unknown field `zzzzzz`, expected one of `length`, `width`";
        assert_eq!(unknown_field_hint(m), "");
        assert_eq!(unknown_field_hint("invalid type"), "");
    }

    #[test]
    fn values_are_split_outside_brackets_and_quotes() {
        let a = Axis::parse(r#"generalist.robot_start=["nest", "cache"],[nest],"a,b""#);
        // `[nest]` is not TOML and not a bare word.
        assert!(a.is_err());
        let a = Axis::parse(r#"generalist.robot_start=["nest", "cache"],["cache"]"#).unwrap();
        assert_eq!(a.values.len(), 2);
        assert_eq!(a.values[0].text, r#"["nest", "cache"]"#);
        let a = Axis::parse("dropper.fitness_area=cache,nest").unwrap();
        assert_eq!(a.values[1].value, toml::Value::String("nest".into()));
        let a = Axis::parse("robot.grasp_reach=0.01, 0.02,0.05").unwrap();
        let texts: Vec<&str> = a.values.iter().map(|v| v.text.as_str()).collect();
        assert_eq!(texts, ["0.01", "0.02", "0.05"]);
    }

    #[test]
    fn bad_syntax_duplicates_and_empty_values_are_refused() {
        let err = Axis::parse("robot.grasp_reach").unwrap_err().to_string();
        assert!(err.contains("expected KEY=V1,V2"), "{err}");
        let err = Axis::parse("robot.grasp_reach=0.01,,0.02")
            .unwrap_err()
            .to_string();
        assert!(err.contains("`` is not a value"), "{err}");
        let err = Axis::parse("robot.grasp_reach=0.01,0.01")
            .unwrap_err()
            .to_string();
        assert!(err.contains("value 0.01 is given twice"), "{err}");
        let err = Grid::parse(&flags(&["robot.v_max=0.2", "robot.v_max=0.3"]))
            .unwrap_err()
            .to_string();
        assert!(err.contains("--set robot.v_max is given twice"), "{err}");
    }

    #[test]
    fn grid_cells_vary_the_first_axis_slowest() {
        let g = Grid::parse(&flags(&[
            "robot.v_max=0.2,0.3",
            "world.slide_accel=0.1,0.2,0.4",
        ]))
        .unwrap();
        assert_eq!(g.len(), 6);
        let cells = g.cells();
        assert_eq!(cells[0].label(), "robot.v_max=0.2 world.slide_accel=0.1");
        assert_eq!(cells[2].label(), "robot.v_max=0.2 world.slide_accel=0.4");
        assert_eq!(cells[3].label(), "robot.v_max=0.3 world.slide_accel=0.1");
        assert_eq!(cells[5].index, 6);
        assert_eq!(
            cells[4].folder_name(g.index_width()),
            "05-v_max=0.3+slide_accel=0.2"
        );
        let setups = g.setups(&Config::default()).unwrap();
        assert_eq!(setups[4].1.config.robot.v_max, 0.3);
        assert_eq!(setups[4].1.config.world.slide_accel, 0.2);
        // Everything else keeps the base configuration.
        let mut expect = Config::default();
        expect.robot.v_max = 0.3;
        expect.world.slide_accel = 0.2;
        assert_eq!(setups[4].1.config, expect);
    }

    #[test]
    fn folder_names_are_portable() {
        let g = Grid::parse(&flags(&[
            r#"generalist.robot_start=["nest", "cache"],source"#,
        ]))
        .unwrap();
        let names: Vec<String> = g.cells().iter().map(|c| c.folder_name(2)).collect();
        assert_eq!(
            names,
            ["01-robot_start=nest-cache", "02-robot_start=source"]
        );
    }

    #[test]
    fn bad_values_get_the_configuration_file_message_naming_the_flag() {
        let base = Config::default();
        // Wrong type: the deserialiser's message, as for a file.
        let g = Grid::parse(&flags(&["robot.grasp_reach=0.02,abc"])).unwrap();
        let err = g.setups(&base).unwrap_err().to_string();
        assert!(
            err.starts_with("--set robot.grasp_reach=\"abc\": ")
                && err.contains("invalid type: string \"abc\", expected f64"),
            "{err}"
        );
        let g = Grid::parse(&flags(&["evolution.population=10,2.5"])).unwrap();
        let err = g.setups(&base).unwrap_err().to_string();
        assert!(
            err.contains("--set evolution.population=2.5") && err.contains("invalid type"),
            "{err}"
        );
        // Out of range: the validation message, naming the key.
        let g = Grid::parse(&flags(&["evolution.mutation_prob=0.5,1.5"])).unwrap();
        let err = g.setups(&base).unwrap_err().to_string();
        assert!(
            err.contains("--set evolution.mutation_prob=1.5: evolution.mutation_prob: must be a probability in [0, 1], got 1.5"),
            "{err}"
        );
        // An integer is accepted where a float is expected, as in a file.
        let g = Grid::parse(&flags(&["robot.v_max=1"])).unwrap();
        assert_eq!(g.setups(&base).unwrap()[0].1.config.robot.v_max, 1.0);
    }
}
