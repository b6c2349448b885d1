//! Input: the whole input as a .glb (`t.png` is beside it for image URIs).
#![no_main]

use libfuzzer_sys::fuzz_target;
use vkgate_fuzz::run;

fuzz_target!(|data: &[u8]| {
    run("glb", data, &[]);
});
