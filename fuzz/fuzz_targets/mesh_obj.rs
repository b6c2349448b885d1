//! Input: OBJ bytes, optionally `\0` and the bytes of `m.mtl` beside it
//! (`t.png`, a valid tiny PNG, is always there for `map_Kd`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use vkgate_fuzz::{run, split, MTL_NAME};

fuzz_target!(|data: &[u8]| {
    let (obj, mtl) = split(data);
    run("obj", obj, &[(MTL_NAME, mtl)]);
});
