//! `rosin attacks`: the instrument's attacks (`rosin::study::attacks`): notes played
//! through the player exactly as the plugin plays them, each measured for the latency of
//! its first slip, the time to steady Helmholtz motion, the class it ends in and its
//! sustained loudness; CSV (resumable like the other studies; `--shard K/N` computes a
//! part, which `rosin merge` joins) and PNG.

mod results;

pub use results::Results;

use crate::io::instrument::{bow_options, bow_params, friction_kind};
use crate::io::study::{
    AxisLabels, Column, Record, RunArgs, Study, StudySpec, columns, key_value, require, shard,
    usage, usage_bail,
};
use anyhow::Result;
use clap::Args;
use rosin::body::body_preset;
use rosin::string::{StringSet, string_set};
use rosin::study::attacks::{
    AttackCase, AttackConfig, AttackOutcome, AttackStudy, DEFAULT_KEYS, DEFAULT_LEAD_S,
    DEFAULT_NOTE_S, Transition,
};
use rosin::util::shown;

/// Arguments of `rosin attacks`.
#[derive(Debug, Clone, Args)]
pub struct AttacksArgs {
    /// Notes: names (C2, F#3) or MIDI numbers, comma-separated (default: 17 notes C2–D5 on
    /// all four cello strings, open and stopped).
    #[arg(long)]
    pub notes: Option<String>,
    /// Key velocities, MIDI 1–127, comma-separated.
    #[arg(long, default_value = "32,80,120")]
    pub velocities: String,
    /// Base bow positions β, comma-separated.
    #[arg(long, default_value = "0.1")]
    pub betas: String,
    /// Transitions: detached, legato, bow-change (comma-separated).
    #[arg(long, default_value = "detached,legato,bow-change")]
    pub transitions: String,
    /// Output (host) sample rate, Hz.
    #[arg(long, default_value_t = 48_000.0)]
    pub rate: f64,
    /// String set: cello, viola or violin.
    #[arg(long, default_value = "cello")]
    pub strings: String,
    /// Body preset (the plugin's default: cello).
    #[arg(long, default_value = "cello")]
    pub body: String,
    /// Measured note length, s.
    #[arg(long, default_value_t = DEFAULT_NOTE_S)]
    pub note_s: f64,
    /// Length of the note before a legato change or bow change, s.
    #[arg(long, default_value_t = DEFAULT_LEAD_S)]
    pub lead_s: f64,
    /// Friction model (the plugin's "Friction model"): friction-curve (FC-H, the
    /// default), thermal-original or thermal-enhanced (default contact, §4).
    #[arg(long, default_value = "friction-curve")]
    pub friction: String,
    /// Bow hair in the bowing direction (docs/physics.md §3.5): off, ribbon, ribbon:F,
    /// ribbon:F:X or resistive:R, as `rosin guettler --bow-hair`.
    #[arg(long, default_value = "off")]
    pub bow_hair: String,
    /// The thermal models' conduction window while sticking (§4.2): capped or growing.
    #[arg(long, default_value = "capped")]
    pub contact_memory: String,
    #[command(flatten)]
    pub run: RunArgs,
}

/// The CSV columns after the case's key.
const RESULT_COLUMNS: &str = "note,string,freq_hz,first_slip_ms,steady_ms,class,loudness_lkfs,\
peak_dbfs,first_slip_target_ms,steady_target_ms";

/// The first-slip target of the issue: within max(15 ms, 1.5 periods) of note on, ms.
pub fn first_slip_target_ms(period_ms: f64) -> f64 {
    15f64.max(1.5 * period_ms)
}

/// The steady-Helmholtz target: within max(60 ms, 4 periods) of note on, ms.
pub fn steady_target_ms(period_ms: f64) -> f64 {
    60f64.max(4.0 * period_ms)
}

/// A MIDI key from a note name or number.
fn parse_key(s: &str) -> Result<u8> {
    let s = s.trim();
    let key = match s.parse::<i64>() {
        Ok(k) => k,
        Err(_) => match rosin::score::note_name_to_midi(s) {
            Some(k) => i64::from(k),
            None => {
                usage_bail!(
                    "--notes: `{}` is neither a note name (C2, F#3) nor a MIDI number",
                    shown::text(s)
                )
            }
        },
    };
    if !(0..=127).contains(&key) {
        usage_bail!("--notes: `{}` is outside MIDI 0..=127", shown::text(s));
    }
    Ok(key as u8)
}

/// `s` as a number within `range`, or a usage error naming the option `what`.
fn number_in<T>(what: &str, s: &str, range: std::ops::RangeInclusive<T>) -> Result<T>
where
    T: std::str::FromStr + PartialOrd + std::fmt::Display,
{
    let s = s.trim();
    match s.parse::<T>() {
        Ok(v) if range.contains(&v) => Ok(v),
        _ => usage_bail!(
            "--{}: `{}` is not a number within {}..={}",
            what.trim_start_matches('-'),
            shown::text(s),
            range.start(),
            range.end()
        ),
    }
}

/// A comma-separated list of 1 to 1000 distinct values (a repeated value would be a
/// repeated case).
fn parse_list<T: PartialEq>(
    what: &str,
    s: &str,
    item: impl Fn(&str) -> Result<T>,
) -> Result<Vec<T>> {
    let words: Vec<&str> = s.split(',').filter(|x| !x.trim().is_empty()).collect();
    require(
        !words.is_empty(),
        format!("{what}: give at least one value"),
    )?;
    require(words.len() <= 1000, format!("{what}: at most 1000 values"))?;
    let v = words.iter().map(|w| item(w)).collect::<Result<Vec<T>>>()?;
    for (j, x) in v.iter().enumerate() {
        if let Some(i) = v[..j].iter().position(|y| y == x) {
            usage_bail!(
                "{what}: `{}` repeats `{}` (value {} of the list is value {}); give each once",
                shown::text(words[j].trim()),
                shown::text(words[i].trim()),
                j + 1,
                i + 1
            );
        }
    }
    Ok(v)
}

/// A checked study: the core study, its cases, the file spec and the labels of β.
pub struct Prepared {
    pub study: AttackStudy,
    pub cases: Vec<AttackCase>,
    pub spec: StudySpec,
    betas: AxisLabels,
}

/// The lists of a study, checked.
struct Lists {
    keys: Vec<u8>,
    velocities: Vec<u8>,
    betas: Vec<f64>,
    transitions: Vec<Transition>,
}

impl AttacksArgs {
    /// `--notes`, `--velocities`, `--betas` and `--transitions`.
    fn lists(&self) -> Result<Lists> {
        let keys = match &self.notes {
            Some(n) => parse_list("--notes", n, parse_key)?,
            None => DEFAULT_KEYS.to_vec(),
        };
        let velocities = parse_list("--velocities", &self.velocities, |s| {
            number_in("--velocities", s, 1u8..=127)
        })?;
        let betas = parse_list("--betas", &self.betas, |s| {
            number_in("--betas", s, 0.02..=0.3)
        })?;
        let transitions = parse_list("--transitions", &self.transitions, |s| {
            Transition::by_name(s.trim()).ok_or_else(|| {
                crate::io::study::UsageError(format!(
                    "--transitions: `{}` unknown; valid: detached, legato, bow-change",
                    shown::text(s.trim())
                ))
                .into()
            })
        })?;
        Ok(Lists {
            keys,
            velocities,
            betas,
            transitions,
        })
    }

    /// Check everything and build the study (the player's finger correction is calibrated
    /// here, once).
    pub fn prepare(&self) -> Result<Prepared> {
        let lists = self.lists()?;
        let Some(set) = string_set(&self.strings) else {
            usage_bail!(
                "--strings `{}`: unknown; valid: cello, viola, violin",
                shown::text(&self.strings)
            );
        };
        let Some(body) = body_preset(&self.body) else {
            usage_bail!(
                "--body `{}`: unknown; valid: rigid, wolf, wolf-mild, cello",
                shown::text(&self.body)
            );
        };
        let kind = friction_kind(&self.friction)?;
        let (hair, memory) = bow_options(&self.bow_hair, &self.contact_memory)?;
        let mut config = AttackConfig::new(self.rate);
        config.player.engine.friction.kind = kind;
        config.player.engine.friction.hair = hair;
        config.player.engine.friction.memory = memory;
        config.player.engine.string_set = set;
        config.player.engine.body_modes = body.modes.to_vec();
        config.player.output.body_modes = body.modes.to_vec();
        config.note_s = self.note_s;
        config.lead_s = self.lead_s;
        // The loudness window: the last 0.4 s, or the note's second half when shorter.
        config.loudness_window_s = config.loudness_window_s.min(0.5 * self.note_s);
        config.check().map_err(usage)?;
        let vel01: Vec<f64> = lists
            .velocities
            .iter()
            .map(|&v| f64::from(v) / 127.0)
            .collect();
        let cases = AttackStudy::grid(&lists.keys, &vel01, &lists.betas, &lists.transitions);
        require(cases.len() <= 100_000, "at most 100 000 cases")?;
        let study = AttackStudy::new(config).map_err(usage)?;
        let betas = AxisLabels::new(&lists.betas);
        let spec = StudySpec::new(
            "attacks",
            self.params(&lists, set),
            &format!("transition,key,velocity,beta,{RESULT_COLUMNS}"),
            result_columns(set),
            4,
            cases.iter().map(|c| case_key(&betas, c)).collect(),
        );
        Ok(Prepared {
            study,
            cases,
            spec,
            betas,
        })
    }

    /// The study's parameters (the metadata).
    fn params(&self, lists: &Lists, set: &StringSet) -> Vec<(String, String)> {
        let Lists {
            keys,
            velocities,
            betas,
            transitions,
        } = lists;
        let join = |v: Vec<String>| v.join(",");
        let mut params = vec![
            (
                "notes".to_owned(),
                join(keys.iter().map(|k| k.to_string()).collect()),
            ),
            (
                "velocities".to_owned(),
                join(velocities.iter().map(|v| v.to_string()).collect()),
            ),
            (
                "betas".to_owned(),
                join(betas.iter().map(|&b| key_value(b)).collect()),
            ),
            (
                "transitions".to_owned(),
                join(transitions.iter().map(|t| t.name().to_owned()).collect()),
            ),
            ("strings".to_owned(), set.name.to_owned()),
            ("body".to_owned(), self.body.to_ascii_lowercase()),
            ("rate".to_owned(), key_value(self.rate)),
            ("note-s".to_owned(), key_value(self.note_s)),
            ("lead-s".to_owned(), key_value(self.lead_s)),
        ];
        // As the bow options: in the parameters only when not the default.
        if !self.friction.eq_ignore_ascii_case("friction-curve") {
            params.push(("friction".to_owned(), self.friction.to_ascii_lowercase()));
        }
        params.extend(bow_params(&self.bow_hair, &self.contact_memory));
        params
    }
}

/// What the columns after the key hold (the string empty when the note is on none).
fn result_columns(set: &StringSet) -> Vec<Column> {
    columns(
        4,
        &[
            Column::NoteName,
            Column::OptionalOneOf(set.strings.iter().map(|s| s.name).collect()),
            Column::Number,
            Column::OptionalNumber,
            Column::OptionalNumber,
            Column::Class,
            Column::Number,
            Column::Number,
            Column::Number,
            Column::Number,
        ],
    )
}

/// The key fields of a case (velocity as MIDI 1–127).
fn key_fields(betas: &AxisLabels, c: &AttackCase) -> Vec<String> {
    vec![
        c.transition.name().to_owned(),
        c.key.to_string(),
        (c.velocity * 127.0).round().to_string(),
        betas.get(c.beta),
    ]
}

/// The key columns of a case.
fn case_key(betas: &AxisLabels, c: &AttackCase) -> String {
    key_fields(betas, c).join(",")
}

/// A MIDI key's name, sharps (C#3).
fn key_name(key: u8) -> String {
    const NAMES: [&str; 12] = [
        "C", "C#", "D", "D#", "E", "F", "F#", "G", "G#", "A", "A#", "B",
    ];
    format!(
        "{}{}",
        NAMES[usize::from(key % 12)],
        i32::from(key) / 12 - 1
    )
}

/// One CSV row; empty fields: no string, no first slip, never steady.
fn row(betas: &AxisLabels, c: &AttackCase, o: &AttackOutcome, strings: &[&str]) -> Record {
    let ms = |t: Option<f64>| t.map(|t| format!("{t:.2}")).unwrap_or_default();
    let p = o.period_ms();
    let mut r = key_fields(betas, c);
    r.extend([
        key_name(c.key),
        o.string.map(|i| strings[i]).unwrap_or_default().to_owned(),
        format!("{:.3}", o.freq_hz),
        ms(o.first_slip_ms),
        ms(o.steady_ms),
        o.class.name().to_owned(),
        format!("{:.2}", o.loudness_lkfs),
        format!("{:.2}", o.peak_dbfs),
        format!("{:.2}", first_slip_target_ms(p)),
        format!("{:.2}", steady_target_ms(p)),
    ]);
    r
}

impl Study for Prepared {
    type Cell = AttackCase;
    type Outcome = AttackOutcome;
    fn spec(&self) -> &StudySpec {
        &self.spec
    }
    fn cells(&self) -> &[AttackCase] {
        &self.cases
    }
    fn run_cell(&self, case: &AttackCase) -> AttackOutcome {
        self.study.run_case(case)
    }
    fn key(&self, case: &AttackCase) -> String {
        case_key(&self.betas, case)
    }
    fn row(&self, case: &AttackCase, outcome: &AttackOutcome) -> Record {
        let strings: Vec<&str> = self
            .study
            .config()
            .player
            .engine
            .string_set
            .strings
            .iter()
            .map(|s| s.name)
            .collect();
        row(&self.betas, case, outcome, &strings)
    }
}

/// Run `rosin attacks`.
pub fn run(args: &AttacksArgs) -> Result<()> {
    crate::io::output::check_csv_plot(&[], &args.run.csv, args.run.plot.as_deref())?;
    let p = args.prepare()?;
    let rows = crate::io::study::compute(&p, shard(&args.run)?, args.run.threads, &args.run.csv)?;
    let results = Results::from_rows(&rows)?;
    for line in results.summary() {
        println!("{line}");
    }
    println!(
        "{} cases of {} in `{}`",
        rows.len(),
        p.cases.len(),
        args.run.csv.display()
    );
    if let Some(plot) = &args.run.plot {
        results.plot(plot)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_and_targets() {
        assert_eq!(parse_key("C2").unwrap(), 36);
        assert_eq!(parse_key(" 74 ").unwrap(), 74);
        assert!(parse_key("H9").is_err() && parse_key("128").is_err());
        assert_eq!(key_name(61), "C#4");
        assert_eq!(first_slip_target_ms(5.0), 15.0);
        assert_eq!(first_slip_target_ms(15.3), 1.5 * 15.3);
        assert_eq!(steady_target_ms(15.3), 61.2);
    }
}
