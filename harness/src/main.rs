//! `vkgate`: thin entry point; see the library for the work.

/// mimalloc, not glibc's malloc: loading a manifest of hundreds of thousands
/// of fixtures is millions of small allocations, and glibc's consolidation
/// of freed chunks made it grow faster than the file (25 MB: 3.6 s with
/// glibc, 2.0 s with mimalloc; `cargo bench --bench manifest_load`). The
/// bench sets the same allocator, so it measures what this binary does.
#[global_allocator]
static GLOBAL: mimalloc::MiMalloc = mimalloc::MiMalloc;

fn main() {
    let cli = vkgate::cli::parse_or_exit(std::env::args_os());
    std::process::exit(vkgate::cli::main_with(cli));
}
