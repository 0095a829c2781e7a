//! The note limit, checked on the text before the TOML parser builds anything for it
//! (a score of a million notes would otherwise take gigabytes to be rejected).

use super::locate::Ctx;
use super::{MAX_NOTES, ScoreError};

/// Refuse text that may hold more than [`MAX_NOTES`] notes: an upper bound on the notes
/// is counted line by line without parsing, every `[[notes]]` header plus every `{` (the
/// start of an inline table, the other way to write a note). The error names the line
/// where the count passes the limit.
pub(super) fn check_note_count(cx: &Ctx<'_>) -> Result<(), ScoreError> {
    let mut count = 0usize;
    let mut offset = 0;
    for line in cx.text.split_inclusive('\n') {
        // Braces in comments and strings count too: an upper bound.
        count += line.matches('{').count();
        if is_notes_header(line.split('#').next().unwrap_or("")) {
            count += 1;
        }
        if count > MAX_NOTES {
            return Err(cx.err(
                Some(offset..offset + line.len()),
                "notes",
                format!(
                    "more than {MAX_NOTES} notes (`[[notes]]` tables and inline tables \
                     counted): a score holds at most {MAX_NOTES}"
                ),
            ));
        }
        offset += line.len();
    }
    Ok(())
}

/// `[[notes]]` (spaces allowed inside the brackets and around the name, the name bare or
/// quoted).
fn is_notes_header(code: &str) -> bool {
    code.trim()
        .strip_prefix("[[")
        .and_then(|r| r.strip_suffix("]]"))
        .is_some_and(|name| matches!(name.trim(), "notes" | "\"notes\"" | "'notes'"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    fn count_ok(text: &str) -> Result<(), ScoreError> {
        check_note_count(&Ctx {
            text,
            path: Path::new("s.toml"),
        })
    }

    #[test]
    fn headers_and_inline_tables_count_to_the_limit() {
        assert!(is_notes_header("  [[ notes ]]  \n"));
        assert!(is_notes_header("[[\"notes\"]]"));
        assert!(!is_notes_header("[[notes.x]]") && !is_notes_header("bow_force_n = [[0, 1]]"));
        let note = "[[notes]] # a comment\npitch = \"F#3\"\n";
        assert!(count_ok(&note.repeat(MAX_NOTES)).is_ok());
        let e = count_ok(&note.repeat(MAX_NOTES + 1)).unwrap_err();
        assert_eq!(e.line, Some(2 * MAX_NOTES + 1), "{e}");
        assert_eq!(e.key.as_deref(), Some("notes"));
        let inline = format!(
            "notes = [\n{}]\n",
            "{ start_s = 0 },\n".repeat(MAX_NOTES + 1)
        );
        assert!(count_ok(&inline).is_err());
    }
}
