#![no_main]

// The body lives in the library, where the corpus replay test runs it too.
libfuzzer_sys::fuzz_target!(|data: &[u8]| curvkit::fuzzing::pcd(data));
