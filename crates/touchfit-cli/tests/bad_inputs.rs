//! The bad-input corpus of issue 18: every case in tests/bad/MANIFEST, and variants of
//! tasks/cradle.toml generated here, run through the `touchfit` binary. Each must end
//! within a time bound with a non-zero exit, no panic, and one line on stderr that names
//! the bad file and says what is wrong.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Longest a rejected input may take (debug build, shared machine). Every case here is
/// refused while reading its input, in milliseconds; the bound catches the hangs and the
/// runaway allocations of the issue (which ran for minutes or never ended).
const TIME_BOUND: Duration = Duration::from_secs(20);

fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh folder of the test `tag` (the tests of this file run at once).
fn scratch(tag: &str) -> PathBuf {
    let dir =
        std::env::temp_dir().join(format!("touchfit-bad-inputs-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// One invocation and what it must say.
#[derive(Debug, Clone)]
struct Case {
    name: String,
    /// Must appear in the error (case-insensitive).
    word: String,
    args: Vec<String>,
    /// File names the error must contain.
    files: Vec<String>,
}

/// What a case did wrong, if anything.
fn check(case: &Case, index: usize, scratch: &Path) -> Option<String> {
    let out = scratch.join(format!("out-{index}"));
    let stderr_path = scratch.join(format!("stderr-{index}"));
    let args: Vec<String> = case
        .args
        .iter()
        .map(|a| a.replace("{out}", out.to_str().unwrap()))
        .collect();
    let mut child = Command::new(env!("CARGO_BIN_EXE_touchfit"))
        .args(&args)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&stderr_path).unwrap())
        .spawn()
        .expect("the binary starts");
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().unwrap() {
            break status;
        }
        if start.elapsed() > TIME_BOUND {
            // Kill our own child by its handle, then report.
            let _ = child.kill();
            let _ = child.wait();
            return Some(format!("did not finish within {TIME_BOUND:?}"));
        }
        std::thread::sleep(Duration::from_millis(5));
    };
    let err = std::fs::read_to_string(&stderr_path).unwrap_or_default();
    let lines: Vec<&str> = err.lines().filter(|l| !l.trim().is_empty()).collect();
    let lower = err.to_lowercase();
    if status.success() {
        return Some("exit 0 (accepted)".into());
    }
    if lower.contains("panicked") {
        return Some(format!("panicked: {err}"));
    }
    if lines.len() != 1 {
        return Some(format!("{} lines on stderr: {err}", lines.len()));
    }
    if !lower.contains(&case.word.to_lowercase()) {
        return Some(format!("error lacks `{}`: {err}", case.word));
    }
    if let Some(f) = case.files.iter().find(|f| !err.contains(f.as_str())) {
        return Some(format!("error does not name the file {f}: {err}"));
    }
    None
}

/// Runs every case on a few threads with its outputs in `dir`, then removes `dir`;
/// panics listing every failure.
fn run_all(cases: &[Case], dir: PathBuf) {
    let workers = 4;
    let failures: Vec<String> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..workers)
            .map(|w| {
                let dir = &dir;
                s.spawn(move || {
                    cases
                        .iter()
                        .enumerate()
                        .skip(w)
                        .step_by(workers)
                        .filter_map(|(i, c)| {
                            check(c, i, dir).map(|why| format!("{} ({:?}): {why}", c.name, c.args))
                        })
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap())
            .collect()
    });
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        failures.is_empty(),
        "{} of {} cases failed:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
}

/// The cases of tests/bad/MANIFEST and of tests/bad/MANIFEST.gen (written by
/// tests/bad/make_more.py, its files in tests/bad/gen/).
fn manifest_cases() -> Vec<Case> {
    let bad = repo().join("tests/bad");
    let tasks = repo().join("tasks");
    let mut text = std::fs::read_to_string(bad.join("MANIFEST")).expect("tests/bad/MANIFEST");
    text.push_str(
        &std::fs::read_to_string(bad.join("MANIFEST.gen")).expect("tests/bad/MANIFEST.gen"),
    );
    text.lines()
        .filter(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .map(|l| {
            let parts: Vec<&str> = l.split('|').map(str::trim).collect();
            assert_eq!(parts.len(), 3, "MANIFEST line `{l}`");
            let raw: Vec<&str> = parts[2].split_whitespace().collect();
            let files = raw
                .iter()
                .filter_map(|a| a.strip_prefix("{bad}/"))
                .map(|f| {
                    // Only the cases about a missing file name one that is not there.
                    assert!(
                        bad.join(f).exists() || f.contains("no_such") || f.contains("nonexistent"),
                        "{}: no file tests/bad/{f}",
                        parts[0]
                    );
                    f.to_string()
                })
                .collect();
            let args = raw
                .iter()
                .map(|a| {
                    a.replace("{bad}", bad.to_str().unwrap())
                        .replace("{tasks}", tasks.to_str().unwrap())
                })
                .collect();
            Case {
                name: parts[0].to_string(),
                word: parts[1].to_string(),
                args,
                files,
            }
        })
        .collect()
}

/// The key a line of TOML sets (`key = ...`), if any.
fn line_key(line: &str) -> Option<&str> {
    let (k, _) = line.split_once('=')?;
    let k = k.trim();
    (!k.is_empty() && k.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')).then_some(k)
}

/// The code part of a line: up to a `#` outside a string.
fn code_part(line: &str) -> &str {
    let mut in_str = false;
    for (i, c) in line.char_indices() {
        match c {
            '"' => in_str = !in_str,
            '#' if !in_str => return &line[..i],
            _ => {}
        }
    }
    line
}

/// Byte ranges of the number literals in the code part of a line (outside strings).
fn numbers(code: &str) -> Vec<(usize, usize)> {
    let b = code.as_bytes();
    let mut out = Vec::new();
    let mut in_str = false;
    let mut i = 0;
    while i < b.len() {
        let c = b[i] as char;
        if c == '"' {
            in_str = !in_str;
            i += 1;
            continue;
        }
        let starts = !in_str
            && (c.is_ascii_digit() || c == '-')
            && (i == 0 || !(b[i - 1] as char).is_ascii_alphanumeric() && b[i - 1] != b'_');
        if starts {
            let mut j = i + 1;
            while j < b.len() && matches!(b[j] as char, '0'..='9' | '.' | 'e' | 'E' | '+' | '-') {
                j += 1;
            }
            if code[i..j].parse::<f64>().is_ok() {
                out.push((i, j));
            }
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

/// Variants of the cradle task, each with one thing wrong, and the word its error must
/// contain (the key of the edited line, or the unknown key).
fn cradle_variants() -> Vec<(String, String, String)> {
    let base = std::fs::read_to_string(repo().join("tasks/cradle.toml")).unwrap();
    let lines: Vec<&str> = base.lines().collect();
    let with_line = |k: usize, new: String| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        l[k] = new;
        l.join("\n") + "\n"
    };
    let mut out = Vec::new();
    for (k, line) in lines.iter().enumerate() {
        let code = code_part(line);
        let Some(key) = line_key(code) else {
            // A section header: an unknown key right below it.
            if code.trim_start().starts_with('[') {
                let text = with_line(k, format!("{line}\nbogus_key = 1"));
                out.push((format!("unknown-key-{k}"), text, "bogus_key".into()));
            }
            continue;
        };
        // Scale-free vectors: a huge entry may still give a valid direction.
        let scale_free = matches!(key, "direction" | "normal")
            || code.contains("normal =")
            || code.contains("direction =");
        for (n, (a, b)) in numbers(code).into_iter().enumerate() {
            let mut values = vec!["nan", "inf", "-inf"];
            if !scale_free {
                values.extend(["1e308", "-1e308"]);
            }
            for v in values {
                let text = with_line(k, format!("{}{v}{}", &line[..a], &line[b..]));
                out.push((format!("number-{k}-{n}-{v}"), text, key.to_string()));
            }
        }
        // Every list one entry short and one long.
        let mut from = 0;
        while let Some(open) = code[from..].find('[').map(|i| i + from) {
            let Some(close) = code[open..].find(']').map(|i| i + open) else {
                break;
            };
            let inner = &code[open + 1..close];
            if !inner.contains('[') && inner.contains(',') {
                let last_comma = inner.rfind(',').unwrap();
                let short = format!(
                    "{}{}{}",
                    &line[..open + 1],
                    &inner[..last_comma],
                    &line[close..]
                );
                let long = format!("{}{inner}, 0.0{}", &line[..open + 1], &line[close..]);
                out.push((
                    format!("short-list-{k}-{open}"),
                    with_line(k, short),
                    key.into(),
                ));
                out.push((
                    format!("long-list-{k}-{open}"),
                    with_line(k, long),
                    key.into(),
                ));
            }
            from = close + 1;
        }
        // An unknown key in every inline table.
        let mut from = 0;
        while let Some(open) = code[from..].find("{ ").map(|i| i + from) {
            let text = with_line(
                k,
                format!("{}{{ bogus_key = 1, {}", &line[..open], &line[open + 2..]),
            );
            out.push((
                format!("unknown-inline-key-{k}-{open}"),
                text,
                "bogus_key".into(),
            ));
            from = open + 2;
        }
    }
    out.insert(
        0,
        (
            "unknown-top-level-key".into(),
            format!("bogus_key = 1\n{base}"),
            "bogus_key".into(),
        ),
    );
    out
}

#[test]
fn every_corpus_case_is_a_named_error_within_bounds() {
    let cases = manifest_cases();
    assert!(cases.len() >= 300, "{} cases", cases.len());
    let mut names: Vec<&str> = cases.iter().map(|c| c.name.as_str()).collect();
    names.sort_unstable();
    let before = names.len();
    names.dedup();
    assert_eq!(names.len(), before, "two cases share a name");
    run_all(&cases, scratch("manifest"));
}

#[test]
fn every_generated_cradle_variant_is_a_named_error_within_bounds() {
    // The base must load, or every variant would fail for the same reason.
    for entry in std::fs::read_dir(repo().join("tasks")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|e| e == "toml") {
            touchfit::task::LoadedTask::from_file(&p)
                .unwrap_or_else(|e| panic!("{} must load: {e}", p.display()));
        }
    }
    let dir = scratch("variants");
    let variants = cradle_variants();
    assert!(variants.len() >= 300, "{} variants", variants.len());
    eprintln!("{} generated variants of tasks/cradle.toml", variants.len());
    let cases: Vec<Case> = variants
        .into_iter()
        .map(|(name, text, word)| {
            let file = format!("{name}.toml");
            std::fs::write(dir.join(&file), text).unwrap();
            Case {
                name,
                word,
                args: vec![
                    "run".into(),
                    dir.join(&file).to_str().unwrap().into(),
                    "--out".into(),
                    "{out}".into(),
                ],
                files: vec![file],
            }
        })
        .collect();
    run_all(&cases, dir);
}
