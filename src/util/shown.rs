//! User input echoed in error messages, kept short: a number with at most
//! [`MAX_SIGNIFICANT_DIGITS`] significant digits (`1e308`, not 309 digits), a text cut to
//! [`MAX_CHARS`] characters and "…". Every message that repeats a value from a score, a
//! body file, a MIDI file, a study CSV or the command line goes through these, so a fuzzed
//! or mistaken input never floods the terminal.

/// Most significant digits of an echoed number.
pub const MAX_SIGNIFICANT_DIGITS: usize = 12;

/// Most characters of an echoed text (before the "…").
pub const MAX_CHARS: usize = 60;

/// `x` for a message: its shortest form when that has at most [`MAX_SIGNIFICANT_DIGITS`]
/// significant digits and a plain-decimal exponent in −5..12, else rounded to that many
/// digits (`0.30000000000000004` → `0.3`, `1e308` → `1e308`, `5e-324` → `4.94065645841e-324`).
pub fn num(x: f64) -> String {
    if !x.is_finite() {
        return format!("{x}");
    }
    if x == 0.0 {
        return "0".to_owned();
    }
    let exp = x.abs().log10().floor() as i32;
    if (-5..12).contains(&exp) {
        let decimals = (MAX_SIGNIFICANT_DIGITS as i32 - 1 - exp).max(0) as usize;
        let s = format!("{x:.decimals$}");
        // The rounding may carry into a new digit (999999999999.5 → 1000000000000).
        if s.trim_start_matches('-')
            .split('.')
            .next()
            .map_or(0, str::len)
            <= MAX_SIGNIFICANT_DIGITS
        {
            return trim_zeros(&s).to_owned();
        }
    }
    let s = format!("{x:.prec$e}", prec = MAX_SIGNIFICANT_DIGITS - 1);
    match s.split_once('e') {
        Some((mantissa, e)) => format!("{}e{e}", trim_zeros(mantissa)),
        None => s,
    }
}

/// Trailing zeros of a decimal fraction removed (`1.500` → `1.5`, `2.000` → `2`).
fn trim_zeros(s: &str) -> &str {
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.')
    } else {
        s
    }
}

/// `s` for a message: at most [`MAX_CHARS`] characters (then "…"), control characters
/// (a newline, an escape) shown as their escapes so the message stays on its line.
pub fn text(s: &str) -> String {
    let mut out = String::new();
    for (n, c) in s.chars().enumerate() {
        if n == MAX_CHARS {
            out.push('…');
            break;
        }
        if c.is_control() {
            out.extend(c.escape_default());
        } else {
            out.push(c);
        }
    }
    out
}

/// A message from a library (TOML, serde, clap, midly) that may quote the input, with each
/// word longer than [`MAX_CHARS`] cut like [`text`] and the whole kept to 20 × that.
pub fn message(m: &str) -> String {
    let mut out = String::with_capacity(m.len().min(20 * MAX_CHARS));
    let mut word = String::new();
    let flush = |word: &mut String, out: &mut String| {
        if word.chars().count() > MAX_CHARS {
            out.push_str(&text(word));
        } else {
            out.push_str(word);
        }
        word.clear();
    };
    for c in m.chars() {
        if c.is_whitespace() {
            flush(&mut word, &mut out);
            out.push(c);
        } else {
            word.push(c);
        }
        if out.chars().count() > 20 * MAX_CHARS {
            break;
        }
    }
    flush(&mut word, &mut out);
    if out.chars().count() > 20 * MAX_CHARS {
        let cut: String = out.chars().take(20 * MAX_CHARS).collect();
        return format!("{cut}…");
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_twelve_digits() {
        assert_eq!(num(1.5), "1.5");
        assert_eq!(num(-3.0), "-3");
        assert_eq!(num(0.0), "0");
        assert_eq!(num(174.60999999999999), "174.61");
        assert_eq!(num(0.1 + 0.2), "0.3");
        assert_eq!(num(48_000.0), "48000");
        assert_eq!(num(1e308), "1e308");
        assert_eq!(num(-1.7976931348623157e308), "-1.79769313486e308");
        assert_eq!(num(5e-324), "4.94065645841e-324");
        assert_eq!(num(1e-6), "1e-6");
        assert_eq!(num(0.000_123_4), "0.0001234");
        assert_eq!(num(999_999_999_999.5), "1e12");
        assert_eq!(num(f64::NAN), "NaN");
        assert_eq!(num(f64::INFINITY), "inf");
        for x in [1e308, 5e-324, 123_456_789.123_456_79, -0.1 / 3.0, 6.02e23] {
            let shown = num(x);
            let digits = shown
                .split('e')
                .next()
                .unwrap()
                .chars()
                .filter(char::is_ascii_digit)
                .collect::<String>();
            let significant = digits.trim_start_matches('0').len();
            assert!(significant <= MAX_SIGNIFICANT_DIGITS, "{x}: {shown}");
            let back: f64 = shown.parse().unwrap();
            assert!((back / x - 1.0).abs() < 1e-11, "{x}: {shown}");
        }
    }

    #[test]
    fn texts_are_cut_and_escaped() {
        assert_eq!(text("D3"), "D3");
        let long = "x".repeat(100_000);
        let t = text(&long);
        assert_eq!(t.chars().count(), MAX_CHARS + 1);
        assert!(t.ends_with('…'));
        assert_eq!(text("a\nb\u{1b}"), "a\\nb\\u{1b}");
        // Characters, not bytes: a cut never splits one.
        assert_eq!(text(&"é".repeat(70)).chars().count(), MAX_CHARS + 1);
        let m = message(&format!("invalid value '{long}' for '--beta'"));
        assert!(
            m.starts_with("invalid value '") && m.ends_with("… for '--beta'"),
            "{m}"
        );
        assert!(m.len() < 200);
        let many = "word ".repeat(100_000);
        assert!(message(&many).chars().count() <= 20 * MAX_CHARS + 1);
    }
}
