//! The trajectory files of a replay: `PAGE.csv` (a row per robot and frame: pose,
//! readings, motor outputs) and `PAGE.objects.csv` (a row per object whenever it changes),
//! written frame by frame.
//!
//! They hold the recording as recorded, never a rounded or derived value the page would
//! not rebuild.

use std::io::Write;
use std::path::{Path, PathBuf};

use sim::{Role, N_INPUTS};

use super::recording::{Frame, Recording};

/// Column names of the 21 inputs in the trajectory CSV, in input order (the names of
/// the Python observation, `atta.OBSERVATION_NAMES`).
pub const INPUT_COLUMNS: [&str; N_INPUTS] = [
    "ir_1",
    "ir_2",
    "ir_3",
    "ir_4",
    "ir_5",
    "ir_6",
    "ir_7",
    "lidar_front",
    "lidar_front_left",
    "lidar_left",
    "lidar_back_left",
    "lidar_back",
    "lidar_back_right",
    "lidar_right",
    "lidar_front_right",
    "ground_front_left",
    "ground_front_right",
    "ground_side_left",
    "ground_side_right",
    "light_direction",
    "carrying",
];

/// Columns of the trajectory CSV before the inputs.
pub(super) const ROBOT_COLUMNS: [&str; 9] = [
    "time_s",
    "robot",
    "role",
    "x_m",
    "y_m",
    "theta_rad",
    "v_m_s",
    "omega_rad_s",
    "held_object",
];

/// Columns of the objects CSV.
pub const OBJECT_COLUMNS: [&str; 5] = ["time_s", "object", "x_m", "y_m", "held_by"];

/// Writes `v` (Rust's shortest round-trip decimal form) as the next field of `out`.
pub(super) fn field<W: Write>(
    out: &mut csv::Writer<W>,
    buf: &mut String,
    v: impl std::fmt::Display,
) -> csv::Result<()> {
    use std::fmt::Write;
    buf.clear();
    write!(buf, "{v}").expect("writing to a string");
    out.write_field(buf.as_bytes())
}

/// The robots' trajectory CSV, written frame by frame.
pub(super) struct RobotRows<W: Write> {
    out: csv::Writer<W>,
    buf: String,
}

impl<W: Write> RobotRows<W> {
    pub(super) fn start(w: W) -> csv::Result<Self> {
        let mut out = csv::Writer::from_writer(w);
        let header = ROBOT_COLUMNS
            .iter()
            .chain(&INPUT_COLUMNS)
            .chain(&["y1", "y2"]);
        out.write_record(header)?;
        Ok(RobotRows {
            out,
            buf: String::new(),
        })
    }

    pub(super) fn frame(&mut self, roles: &[Role], f: &Frame) -> csv::Result<()> {
        let (out, buf) = (&mut self.out, &mut self.buf);
        for (i, &(x, y, th, held)) in f.robots.iter().enumerate() {
            field(out, buf, f.t)?;
            field(out, buf, i)?;
            field(out, buf, roles[i])?;
            for v in [x, y, th, f.speeds[i][0], f.speeds[i][1]] {
                field(out, buf, v)?;
            }
            field(out, buf, held)?;
            match (f.sensors.get(i), f.motors.get(i)) {
                (Some(s), Some(m)) => {
                    for &v in s.iter().chain(m) {
                        field(out, buf, v)?;
                    }
                }
                _ => {
                    for _ in 0..N_INPUTS + 2 {
                        out.write_field([])?;
                    }
                }
            }
            out.write_record(None::<&[u8]>)?;
        }
        Ok(())
    }

    pub(super) fn finish(self) -> std::io::Result<W> {
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

/// Writes the robots' trajectory CSV of `rec` to `w`, row by row: one row per (time,
/// robot) with the pose, speeds, held object, the 21 inputs it acted on and the motor
/// outputs its network computed from them (both empty in the last frame, after which no
/// step follows).
pub fn write_trajectory_csv<W: Write>(rec: &Recording, w: W) -> csv::Result<()> {
    let mut rows = RobotRows::start(w)?;
    for f in &rec.frames {
        rows.frame(&rec.roles, f)?;
    }
    rows.finish()?;
    Ok(())
}

/// The objects CSV, written frame by frame: a row for an object when it differs from its
/// previous row.
pub(super) struct ObjectRows<W: Write> {
    out: csv::Writer<W>,
    buf: String,
    /// Each object's last row: x, y, holder.
    last: Vec<Option<(f64, f64, i64)>>,
    held_by: Vec<i64>,
}

impl<W: Write> ObjectRows<W> {
    pub(super) fn start(w: W) -> csv::Result<Self> {
        let mut out = csv::Writer::from_writer(w);
        out.write_record(OBJECT_COLUMNS)?;
        Ok(ObjectRows {
            out,
            buf: String::new(),
            last: Vec::new(),
            held_by: Vec::new(),
        })
    }

    pub(super) fn frame(&mut self, f: &Frame) -> csv::Result<()> {
        let m = f.objects.len();
        self.last.resize(m, None);
        self.held_by.clear();
        self.held_by.resize(m, -1);
        for (i, r) in f.robots.iter().enumerate() {
            if let Some(h) = usize::try_from(r.3)
                .ok()
                .and_then(|k| self.held_by.get_mut(k))
            {
                *h = i as i64;
            }
        }
        let (out, buf) = (&mut self.out, &mut self.buf);
        for (j, &(x, y)) in f.objects.iter().enumerate() {
            let now = (x, y, self.held_by[j]);
            if self.last[j] == Some(now) {
                continue;
            }
            self.last[j] = Some(now);
            field(out, buf, f.t)?;
            field(out, buf, j)?;
            field(out, buf, x)?;
            field(out, buf, y)?;
            field(out, buf, now.2)?;
            out.write_record(None::<&[u8]>)?;
        }
        Ok(())
    }

    pub(super) fn finish(self) -> std::io::Result<W> {
        self.out.into_inner().map_err(|e| e.into_error())
    }
}

/// Writes the objects CSV of `rec` to `w`, row by row: every object at the start, then a
/// row for an object at each time its position or holder differs from its previous row
/// (objects that lie still cost nothing).
pub fn write_objects_csv<W: Write>(rec: &Recording, w: W) -> csv::Result<()> {
    let mut rows = ObjectRows::start(w)?;
    for f in &rec.frames {
        rows.frame(f)?;
    }
    rows.finish()?;
    Ok(())
}

/// The trajectory files written next to page `html_path`: `PAGE.csv` (robots) and
/// `PAGE.objects.csv` (objects).
pub fn trajectory_paths(html_path: &Path) -> [PathBuf; 2] {
    [
        html_path.with_extension("csv"),
        html_path.with_extension("objects.csv"),
    ]
}
