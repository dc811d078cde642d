#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| snell::fuzzing::ray(data));
