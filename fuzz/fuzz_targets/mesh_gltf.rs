//! Input: glTF JSON bytes, optionally `\0` and the bytes of `b.bin` beside
//! it (`t.png`, a valid tiny PNG, is always there for image URIs).
#![no_main]

use libfuzzer_sys::fuzz_target;
use vkgate_fuzz::{run, split, BIN_NAME};

fuzz_target!(|data: &[u8]| {
    let (json, bin) = split(data);
    run("gltf", json, &[(BIN_NAME, bin)]);
});
