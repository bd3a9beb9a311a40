//! Team notation and composition: what a team name such as `G1x4` or `D2x3+C1x5` means,
//! which robots it has, in which order and where each starts (docs/model.md).
//!
//! A team is a sum of terms `<role><run>x<count>`: `G` generalist, `D` dropper, `C`
//! collector; `<run>` the evolutionary run whose final best genome the robots carry (from
//! 1; omitted for team *kinds*, where the controllers come from elsewhere), `x<count>` the
//! number of clones (omitted: one). A team written as a single generalist term without a
//! count, `G1`, is the study's generalist pair (`G1x2`). Names are normalised
//! ([`Composition::name`]): terms with the same role and run merge, generalists come first,
//! then droppers, then collectors, by run; so `C1x5+D2x3` and `D2x3+C1x5` are one team,
//! named `D2x3+C1x5`, and `D1x1+C1x1` is `D1+C1`.
//!
//! A coevolved pair is written `P<run>` (coevolution run `<run>`'s dropper and collector,
//! evolved together; [`crate::coevolution`]); `P<run>x<count>` is `count` robots, half
//! of them clones of that dropper and half of that collector (`count` even). Its robots
//! are droppers and collectors like any other and start where those do; in a name its
//! terms come after the separately evolved ones (`G1x2+P1` is named `G1x2+P1`).
//!
//! Start areas generalise the study's rule: generalists alternate nest, source, nest, …
//! (in name order), droppers start in the source, collectors in the nest. In the world the
//! robots that start in the nest come first, then those in the source, each group in name
//! order (so robot 0 of `D1+C1` is the collector, as in the study).
//!
//! Never does IO.

use sim::{Area, Role};

use crate::limits;

/// One term of a team: `count` clones of run `run`'s genome of `role`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Term {
    /// The robots' role.
    pub role: Role,
    /// The run (1-based) whose genome they carry; `None` in a team kind.
    pub run: Option<usize>,
    /// How many robots.
    pub count: usize,
    /// Whether the genome is a coevolution run's (`P` terms: a dropper term and a
    /// collector term of one run with equal counts) rather than a run evolved alone.
    pub coevolved: bool,
}

/// One robot of a team, in world order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Member {
    /// Its role.
    pub role: Role,
    /// The run (1-based) whose genome it carries; `None` in a team kind.
    pub run: Option<usize>,
    /// Where it starts.
    pub start: Area,
    /// Whether it carries a coevolution run's genome ([`Term::coevolved`]).
    pub coevolved: bool,
}

/// A team name that cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TeamError {
    /// Empty text or an empty term.
    #[error("team {text:?}: {what}")]
    Malformed {
        /// The whole team text.
        text: String,
        /// What is wrong.
        what: String,
    },
    /// A run the study does not have.
    #[error("team {team}: the study has no {role} run {run} (it has runs 1 to {runs})")]
    UnknownRun {
        /// The team.
        team: String,
        /// The role.
        role: Role,
        /// The run asked for.
        run: usize,
        /// Runs the study has of that role.
        runs: usize,
    },
    /// A coevolution run the study does not have.
    #[error("team {team}: the study has no coevolution run {run} ({}; coevolution.enabled in its configuration)", if *runs == 0 { "it has none".to_string() } else { format!("it has runs 1 to {runs}") })]
    UnknownPair {
        /// The team.
        team: String,
        /// The run asked for.
        run: usize,
        /// Coevolution runs the study has.
        runs: usize,
    },
}

/// The letter of a role in team names.
pub fn role_letter(role: Role) -> char {
    match role {
        Role::Generalist => 'G',
        Role::Dropper => 'D',
        Role::Collector => 'C',
    }
}

fn role_order(role: Role) -> u8 {
    match role {
        Role::Generalist => 0,
        Role::Dropper => 1,
        Role::Collector => 2,
    }
}

/// A team's composition, normalised (see the module documentation).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Composition {
    terms: Vec<Term>,
}

impl Composition {
    /// Parses a team name or kind (`G1`, `G1x4`, `D2x3+C1x5`, `Gx4`, `Dx3+Cx5`).
    pub fn parse(text: &str) -> Result<Composition, TeamError> {
        let bad = |what: String| TeamError::Malformed {
            text: text.to_string(),
            what,
        };
        let trimmed = text.trim();
        if trimmed.is_empty() {
            return Err(bad(
                "empty; write terms such as G1x4 or D2x3+C1x5 (role letter G, D or C, run number, xCOUNT)".into(),
            ));
        }
        let mut terms = Vec::new();
        let mut counted = Vec::new();
        for raw in trimmed.split('+') {
            let term = raw.trim();
            if term.is_empty() {
                return Err(bad(
                    "an empty term (two `+` in a row, or one at an end)".into()
                ));
            }
            let mut chars = term.chars();
            let letter = chars.next().unwrap_or(' ');
            let upper = letter.to_ascii_uppercase();
            let role = match upper {
                'G' => Role::Generalist,
                'D' => Role::Dropper,
                // A coevolved pair: split into its dropper and collector terms below.
                'C' | 'P' => Role::Collector,
                _ => {
                    return Err(bad(format!(
                        "unknown role `{letter}` in term `{term}`: a term starts with G (generalist), D (dropper), C (collector) or P (coevolved pair)"
                    )))
                }
            };
            let rest = chars.as_str();
            let (run_text, count_text) = match rest.find(['x', 'X']) {
                Some(i) => (&rest[..i], Some(&rest[i + 1..])),
                None => (rest, None),
            };
            let number = |s: &str, what: &str| -> Result<usize, TeamError> {
                if s.is_empty() || !s.bytes().all(|b| b.is_ascii_digit()) {
                    return Err(bad(format!(
                        "term `{term}`: {what} `{s}` is not a whole number (write e.g. D2x3: role D, run 2, 3 robots)"
                    )));
                }
                s.parse::<usize>()
                    .map_err(|_| bad(format!("term `{term}`: {what} `{s}` is too large")))
            };
            let run = if run_text.is_empty() {
                None
            } else {
                let r = number(run_text, "run number")?;
                if r == 0 {
                    return Err(bad(format!(
                        "term `{term}`: runs are numbered from 1, got run 0"
                    )));
                }
                Some(r)
            };
            let count = match count_text {
                None => 1,
                Some(c) => {
                    let n = number(c, "robot count")?;
                    if n == 0 {
                        return Err(bad(format!(
                            "term `{term}`: zero robots; a term has at least one (omit the term instead)"
                        )));
                    }
                    n
                }
            };
            if upper == 'P' {
                if run.is_none() {
                    return Err(bad(format!(
                        "term `{term}`: a coevolved pair needs its run number (e.g. P1)"
                    )));
                }
                let count = if count_text.is_some() { count } else { 2 };
                if count % 2 == 1 {
                    return Err(bad(format!(
                        "term `{term}`: a coevolved pair's robots come as droppers and collectors in equal numbers; give an even robot count"
                    )));
                }
                for role in [Role::Dropper, Role::Collector] {
                    counted.push(true);
                    terms.push(Term {
                        role,
                        run,
                        count: count / 2,
                        coevolved: true,
                    });
                }
                continue;
            }
            counted.push(count_text.is_some());
            terms.push(Term {
                role,
                run,
                count,
                coevolved: false,
            });
        }
        if terms.iter().any(|t| t.run.is_some()) && terms.iter().any(|t| t.run.is_none()) {
            return Err(bad(
                "give a run number in every term (a team of a study's genomes, D2x3+C1x5) or in none (a team kind, Dx3+Cx5)".into(),
            ));
        }
        // `G1` alone is the study's generalist pair.
        if terms.len() == 1 && terms[0].role == Role::Generalist && !counted[0] {
            terms[0].count = 2;
        }
        let c = Composition::from_terms(terms);
        let size = c.size();
        if size > limits::TEAM_SIZE.1 {
            return Err(bad(format!(
                "{size} robots; a team has at most {}",
                limits::TEAM_SIZE.1
            )));
        }
        Ok(c)
    }

    /// The composition of `terms`, normalised (merged, ordered).
    pub fn from_terms(terms: impl IntoIterator<Item = Term>) -> Composition {
        let mut merged: Vec<Term> = Vec::new();
        for t in terms {
            match merged
                .iter_mut()
                .find(|m| m.role == t.role && m.run == t.run && m.coevolved == t.coevolved)
            {
                Some(m) => m.count = m.count.saturating_add(t.count),
                None => merged.push(t),
            }
        }
        merged.sort_by_key(|t| (t.coevolved, role_order(t.role), t.run));
        Composition { terms: merged }
    }

    /// `n` clones of generalist run `run`.
    pub fn generalists(run: usize, n: usize) -> Composition {
        Composition::from_terms([Term {
            role: Role::Generalist,
            run: Some(run),
            count: n,
            coevolved: false,
        }])
    }

    /// `n` robots of coevolution run `run`'s pair (`n` even): `n/2` clones of its dropper
    /// and `n/2` of its collector; named `P<run>` for `n` = 2.
    pub fn coevolved(run: usize, n: usize) -> Composition {
        Composition::from_terms([Role::Dropper, Role::Collector].map(|role| Term {
            role,
            run: Some(run),
            count: n / 2,
            coevolved: true,
        }))
    }

    /// `droppers` clones of dropper run `d` with `collectors` clones of collector run `c`.
    pub fn specialists(d: usize, droppers: usize, c: usize, collectors: usize) -> Composition {
        let terms = [
            Term {
                role: Role::Dropper,
                run: Some(d),
                count: droppers,
                coevolved: false,
            },
            Term {
                role: Role::Collector,
                run: Some(c),
                count: collectors,
                coevolved: false,
            },
        ];
        Composition::from_terms(terms.into_iter().filter(|t| t.count > 0))
    }

    /// The terms, normalised.
    pub fn terms(&self) -> &[Term] {
        &self.terms
    }

    /// Robots in the team.
    pub fn size(&self) -> usize {
        self.terms.iter().map(|t| t.count).sum()
    }

    /// The normalised name: `G1` for a generalist pair, `G1x4`, `D1+C2`, `D2x3+C1x5`,
    /// `P1` for a coevolved pair, `P1x4`.
    pub fn name(&self) -> String {
        let pair = self.terms.len() == 1
            && self.terms[0].role == Role::Generalist
            && self.terms[0].count == 2;
        // A coevolved pair's two terms are named once, at its dropper term.
        let pairs = self
            .terms
            .iter()
            .filter(|t| t.coevolved && t.role == Role::Dropper)
            .map(|t| {
                let robots = 2 * t.count;
                let run = t.run.map_or(String::new(), |r| r.to_string());
                if robots == 2 {
                    format!("P{run}")
                } else {
                    format!("P{run}x{robots}")
                }
            });
        self.terms
            .iter()
            .filter(|t| !t.coevolved)
            .map(|t| {
                let mut s = role_letter(t.role).to_string();
                if let Some(r) = t.run {
                    s.push_str(&r.to_string());
                }
                if !pair && (t.count != 1 || self.single_generalist()) {
                    s.push_str(&format!("x{}", t.count));
                }
                s
            })
            .chain(pairs)
            .collect::<Vec<_>>()
            .join("+")
    }

    fn single_generalist(&self) -> bool {
        self.terms.len() == 1 && self.terms[0].role == Role::Generalist
    }

    /// The robots in world order with their start areas: nest robots first, then source
    /// robots; generalists alternate nest/source, droppers start in the source,
    /// collectors in the nest.
    pub fn members(&self) -> Vec<Member> {
        let mut nest = Vec::new();
        let mut source = Vec::new();
        let mut generalists = 0usize;
        for t in &self.terms {
            for _ in 0..t.count {
                let start = match t.role {
                    Role::Generalist => {
                        generalists += 1;
                        if generalists % 2 == 1 {
                            Area::Nest
                        } else {
                            Area::Source
                        }
                    }
                    Role::Dropper => Area::Source,
                    Role::Collector => Area::Nest,
                };
                let m = Member {
                    role: t.role,
                    run: t.run,
                    start,
                    coevolved: t.coevolved,
                };
                if start == Area::Nest {
                    nest.push(m);
                } else {
                    source.push(m);
                }
            }
        }
        nest.extend(source);
        nest
    }

    /// Robots per role: (generalists, droppers, collectors).
    pub fn counts(&self) -> (usize, usize, usize) {
        let of = |r: Role| {
            self.terms
                .iter()
                .filter(|t| t.role == r)
                .map(|t| t.count)
                .sum()
        };
        (of(Role::Generalist), of(Role::Dropper), of(Role::Collector))
    }

    /// Kind for summaries: `generalist` (only generalists), `in-order` (droppers and
    /// collectors all of one run), `combination` (droppers and collectors otherwise),
    /// `coevolved` (one coevolved pair's robots), `mixed` (anything else: generalists with
    /// specialists, one specialist role, coevolved robots with others).
    pub fn kind(&self) -> &'static str {
        let (g, d, c) = self.counts();
        let coevolved = self.terms.iter().filter(|t| t.coevolved).count();
        if coevolved > 0 {
            if coevolved == self.terms.len() && coevolved == 2 {
                "coevolved"
            } else {
                "mixed"
            }
        } else if d == 0 && c == 0 {
            "generalist"
        } else if g == 0 && d > 0 && c > 0 {
            let first = self.terms[0].run;
            if self.terms.iter().all(|t| t.run == first) {
                "in-order"
            } else {
                "combination"
            }
        } else {
            "mixed"
        }
    }

    /// Checks every run exists: `runs(term)` is the number of runs of that term's role
    /// (of coevolution runs for a coevolved term).
    pub fn check_runs(&self, runs: impl Fn(&Term) -> usize) -> Result<(), TeamError> {
        for t in &self.terms {
            let have = runs(t);
            match t.run {
                Some(r) if r <= have => {}
                Some(run) if t.coevolved => {
                    return Err(TeamError::UnknownPair {
                        team: self.name(),
                        run,
                        runs: have,
                    })
                }
                Some(run) => {
                    return Err(TeamError::UnknownRun {
                        team: self.name(),
                        role: t.role,
                        run,
                        runs: have,
                    })
                }
                None => {
                    return Err(TeamError::Malformed {
                        text: self.name(),
                        what: format!(
                        "a team of a study's genomes needs run numbers (e.g. {}1), not a team kind",
                        role_letter(t.role)
                    ),
                    })
                }
            }
        }
        Ok(())
    }
}

/// How many of a specialist team are droppers (`posteval.droppers`): a number, or half
/// the team rounded down.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Droppers {
    /// Half the team, rounded down (at least one).
    #[default]
    Half,
    /// This many.
    Count(usize),
}

impl Droppers {
    /// Droppers in a team of `size`.
    pub fn of(self, size: usize) -> usize {
        match self {
            Droppers::Half => (size / 2).max(1),
            Droppers::Count(n) => n,
        }
    }
}

impl serde::Serialize for Droppers {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Droppers::Half => s.serialize_str("half"),
            Droppers::Count(n) => s.serialize_u64(*n as u64),
        }
    }
}

impl<'de> serde::Deserialize<'de> for Droppers {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = Droppers;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("\"half\" or a whole number of droppers")
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Droppers, E> {
                if v == "half" {
                    Ok(Droppers::Half)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<Droppers, E> {
                usize::try_from(v)
                    .map(Droppers::Count)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Unsigned(v), &self))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<Droppers, E> {
                u64::try_from(v)
                    .map_err(|_| E::invalid_value(serde::de::Unexpected::Signed(v), &self))
                    .and_then(|u| self.visit_u64(u))
            }
        }
        d.deserialize_any(V)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn name(s: &str) -> String {
        Composition::parse(s).unwrap().name()
    }

    fn err(s: &str) -> String {
        Composition::parse(s).unwrap_err().to_string()
    }

    #[test]
    fn names_normalise_and_today_s_names_mean_what_they_meant() {
        assert_eq!(name("G1"), "G1");
        assert_eq!(Composition::parse("G1").unwrap().size(), 2);
        assert_eq!(name("G1x2"), "G1");
        assert_eq!(name("G1x1"), "G1x1");
        assert_eq!(Composition::parse("G1x1").unwrap().size(), 1);
        assert_eq!(name("G3x4"), "G3x4");
        assert_eq!(name("D1+C2"), "D1+C2");
        assert_eq!(name("D1x1+C2x1"), "D1+C2");
        assert_eq!(name("C1x5+D2x3"), "D2x3+C1x5");
        assert_eq!(name(" D2x3 + C1x5 "), "D2x3+C1x5");
        assert_eq!(name("D1+D1+C1x2"), "D1x2+C1x2");
        assert_eq!(name("G2+G1"), "G1+G2");
        assert_eq!(name("c1+d1"), "D1+C1");
        assert_eq!(name("Dx3+Cx5"), "Dx3+Cx5");
        assert_eq!(name("G"), "G");
        assert_eq!(Composition::parse("Gx4").unwrap().size(), 4);
        // Every normalised name parses back to itself.
        for s in [
            "G1",
            "G1x1",
            "G2x8",
            "D1+C2",
            "D2x3+C1x5",
            "G1+D1+C1",
            "Gx3",
        ] {
            assert_eq!(name(&name(s)), name(s), "{s}");
        }
    }

    #[test]
    fn bad_names_are_refused_with_what_is_wrong() {
        assert!(err("").contains("empty"), "{}", err(""));
        assert!(err("D1++C1").contains("empty term"), "{}", err("D1++C1"));
        assert!(err("D1+").contains("empty term"));
        let e = err("E1x2");
        assert!(e.contains("unknown role `E`") && e.contains("E1x2"), "{e}");
        let e = err("D1x0+C1");
        assert!(e.contains("zero robots") && e.contains("D1x0"), "{e}");
        let e = err("D0+C1");
        assert!(e.contains("numbered from 1"), "{e}");
        let e = err("D1xa");
        assert!(e.contains("robot count `a`"), "{e}");
        let e = err("D1.5");
        assert!(e.contains("run number `1.5`"), "{e}");
        let e = err("D1x");
        assert!(e.contains("robot count ``"), "{e}");
        let e = err("D1+Cx2");
        assert!(e.contains("in every term"), "{e}");
        let e = err("G1x5000");
        assert!(e.contains("5000 robots"), "{e}");
        assert!(err("G1x99999999999999999999999").contains("too large"));
    }

    #[test]
    fn unknown_runs_name_the_role_and_the_runs_there_are() {
        let c = Composition::parse("D2x3+C4x5").unwrap();
        let e = c.check_runs(|_| 3).unwrap_err().to_string();
        assert!(err("E1").contains("P (coevolved pair)"));
        assert_eq!(
            e,
            "team D2x3+C4x5: the study has no collector run 4 (it has runs 1 to 3)"
        );
        assert!(c.check_runs(|_| 4).is_ok());
        let kind = Composition::parse("Dx3+Cx5").unwrap();
        assert!(kind
            .check_runs(|_| 3)
            .unwrap_err()
            .to_string()
            .contains("needs run numbers"));
    }

    #[test]
    fn start_areas_alternate_generalists_and_put_nest_robots_first() {
        use Area::{Nest, Source};
        let starts = |s: &str| -> Vec<(Role, Area)> {
            Composition::parse(s)
                .unwrap()
                .members()
                .iter()
                .map(|m| (m.role, m.start))
                .collect()
        };
        let g = Role::Generalist;
        // Today's pairs: robot 0 in the nest, robot 1 in the source.
        assert_eq!(starts("G1"), [(g, Nest), (g, Source)]);
        assert_eq!(
            starts("D1+C1"),
            [(Role::Collector, Nest), (Role::Dropper, Source)]
        );
        assert_eq!(
            starts("G1x5"),
            [(g, Nest), (g, Nest), (g, Nest), (g, Source), (g, Source)]
        );
        let m = Composition::parse("D2x3+C1x5").unwrap().members();
        assert_eq!(m.len(), 8);
        assert!(m[..5]
            .iter()
            .all(|x| x.role == Role::Collector && x.start == Nest && x.run == Some(1)));
        assert!(m[5..]
            .iter()
            .all(|x| x.role == Role::Dropper && x.start == Source && x.run == Some(2)));
        // Alternation runs over all generalist terms in name order.
        let m = Composition::parse("G1+G2+G3").unwrap().members();
        let runs: Vec<(Option<usize>, Area)> = m.iter().map(|x| (x.run, x.start)).collect();
        assert_eq!(runs, [(Some(1), Nest), (Some(3), Nest), (Some(2), Source)]);
    }

    #[test]
    fn a_coevolved_pair_is_a_dropper_and_a_collector_of_one_coevolution_run() {
        assert_eq!(name("P1"), "P1");
        assert_eq!(name("p3x2"), "P3");
        assert_eq!(name("P2x6"), "P2x6");
        assert_eq!(name("P1+P1"), "P1x4");
        assert_eq!(name("P2+G1x2+D1+C1"), "G1x2+D1+C1+P2");
        assert_eq!(name("P2+P1"), "P1+P2");
        assert_eq!(Composition::coevolved(4, 2).name(), "P4");
        assert_eq!(Composition::coevolved(4, 6).name(), "P4x6");
        for s in ["P1", "P2x6", "G1x2+D1+C1+P2", "P1+P2"] {
            assert_eq!(name(&name(s)), name(s), "{s}");
        }
        let c = Composition::parse("P2x6").unwrap();
        assert_eq!((c.size(), c.counts()), (6, (0, 3, 3)));
        assert_eq!(c.kind(), "coevolved");
        assert_eq!(Composition::parse("P1+P2").unwrap().kind(), "mixed");
        assert_eq!(Composition::parse("D1+C1+P1").unwrap().kind(), "mixed");
        // Its robots start as the pair D1+C1's: the collector in the nest, robot 0.
        let m = Composition::parse("P3").unwrap().members();
        let got: Vec<_> = m
            .iter()
            .map(|x| (x.role, x.start, x.run, x.coevolved))
            .collect();
        assert_eq!(
            got,
            [
                (Role::Collector, Area::Nest, Some(3), true),
                (Role::Dropper, Area::Source, Some(3), true)
            ]
        );
        // The coevolved dropper is not the separately evolved one of the same run.
        let m = Composition::parse("D3+P3").unwrap().members();
        assert_eq!(m.iter().filter(|x| x.role == Role::Dropper).count(), 2);
        assert_eq!(m.iter().filter(|x| x.coevolved).count(), 2);
        // Its runs are checked against the coevolution runs.
        let e = c.check_runs(|t| if t.coevolved { 1 } else { 9 });
        assert_eq!(
            e.unwrap_err().to_string(),
            "team P2x6: the study has no coevolution run 2 (it has runs 1 to 1; coevolution.enabled in its configuration)"
        );
        let e = c.check_runs(|t| if t.coevolved { 0 } else { 9 });
        assert!(e.unwrap_err().to_string().contains("(it has none;"));
        assert!(c.check_runs(|t| if t.coevolved { 2 } else { 0 }).is_ok());
        let e = err("P");
        assert!(e.contains("needs its run number"), "{e}");
        let e = err("P1x3");
        assert!(e.contains("even robot count"), "{e}");
        let e = err("P1x0");
        assert!(e.contains("zero robots"), "{e}");
    }

    #[test]
    fn kinds_and_study_compositions() {
        let kind = |s: &str| Composition::parse(s).unwrap().kind();
        assert_eq!(kind("G3"), "generalist");
        assert_eq!(kind("G3x8"), "generalist");
        assert_eq!(kind("D2+C2"), "in-order");
        assert_eq!(kind("D2x3+C2x5"), "in-order");
        assert_eq!(kind("D12+C1"), "combination");
        assert_eq!(kind("D1x2+C12x2"), "combination");
        assert_eq!(kind("G1+D1+C1"), "mixed");
        assert_eq!(kind("D1x3"), "mixed");
        assert_eq!(Composition::generalists(2, 2).name(), "G2");
        assert_eq!(Composition::generalists(2, 4).name(), "G2x4");
        assert_eq!(Composition::specialists(1, 1, 3, 1).name(), "D1+C3");
        assert_eq!(Composition::specialists(1, 3, 1, 5).name(), "D1x3+C1x5");
        assert_eq!(Droppers::Half.of(2), 1);
        assert_eq!(Droppers::Half.of(5), 2);
        assert_eq!(Droppers::Count(3).of(8), 3);
    }
}
