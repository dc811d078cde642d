//! The bad-input corpus (tests/bad/cases.toml, docs/reliability.md): every case runs
//! the snell binary in a fresh folder holding only the case's files, and must exit
//! with its code (2 unless it says otherwise), print every piece of its message, never
//! panic, and leave the folder exactly as it was: no output, no temporary file, every
//! input unchanged.

use crate::common::snell_bin;
use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Corpus {
    /// Scene texts that cases start from, by name.
    templates: BTreeMap<String, String>,
    case: Vec<Case>,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Case {
    name: String,
    /// Arguments after `snell`; `{dir}` is the case's folder.
    args: Vec<String>,
    /// Files to create: name → text, `@name` for a template, `@hex:…` for bytes,
    /// or `{ prefix, repeat, times }` for a long file.
    #[serde(default)]
    files: BTreeMap<String, Content>,
    /// Edits of those files: [file, text, replacement]; each text must be there.
    #[serde(default)]
    replace: Vec<[String; 3]>,
    /// Symbolic links to create: link name → target.
    #[serde(default)]
    links: BTreeMap<String, String>,
    /// Every one of these must be in stderr.
    error: Vec<String>,
    #[serde(default = "two")]
    exit: i32,
}

#[derive(serde::Deserialize)]
#[serde(untagged)]
enum Content {
    Text(String),
    Repeat {
        prefix: String,
        repeat: String,
        times: usize,
    },
}

fn two() -> i32 {
    2
}

fn snapshot(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    let mut out = BTreeMap::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let e = e.unwrap();
        let name = e.file_name().to_string_lossy().into_owned();
        let meta = std::fs::symlink_metadata(e.path()).unwrap();
        let content = if meta.file_type().is_symlink() {
            format!("-> {}", std::fs::read_link(e.path()).unwrap().display()).into_bytes()
        } else if meta.is_dir() {
            b"<folder>".to_vec()
        } else {
            std::fs::read(e.path()).unwrap()
        };
        out.insert(name, content);
    }
    out
}

fn decode_hex(hex: &str) -> Vec<u8> {
    let digits: Vec<u8> = hex.bytes().filter(|b| b.is_ascii_hexdigit()).collect();
    digits
        .chunks(2)
        .map(|p| u8::from_str_radix(std::str::from_utf8(p).unwrap(), 16).unwrap())
        .collect()
}

/// Run one case; an Err says what went wrong.
fn run_case(corpus: &Corpus, case: &Case) -> Result<(), String> {
    let dir = tempfile::tempdir().unwrap();
    for (name, content) in &case.files {
        let text = match content {
            Content::Text(t) => t,
            Content::Repeat { prefix, repeat, times } => &format!("{prefix}{}", repeat.repeat(*times)),
        };
        let bytes = if let Some(hex) = text.strip_prefix("@hex:") {
            decode_hex(hex)
        } else if let Some(t) = text.strip_prefix('@') {
            corpus
                .templates
                .get(t)
                .ok_or_else(|| format!("no template {t}"))?
                .clone()
                .into_bytes()
        } else {
            text.clone().into_bytes()
        };
        let path = dir.path().join(name);
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).unwrap();
        }
        std::fs::write(path, bytes).unwrap();
    }
    for [file, from, to] in &case.replace {
        let path = dir.path().join(file);
        let text = std::fs::read_to_string(&path).unwrap();
        if !text.contains(from.as_str()) {
            return Err(format!("replace: `{from}` is not in {file}"));
        }
        std::fs::write(&path, text.replacen(from.as_str(), to, 1)).unwrap();
    }
    for (link, target) in &case.links {
        #[cfg(unix)]
        std::os::unix::fs::symlink(target, dir.path().join(link)).unwrap();
        #[cfg(not(unix))]
        return Ok(()); // links need Unix; the case is skipped
    }
    let before = snapshot(dir.path());
    let d = dir.path().to_string_lossy().into_owned();
    let args: Vec<String> = case.args.iter().map(|a| a.replace("{dir}", &d)).collect();
    let o = Command::new(snell_bin())
        .args(&args)
        .current_dir(dir.path())
        .env_remove("RUST_BACKTRACE")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    let mut problems = Vec::new();
    if o.status.code() != Some(case.exit) {
        problems.push(format!("exit {:?}, expected {}", o.status.code(), case.exit));
    }
    if stderr.contains("panicked") || stderr.contains("RUST_BACKTRACE") {
        problems.push("it panicked".into());
    }
    for piece in &case.error {
        if !stderr.contains(piece.as_str()) {
            problems.push(format!("stderr lacks `{piece}`"));
        }
    }
    let after = snapshot(dir.path());
    if after != before {
        let added: Vec<_> = after.keys().filter(|k| !before.contains_key(*k)).collect();
        let changed: Vec<_> = before.keys().filter(|k| after.get(*k) != before.get(*k)).collect();
        problems.push(format!(
            "the folder changed: new {added:?}, changed or gone {changed:?}"
        ));
    }
    if problems.is_empty() {
        Ok(())
    } else {
        Err(format!("{}\n    stderr: {}", problems.join("; "), stderr.trim()))
    }
}

#[test]
fn every_bad_input_gets_its_error_and_leaves_nothing() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad/cases.toml");
    let corpus: Corpus = match toml::from_str(&std::fs::read_to_string(&path).unwrap()) {
        Ok(c) => c,
        Err(e) => panic!("tests/bad/cases.toml: {}", e.message()),
    };
    assert!(corpus.case.len() >= 100, "the corpus has {} cases", corpus.case.len());
    let mut names = std::collections::HashSet::new();
    let failures: Vec<String> = corpus
        .case
        .iter()
        .filter_map(|c| {
            assert!(names.insert(c.name.clone()), "two cases named {}", c.name);
            assert!(!c.error.is_empty(), "{}: a case must name its error", c.name);
            run_case(&corpus, c).err().map(|e| format!("{}: {e}", c.name))
        })
        .collect();
    assert!(
        failures.is_empty(),
        "{} of {} bad-input cases fail:\n{}",
        failures.len(),
        corpus.case.len(),
        failures.join("\n")
    );
}
