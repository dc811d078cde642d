//! The fuzzers' inputs as ordinary tests: every file of tests/fuzz/corpus/<target>/
//! (the seeds and a minimised corpus of what the fuzzers found interesting) and of
//! tests/fuzz/crashes/<target>/ (every input that once crashed snell, kept after the
//! fix) goes through the same entry point the fuzzer calls, snell::fuzzing. Any panic
//! fails the test.

use std::path::Path;

#[test]
fn every_fuzz_input_and_past_crash_runs_without_a_panic() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fuzz");
    let mut total = 0;
    for (target, run) in snell::fuzzing::TARGETS {
        let mut count = 0;
        for kind in ["corpus", "crashes"] {
            let dir = root.join(kind).join(target);
            let Ok(entries) = std::fs::read_dir(&dir) else {
                continue;
            };
            let mut files: Vec<_> = entries.map(|e| e.unwrap().path()).filter(|p| p.is_file()).collect();
            files.sort();
            for file in files {
                let data = std::fs::read(&file).unwrap();
                let outcome = std::panic::catch_unwind(|| run(&data));
                assert!(outcome.is_ok(), "{target}: {} panics", file.display());
                count += 1;
            }
        }
        assert!(count > 0, "no inputs for the {target} fuzzer");
        total += count;
    }
    eprintln!("replayed {total} fuzz inputs");
}
