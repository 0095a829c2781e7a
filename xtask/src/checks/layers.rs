//! The core's layers point one way: a scan of every `src/` file's `crate::X` and `super::`
//! paths against the table of top-level modules in layer order (ARCHITECTURE.md, "Layers
//! of the core").
//!
//! The scan reads the source as text: comments and the contents of string and character
//! literals are blanked first (so a doc link or a message naming a higher module is not an
//! import), inline `mod name { … }` blocks are followed so `super::` resolves from the
//! module it is written in, and a path is charged to the top-level module it reaches.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The core's top-level modules, lowest layer first. A module may use modules of its own
/// row or of the rows before it, never one of a later row. `lib.rs` (the crate root) is
/// above every row. A new top-level module must be added here (the check fails on a module
/// the table does not name).
pub const CORE_LAYERS: [&[&str]; 9] = [
    // base: shared maths and filters, the plain control values, signal analysis (§6)
    &["util", "controls", "analysis"],
    // parts: the waveguide string, the bow contact, the body, the thermal contact
    &["string", "bow", "body", "thermal"],
    // the analytic playability formulas (§7) over the parts' parameters
    &["playability"],
    &["instrument"],
    &["engine"],
    &["output"],
    &["performer"],
    &["player"],
    // offline: scores, MIDI files, the renderer, the studies
    &["midi_file", "score", "render", "study"],
];

/// One import of a higher layer: where, and which modules.
#[derive(Debug, PartialEq, Eq)]
pub struct Violation {
    /// The file, as found under the scanned directory.
    pub file: PathBuf,
    /// 1-based line number.
    pub line: usize,
    /// The top-level module the file belongs to.
    pub from: String,
    /// The higher top-level module its path reaches.
    pub to: String,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}:{}: `{}` uses `{}`, a higher layer",
            self.file.display(),
            self.line,
            self.from,
            self.to
        )
    }
}

/// Fail, listing FILE:LINE of each, if a file under `src_dir` imports a module of a higher
/// layer of [`CORE_LAYERS`], or if a top-level module is missing from the table.
pub fn core_layers_point_down(src_dir: &Path) -> Result<()> {
    let violations = scan(src_dir, &CORE_LAYERS)?;
    if !violations.is_empty() {
        let list: Vec<String> = violations.iter().map(|v| v.to_string()).collect();
        bail!(
            "the core's layers point back up (ARCHITECTURE.md, \"Layers of the core\"):\n{}",
            list.join("\n")
        );
    }
    println!("checks: the core's modules import only their own or lower layers");
    Ok(())
}

/// Every import of a higher layer under `src_dir`, in file and line order. Errors on a
/// top-level module (a `src_dir/NAME.rs` or `src_dir/NAME/`) that `layers` does not name.
pub fn scan(src_dir: &Path, layers: &[&[&str]]) -> Result<Vec<Violation>> {
    let rank = |name: &str| layers.iter().position(|row| row.contains(&name));
    let mut files = Vec::new();
    collect_rs_files(src_dir, &mut files)?;
    files.sort();
    let mut violations = Vec::new();
    for file in files {
        let relative = file.strip_prefix(src_dir).expect("file under src_dir");
        let module_path = module_path(relative);
        let Some(top) = module_path.first() else {
            continue; // lib.rs or main.rs: the crate root may use every layer
        };
        let Some(top_rank) = rank(top) else {
            bail!(
                "{}: top-level module `{top}` is not in the layer table \
                 (xtask/src/checks/layers.rs)",
                file.display()
            );
        };
        let text = std::fs::read_to_string(&file).with_context(|| format!("{}", file.display()))?;
        for (line, target) in reached_modules(&blank_comments_and_literals(&text), &module_path) {
            if target == *top {
                continue;
            }
            if rank(&target).is_some_and(|r| r > top_rank) {
                violations.push(Violation {
                    file: file.clone(),
                    line,
                    from: top.clone(),
                    to: target,
                });
            }
        }
    }
    Ok(violations)
}

fn collect_rs_files(dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
    for entry in std::fs::read_dir(dir).with_context(|| format!("cannot read {}", dir.display()))? {
        let path = entry?.path();
        if path.is_dir() {
            collect_rs_files(&path, out)?;
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
    Ok(())
}

/// The module path of a file relative to `src/`: `a/b.rs` is `[a, b]`, `a.rs` is `[a]`,
/// `a/mod.rs` is `[a]`, `lib.rs` and `main.rs` are `[]`.
fn module_path(relative: &Path) -> Vec<String> {
    let mut parts: Vec<String> = relative
        .iter()
        .map(|c| c.to_string_lossy().into_owned())
        .collect();
    if let Some(last) = parts.last_mut() {
        *last = last.trim_end_matches(".rs").to_owned();
    }
    if parts.len() == 1 && (parts[0] == "lib" || parts[0] == "main") {
        parts.clear();
    }
    if parts.last().is_some_and(|p| p == "mod") {
        parts.pop();
    }
    parts
}

/// The text with every comment and the contents of every string and character literal
/// replaced by spaces; newlines are kept, so line numbers stay.
fn blank_comments_and_literals(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let next = chars.get(i + 1).copied();
        i = if c == '/' && next == Some('/') {
            blank_line_comment(&chars, i, &mut out)
        } else if c == '/' && next == Some('*') {
            blank_block_comment(&chars, i, &mut out)
        } else if c == 'r'
            && (next == Some('"') || next == Some('#'))
            && !is_ident_char(i.checked_sub(1).map(|j| chars[j]))
        {
            blank_raw_string(&chars, i, &mut out)
        } else if c == '"' {
            blank_string(&chars, i, &mut out)
        } else if c == '\'' {
            blank_char(&chars, i, &mut out)
        } else {
            out.push(c);
            i + 1
        };
    }
    out
}

/// A blank in place of `c`: newlines stay.
fn blank(c: char) -> char {
    if c == '\n' { '\n' } else { ' ' }
}

/// `// …` from `i` to the end of its line; returns the index after it.
fn blank_line_comment(chars: &[char], mut i: usize, out: &mut String) -> usize {
    while i < chars.len() && chars[i] != '\n' {
        out.push(' ');
        i += 1;
    }
    i
}

/// `/* … */` from `i`, nested; returns the index after it.
fn blank_block_comment(chars: &[char], mut i: usize, out: &mut String) -> usize {
    let mut depth = 0;
    while i < chars.len() {
        if chars[i] == '/' && chars.get(i + 1) == Some(&'*') {
            depth += 1;
            out.push_str("  ");
            i += 2;
        } else if chars[i] == '*' && chars.get(i + 1) == Some(&'/') {
            depth -= 1;
            out.push_str("  ");
            i += 2;
            if depth == 0 {
                break;
            }
        } else {
            out.push(blank(chars[i]));
            i += 1;
        }
    }
    i
}

/// A raw string `r"…"` or `r#"…"#` at `i` (or a plain `r` when no quote follows the
/// hashes); returns the index after it.
fn blank_raw_string(chars: &[char], i: usize, out: &mut String) -> usize {
    let mut j = i + 1;
    let mut hashes = 0;
    while chars.get(j) == Some(&'#') {
        hashes += 1;
        j += 1;
    }
    if chars.get(j) != Some(&'"') {
        out.push(chars[i]);
        return i + 1;
    }
    out.push('"');
    let mut i = j + 1;
    while i < chars.len() {
        let closes = chars[i] == '"' && (1..=hashes).all(|k| chars.get(i + k) == Some(&'#'));
        if closes {
            out.push('"');
            return i + 1 + hashes;
        }
        out.push(blank(chars[i]));
        i += 1;
    }
    i
}

/// A string literal `"…"` at `i`, escapes included; returns the index after it.
fn blank_string(chars: &[char], i: usize, out: &mut String) -> usize {
    out.push('"');
    let mut i = i + 1;
    while i < chars.len() && chars[i] != '"' {
        if chars[i] == '\\' && i + 1 < chars.len() {
            out.push(' ');
            out.push(blank(chars[i + 1]));
            i += 2;
        } else {
            out.push(blank(chars[i]));
            i += 1;
        }
    }
    out.push('"');
    i + 1
}

/// A character literal ('x', '\n', '\u{..}') at `i`, or a lifetime ('a) left as it is;
/// returns the index after it.
fn blank_char(chars: &[char], i: usize, out: &mut String) -> usize {
    let close = if chars.get(i + 1) == Some(&'\\') {
        (i + 2..chars.len().min(i + 12)).find(|&j| chars[j] == '\'')
    } else if chars.get(i + 2) == Some(&'\'') {
        Some(i + 2)
    } else {
        None
    };
    match close {
        Some(end) => {
            out.push('\'');
            (i + 1..end).for_each(|_| out.push(' '));
            out.push('\'');
            end + 1
        }
        None => {
            out.push(chars[i]);
            i + 1
        }
    }
}

fn is_ident_char(c: Option<char>) -> bool {
    c.is_some_and(|c| c.is_alphanumeric() || c == '_')
}

/// Every top-level module a `crate::X` or `super::…::X` path in `code` (comments and
/// literals blanked) reaches, with its 1-based line. `file_module` is the file's module
/// path; inline `mod name {` blocks deepen it while their braces are open.
fn reached_modules(code: &str, file_module: &[String]) -> Vec<(usize, String)> {
    let chars: Vec<char> = code.chars().collect();
    let mut found = Vec::new();
    let mut line = 1;
    let mut depth = 0usize;
    // (name, brace depth inside the block) of each open inline module
    let mut inline: Vec<(String, usize)> = Vec::new();
    let mut pending_mod: Option<String> = None;
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        match c {
            '\n' => line += 1,
            '{' => {
                depth += 1;
                if let Some(name) = pending_mod.take() {
                    inline.push((name, depth));
                }
            }
            '}' => {
                if inline.last().is_some_and(|(_, d)| *d == depth) {
                    inline.pop();
                }
                depth = depth.saturating_sub(1);
            }
            ';' => pending_mod = None,
            _ => {}
        }
        if !(c.is_alphabetic() || c == '_') || is_ident_char(i.checked_sub(1).map(|j| chars[j])) {
            i += 1;
            continue;
        }
        let (word, after) = ident_at(&chars, i);
        if word == "mod" {
            let (name, end) = ident_at(&chars, skip_spaces(&chars, after));
            if !name.is_empty() {
                pending_mod = Some(name);
                i = end;
                continue;
            }
        }
        if word == "crate" || word == "super" {
            let mut module: Vec<String> = file_module.to_vec();
            module.extend(inline.iter().map(|(n, _)| n.clone()));
            let (target, j) = path_target(&chars, after, word == "crate", &module);
            if let Some(t) = target {
                found.push((line, t));
            }
            i = j.max(after);
            continue;
        }
        i = after;
    }
    found
}

/// The top-level module a path reaches that starts with `crate` (`from_crate`) or `super`
/// just before `after`, in a file (or inline module) whose module path is `module`;
/// `None` when it stays inside the file's own top-level module's namespace without
/// naming one. Returns it with the index after the path's last segment read.
fn path_target(
    chars: &[char],
    after: usize,
    mut from_crate: bool,
    module: &[String],
) -> (Option<String>, usize) {
    // walk the path: crate::X… or super::super::X…
    let mut supers = usize::from(!from_crate);
    let mut j = after;
    while chars.get(j) == Some(&':') && chars.get(j + 1) == Some(&':') {
        let (next, end) = ident_at(chars, j + 2);
        j = end;
        if next == "super" && !from_crate {
            supers += 1;
            continue;
        }
        if !from_crate {
            if supers >= module.len() {
                from_crate = true;
            } else {
                // stays inside the file's own top-level module
                return (module.first().cloned(), j);
            }
        }
        if from_crate && !next.is_empty() {
            return (Some(next), j);
        }
        break;
    }
    (None, j)
}

fn ident_at(chars: &[char], start: usize) -> (String, usize) {
    let mut end = start;
    while end < chars.len() && is_ident_char(Some(chars[end])) {
        end += 1;
    }
    (chars[start..end].iter().collect(), end)
}

fn skip_spaces(chars: &[char], mut i: usize) -> usize {
    while i < chars.len() && chars[i].is_whitespace() {
        i += 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fake `src/` with files `(relative path, text)`, removed when dropped.
    struct FakeTree(PathBuf);

    impl FakeTree {
        fn new(name: &str, files: &[(&str, &str)]) -> FakeTree {
            let dir =
                std::env::temp_dir().join(format!("xtask-layers-{name}-{}", std::process::id()));
            let _ = std::fs::remove_dir_all(&dir);
            for (path, text) in files {
                let path = dir.join(path);
                std::fs::create_dir_all(path.parent().unwrap()).unwrap();
                std::fs::write(path, text).unwrap();
            }
            FakeTree(dir)
        }
    }

    impl Drop for FakeTree {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    const LAYERS: [&[&str]; 3] = [&["low", "low2"], &["mid"], &["high"]];

    #[test]
    fn an_import_of_a_higher_layer_is_reported_with_its_line() {
        let tree = FakeTree::new(
            "up",
            &[
                ("lib.rs", "pub mod low;\npub mod mid;\npub mod high;\n"),
                ("low.rs", "pub mod inner;\nuse crate::low2::X;\n"),
                ("low2.rs", "use crate::low::Y;\n"),
                ("low/inner.rs", "//! A doc.\n\nuse crate::high::Z;\n"),
                (
                    "mid.rs",
                    "use crate::low::Y;\nfn f() { crate::high::g(); }\n",
                ),
                ("high.rs", "use crate::mid::A;\nuse crate::low::inner::B;\n"),
            ],
        );
        let found = scan(&tree.0, &LAYERS).unwrap();
        let short: Vec<(String, usize, &str, &str)> = found
            .iter()
            .map(|v| {
                let file = v.file.strip_prefix(&tree.0).unwrap();
                (
                    file.display().to_string(),
                    v.line,
                    v.from.as_str(),
                    v.to.as_str(),
                )
            })
            .collect();
        assert_eq!(
            short,
            [
                ("low/inner.rs".to_owned(), 3, "low", "high"),
                ("mid.rs".to_owned(), 2, "mid", "high"),
            ]
        );
        let message = core_check_message(&found);
        assert!(
            message.contains("low/inner.rs:3: `low` uses `high`"),
            "{message}"
        );
    }

    fn core_check_message(found: &[Violation]) -> String {
        found
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn comments_literals_and_paths_inside_the_module_are_not_imports() {
        let tree = FakeTree::new(
            "quiet",
            &[
                (
                    "low.rs",
                    "//! See [`crate::high::Z`].\n\
                     /* crate::high */\n\
                     const S: &str = \"crate::high::Z\";\n\
                     const R: &str = r#\"crate::mid\"#;\n\
                     const C: char = '{';\n\
                     fn f<'a>(x: &'a str) -> &'a str { x }\n\
                     mod tests {\n    use super::*;\n    use super::super::low2::Q;\n}\n",
                ),
                ("low/a/b.rs", "use super::super::c::D;\nuse super::e::F;\n"),
                ("high.rs", "use crate::low::f;\n"),
                ("mid.rs", ""),
                ("low2.rs", ""),
            ],
        );
        assert_eq!(scan(&tree.0, &LAYERS).unwrap(), []);
    }

    #[test]
    fn super_paths_that_leave_the_top_module_are_charged_to_their_target() {
        let tree = FakeTree::new(
            "super",
            &[
                ("low/a.rs", "use super::super::high::X;\n"),
                (
                    "low.rs",
                    "mod tests {\n    mod deeper {\n        use super::super::super::mid::Y;\n    }\n}\n",
                ),
                ("mid.rs", ""),
                ("high.rs", ""),
                ("low2.rs", ""),
            ],
        );
        let found = scan(&tree.0, &LAYERS).unwrap();
        let targets: Vec<(usize, &str)> = found.iter().map(|v| (v.line, v.to.as_str())).collect();
        // files in path order: low/a.rs before low.rs
        assert_eq!(targets, [(1, "high"), (3, "mid")]);
    }

    #[test]
    fn the_core_points_one_way() {
        let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("../src");
        let found = scan(&src, &CORE_LAYERS).unwrap();
        assert!(found.is_empty(), "{}", core_check_message(&found));
    }

    #[test]
    fn a_module_missing_from_the_table_is_an_error() {
        let tree = FakeTree::new("missing", &[("low.rs", ""), ("extra.rs", "")]);
        let error = scan(&tree.0, &LAYERS).unwrap_err().to_string();
        assert!(
            error.contains("`extra` is not in the layer table"),
            "{error}"
        );
    }
}
