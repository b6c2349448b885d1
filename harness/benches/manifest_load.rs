//! How manifest loading grows with size: generated manifests of 1 to 50 MB
//! (many fixtures, one view each, one case each), parsed and expanded as
//! `run` does, beside the TOML parser building a generic table of the same file. The bound: a 50 MB manifest loads in under 5 s.
//!
//! `cargo bench -p vkgate --bench manifest_load` prints a table; the time per
//! MB staying flat is what "linear" means. Absolute times are this machine's.

use std::time::Instant;
use vkgate::gate::suite::{LoadOptions, Suite};
/// The binary's allocator (harness/src/main.rs says why).
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn manifest(bytes: usize) -> String {
    let mut s = String::from(
        "[defaults]\nthreads = [1]\nmsaa = [1]\npasses = [\"tiled\"]\nresolutions = [\"64x64\"]\n\
         compare = { method = \"exact\" }\n",
    );
    let mut i = 0;
    while s.len() < bytes {
        s.push_str(&format!(
            "\n[[fixture]]\nname = \"fixture-{i:08}\"\nmesh = \"meshes/mesh-{i:08}.obj\"\n\
             [[fixture.view]]\nname = \"front\"\nframed = {{ yaw = 30.0, pitch = 25.0 }}\n"
        ));
        i += 1;
    }
    s
}

fn main() {
    // `cargo test --benches` runs this with `--bench` absent: stay quick.
    let full = std::env::args().any(|a| a == "--bench");
    let sizes: &[usize] = if full { &[1, 5, 10, 25, 50] } else { &[1] };
    let path = std::path::Path::new("bench.toml");
    let options = LoadOptions {
        check_meshes: false,
        ..LoadOptions::default()
    };
    println!("| manifest | fixtures | cases | TOML to a generic table | load | per MB |");
    println!("|---:|---:|---:|---:|---:|---:|");
    for &mb in sizes {
        let src = manifest(mb << 20);
        let fixtures = src.matches("[[fixture]]").count();
        let t = Instant::now();
        let table: toml::Table = src.parse().expect("generated manifest is TOML");
        let toml_s = t.elapsed().as_secs_f64();
        drop(table);
        let t = Instant::now();
        let suite = Suite::parse(&src, path, options).expect("generated manifest parses");
        let cases = suite.cases().len();
        let s = t.elapsed().as_secs_f64();
        println!(
            "| {mb} MB | {fixtures} | {cases} | {toml_s:.2} s | {s:.2} s | {:.3} s |",
            s / mb as f64
        );
    }
}
