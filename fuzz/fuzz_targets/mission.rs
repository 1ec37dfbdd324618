#![no_main]
libfuzzer_sys::fuzz_target!(|data: &[u8]| akro_fuzz::target("mission").unwrap()(data));
