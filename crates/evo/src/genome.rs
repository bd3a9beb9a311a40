//! A genome: the real-valued weights of a controller, and its text format.
//!
//! Text format (`.genome`): UTF-8, one number per line in Rust's shortest round-trip
//! decimal form, so writing and reading back gives bit-identical values. Lines starting
//! with `#` are comments (the writer puts the layout there); blank lines are ignored.

use std::fmt::Write as _;

/// Real-valued genome (controller weights).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(transparent)]
pub struct Genome(pub Vec<f64>);

/// A genome text that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GenomeError {
    /// A line is not a number.
    #[error("line {line}: `{text}` is not a number")]
    NotANumber {
        /// 1-based line number.
        line: usize,
        /// The offending text (truncated).
        text: String,
    },
    /// A value is NaN or infinite.
    #[error("line {line}: value {value} is not finite")]
    NotFinite {
        /// 1-based line number.
        line: usize,
        /// The value.
        value: f64,
    },
    /// An `arbitrated` controller was built without its subtask controllers.
    #[error("an arbitrated controller needs its subtask controllers (controller.dropper and controller.collector)")]
    NoSubtasks,
    /// A subtask controller does not fit the arbitrated controller.
    #[error("subtask controller: {0}")]
    Subtask(String),
    /// Wrong number of values.
    #[error("expected {expected} weights, found {found}")]
    WrongLength {
        /// Expected genome length.
        expected: usize,
        /// Values found.
        found: usize,
    },
}

impl Genome {
    /// Number of genes.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether the genome has no genes.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// The genome as text, with `header` lines as `#` comments.
    pub fn to_text(&self, header: &str) -> String {
        let mut s = String::with_capacity(self.0.len() * 22 + header.len() + 8);
        for line in header.lines() {
            let _ = writeln!(s, "# {line}");
        }
        for v in &self.0 {
            let _ = writeln!(s, "{v}");
        }
        s
    }

    /// Parses genome text, requiring exactly `expected` finite values.
    pub fn parse(text: &str, expected: usize) -> Result<Genome, GenomeError> {
        let mut values = Vec::with_capacity(expected);
        for (i, raw) in text.lines().enumerate() {
            let t = raw.trim();
            if t.is_empty() || t.starts_with('#') {
                continue;
            }
            let v: f64 = t.parse().map_err(|_| GenomeError::NotANumber {
                line: i + 1,
                text: t.chars().take(40).collect(),
            })?;
            if !v.is_finite() {
                return Err(GenomeError::NotFinite {
                    line: i + 1,
                    value: v,
                });
            }
            values.push(v);
        }
        if values.len() != expected {
            return Err(GenomeError::WrongLength {
                expected,
                found: values.len(),
            });
        }
        Ok(Genome(values))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn text_round_trip_is_bit_exact(v in prop::collection::vec(-1e6f64..1e6, 194)) {
            let g = Genome(v);
            let back = Genome::parse(&g.to_text("layout\nsecond line"), 194).unwrap();
            prop_assert_eq!(g.0.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
                back.0.iter().map(|x| x.to_bits()).collect::<Vec<_>>());
        }
    }

    #[test]
    fn tiny_and_huge_values_round_trip() {
        let g = Genome(vec![1e-300, -2.5e-8, 1.0 / 3.0, 123456789.125, -0.0, 5e300]);
        let back = Genome::parse(&g.to_text(""), 6).unwrap();
        assert_eq!(
            g.0.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            back.0.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
    }

    #[test]
    fn bad_texts_are_refused_with_the_line() {
        assert_eq!(
            Genome::parse("# c\n0.5\nhello\n", 2),
            Err(GenomeError::NotANumber {
                line: 3,
                text: "hello".into()
            })
        );
        assert!(matches!(
            Genome::parse("0.5\nNaN\n", 2),
            Err(GenomeError::NotFinite { line: 2, .. })
        ));
        assert!(matches!(
            Genome::parse("0.5\ninf\n", 2),
            Err(GenomeError::NotFinite { .. })
        ));
        assert_eq!(
            Genome::parse("1\n2\n3\n", 194),
            Err(GenomeError::WrongLength {
                expected: 194,
                found: 3
            })
        );
    }
}
