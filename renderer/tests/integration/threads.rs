//! Thread-count invariance: the picture must not depend on how many threads
//! record the draws, and the frame timings must show that the threads really
//! did the recording: the draws split into contiguous, ordered pieces (one
//! span each), recorded by every one of the N threads (scoped threads, the
//! floor) or by at most N (the pool, whose late threads are not waited
//! for), each thread on its own OS thread with its own pool.

use crate::common::{assert_no_validation_errors, diff, load_scene, renderer};
use std::collections::{BTreeMap, BTreeSet};
use vkgate_renderer::{
    Camera, DeviceChoice, DeviceOptions, Fault, PassKind, Recorder, RenderConfig, Renderer,
    SampleCount, ThreadSpan, Validation,
};

const THREADS: [usize; 5] = [1, 2, 3, 4, 8];

/// Who records a frame of N threads.
#[derive(Clone, Copy, PartialEq)]
enum Threads {
    /// Every one of the N (scoped threads, the floor): one range each.
    Every,
    /// Between 1 and N: the pool's threads claim pieces, and one that comes
    /// after everything is claimed is not waited for.
    AtMost,
}

/// Checks one frame's spans (one per piece) for `threads` recording threads
/// over `draws` draws; returns how many threads recorded.
///
/// With [`Threads::Every`] this fails if one thread recorded everything:
/// either every span names the same thread (caught by "threads recorded"),
/// or one span holds all the draws while the others are empty (caught by
/// "non-empty whenever draws ≥ pieces"). (The calling thread may be one of
/// them: the pool's thread 0.) A pool shared between threads, a thread
/// using two pools, more threads than asked for, a gap, an overlap or an
/// out-of-order piece fails either way; the unit test below feeds such
/// fabricated lists through this same function. That the pool's frames do
/// use several threads is checked across frames (`pieces_claimed_...`).
fn check_spans(
    spans: &[ThreadSpan],
    threads: usize,
    draws: usize,
    who: Threads,
) -> Result<usize, String> {
    if spans.len() < threads {
        return Err(format!("{} spans for {threads} threads", spans.len()));
    }
    let mut pools_of: BTreeMap<&str, BTreeSet<u64>> = BTreeMap::new();
    for s in spans {
        pools_of.entry(&s.thread).or_default().insert(s.pool);
    }
    let recorded_by = pools_of.len();
    if recorded_by > threads || (who == Threads::Every && recorded_by != threads) {
        return Err(format!(
            "{recorded_by} threads recorded for {threads} threads: {:?}",
            pools_of.keys()
        ));
    }
    if let Some((t, p)) = pools_of.iter().find(|(_, p)| p.len() != 1) {
        return Err(format!("thread {t} recorded with {} pools: {p:?}", p.len()));
    }
    let pools: BTreeSet<u64> = pools_of.values().flatten().copied().collect();
    if pools.len() != recorded_by {
        return Err(format!(
            "{} distinct pools among {recorded_by} threads",
            pools.len()
        ));
    }
    let mut next = 0;
    for (i, s) in spans.iter().enumerate() {
        if s.first_draw != next {
            return Err(format!(
                "span {i} starts at draw {} but the previous one ended at {next}",
                s.first_draw
            ));
        }
        if draws >= spans.len() && s.draws == 0 {
            return Err(format!(
                "span {i} ({}) is empty although {draws} draws ≥ {} pieces",
                s.thread,
                spans.len()
            ));
        }
        if !(s.start_ms <= s.end_ms && s.reset_ms >= 0.0) {
            return Err(format!(
                "span {i} has impossible times {} .. {} (reset {})",
                s.start_ms, s.end_ms, s.reset_ms
            ));
        }
        next += s.draws;
    }
    if next != draws {
        return Err(format!("spans cover {next} of {draws} draws"));
    }
    Ok(recorded_by)
}

#[test]
fn mask_renders_identically_on_any_thread_count() {
    let mut r = renderer();
    let scene = load_scene("mask/mask.gltf");
    let id = r.load(&scene).expect("upload the mask");
    assert_no_validation_errors(&r, "upload");
    let draws = r.chunk_count(id);
    assert!(
        draws >= *THREADS.iter().max().unwrap(),
        "the mask has only {draws} draws; the test needs at least one per thread"
    );
    for samples in [SampleCount::X4, SampleCount::X1] {
        let mut first: Option<image::RgbaImage> = None;
        for threads in THREADS {
            let mut cfg = RenderConfig::new(192, 192);
            cfg.samples = samples;
            cfg.threads = threads;
            cfg.pass = PassKind::Tiled;
            // Two frames: both frame-in-flight slots, so both pools per worker.
            cfg.frames = 2;
            cfg.camera = Camera::Framed {
                yaw_deg: 20.0,
                pitch_deg: 10.0,
                fov_deg: 40.0,
            };
            let frame = r
                .render(id, &cfg)
                .unwrap_or_else(|e| panic!("x{samples}, {threads} threads: {e}"));
            assert_no_validation_errors(&r, &format!("x{samples}, {threads} threads"));
            for t in &frame.timings {
                if let Err(e) = check_spans(&t.threads, threads, draws, Threads::AtMost) {
                    panic!(
                        "x{samples}, {threads} threads: {e}\nspans: {:#?}",
                        t.threads
                    );
                }
            }
            assert_eq!(frame.timings.len(), 2);
            let d = diff(&frame.pictures[1], &frame.pictures[0], 0, |_, _| true);
            assert_eq!(
                d.count, 0,
                "x{samples}, {threads} threads: frame 2 vs 1: {d}"
            );
            let pic = frame.picture().clone();
            match &first {
                None => {
                    let distinct: std::collections::HashSet<_> = pic.pixels().collect();
                    assert!(
                        distinct.len() > 100,
                        "x{samples}: the mask picture looks empty"
                    );
                    first = Some(pic);
                }
                Some(one) => {
                    let d = diff(&pic, one, 0, |_, _| true);
                    assert_eq!(d.count, 0, "x{samples}: {threads} threads vs 1 thread: {d}");
                }
            }
        }
    }
}

#[test]
fn span_checker_rejects_single_threaded_or_broken_recordings() {
    let span = |thread: &str, pool: u64, first_draw: usize, draws: usize| ThreadSpan {
        thread: thread.into(),
        pool,
        first_draw,
        draws,
        start_ms: 0.1,
        end_ms: 0.2,
        reset_ms: 0.01,
    };
    let good = vec![span("ThreadId(7)", 10, 0, 3), span("ThreadId(8)", 11, 3, 2)];
    assert_eq!(check_spans(&good, 2, 5, Threads::Every), Ok(2));
    // Fewer draws than threads: empty ranges are allowed.
    let few = vec![span("ThreadId(7)", 10, 0, 1), span("ThreadId(8)", 11, 1, 0)];
    assert_eq!(check_spans(&few, 2, 1, Threads::Every), Ok(2));
    // Pieces: a thread may record several, in any interleaving.
    let pieces = vec![
        span("ThreadId(7)", 10, 0, 2),
        span("ThreadId(8)", 11, 2, 1),
        span("ThreadId(7)", 10, 3, 2),
    ];
    assert_eq!(check_spans(&pieces, 2, 5, Threads::Every), Ok(2));
    // The pool: one thread may have claimed every piece, with one pool.
    let alone = vec![span("ThreadId(7)", 10, 0, 3), span("ThreadId(7)", 10, 3, 2)];
    assert_eq!(check_spans(&alone, 2, 5, Threads::AtMost), Ok(1));
    assert!(check_spans(&alone, 2, 5, Threads::Every).is_err());
    let bad: [(&str, Vec<ThreadSpan>); 8] = [
        (
            "one thread recorded every range",
            vec![span("ThreadId(7)", 10, 0, 3), span("ThreadId(7)", 11, 3, 2)],
        ),
        (
            "one range holds every draw",
            vec![span("ThreadId(7)", 10, 0, 5), span("ThreadId(8)", 11, 5, 0)],
        ),
        (
            "shared pool",
            vec![span("ThreadId(7)", 10, 0, 3), span("ThreadId(8)", 10, 3, 2)],
        ),
        (
            "gap",
            vec![span("ThreadId(7)", 10, 0, 2), span("ThreadId(8)", 11, 3, 2)],
        ),
        (
            "out of order",
            vec![span("ThreadId(8)", 11, 3, 2), span("ThreadId(7)", 10, 0, 3)],
        ),
        ("too few spans", vec![span("ThreadId(7)", 10, 0, 5)]),
        (
            "three threads for two",
            vec![
                span("ThreadId(7)", 10, 0, 2),
                span("ThreadId(8)", 11, 2, 2),
                span("ThreadId(9)", 12, 4, 1),
            ],
        ),
        (
            "a thread switched pools",
            vec![
                span("ThreadId(7)", 10, 0, 2),
                span("ThreadId(8)", 11, 2, 2),
                span("ThreadId(7)", 12, 4, 1),
            ],
        ),
    ];
    for (what, spans) in bad {
        let every = check_spans(&spans, 2, 5, Threads::Every);
        assert!(every.is_err(), "the checker accepted: {what}");
        if what != "one thread recorded every range" {
            let at_most = check_spans(&spans, 2, 5, Threads::AtMost);
            assert!(
                at_most.is_err(),
                "the checker accepted for the pool: {what}"
            );
        }
    }
}

/// A frame large enough to be cut into several pieces per thread, claimed
/// from the shared counter: the same picture, byte for byte, on any thread
/// count and with every recorder (the persistent pool's pieces, the scoped
/// threads' one range each, and the floor's calls planned beforehand, one
/// plan a thread), and
/// the spans show the pieces.
#[test]
fn pieces_claimed_by_any_thread_give_the_same_picture() {
    let mut r = renderer();
    let scene = load_scene("mask/mask.gltf");
    let size = glam::Vec3::from(scene.bounds.max) - glam::Vec3::from(scene.bounds.min);
    let id = r.load(&scene).expect("upload the mask");
    // 24 overlapping copies, each shifted a little, drawn without a depth
    // test: the draw order alone decides what shows where, so a piece
    // executed out of order changes the picture.
    let instances: Vec<glam::Mat4> = (0..24)
        .map(|i| glam::Mat4::from_translation(size * glam::Vec3::new(0.01, 0.004, 0.02) * i as f32))
        .collect();
    let draws = r.chunk_count(id) * instances.len();
    let caller = format!("{:?}", std::thread::current().id());
    let mut first: Option<image::RgbaImage> = None;
    // The most threads that recorded one of the pool's frames.
    let mut pool_most = 0;
    let runs = [Recorder::Scoped, Recorder::Pool, Recorder::Floor]
        .into_iter()
        .flat_map(|r| [1, 2, 3, 8].map(|t| (r, t)));
    {
        for (recorder, threads) in runs {
            let mut cfg = RenderConfig::new(160, 160);
            cfg.samples = SampleCount::X4;
            cfg.threads = threads;
            cfg.recorder = recorder;
            cfg.pass = PassKind::Tiled;
            cfg.instances = instances.clone();
            cfg.faults = vec![Fault::DepthOff];
            cfg.frames = 3;
            let what = format!("{recorder:?}, {threads} threads");
            let frame = r.render(id, &cfg).unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_no_validation_errors(&r, &what);
            let who = match recorder {
                Recorder::Pool => Threads::AtMost,
                Recorder::Scoped | Recorder::Floor => Threads::Every,
            };
            for t in &frame.timings {
                let recorded_by = check_spans(&t.threads, threads, draws, who)
                    .unwrap_or_else(|e| panic!("{what}: {e}\nspans: {:#?}", t.threads));
                if recorder == Recorder::Pool && threads > 1 {
                    pool_most = pool_most.max(recorded_by);
                }
                // Who records: the pool's thread 0 is the caller (a frame
                // of one thread wakes no other), scoped threads are spawned
                // for every range, and the floor of one thread issues its
                // calls on the caller.
                let caller_records = t.threads.iter().any(|s| s.thread == caller);
                let by_design = match recorder {
                    Recorder::Pool if threads > 1 => None, // whoever claims first
                    Recorder::Pool => Some(true),
                    Recorder::Scoped => Some(false),
                    Recorder::Floor => Some(threads == 1),
                };
                if let Some(expected) = by_design {
                    assert_eq!(caller_records, expected, "{what}: the caller records");
                }
                let expected = match recorder {
                    Recorder::Pool => vkgate_renderer::chunk::pieces(draws, threads).len(),
                    Recorder::Scoped | Recorder::Floor => threads,
                };
                assert_eq!(t.threads.len(), expected, "{what}: pieces");
                // Each frame's wait reset the pools it recorded into (the
                // mask's ~4,700 draws on the pool's threads at 2 and 3
                // threads, on the caller otherwise).
                assert_no_reset_while_recording(&t.threads, &what);
            }
            let pic = frame.picture().clone();
            match &first {
                None => first = Some(pic),
                Some(one) => {
                    let d = diff(&pic, one, 0, |_, _| true);
                    assert_eq!(d.count, 0, "{what} vs Scoped, 1 thread: {d}");
                }
            }
        }
    }
    // The pool may leave a late thread out of a frame, but not all of nine
    // frames this long (tens of milliseconds under the validation layers):
    // a pool that never woke its threads would pass every check above.
    assert!(
        pool_most >= 2,
        "every frame of the pool was recorded by {pool_most} thread(s)"
    );
}

/// No span reset its pool: the frame's wait before it had, so no recording
/// paid for a reset inside its own time.
fn assert_no_reset_while_recording(spans: &[ThreadSpan], what: &str) {
    assert!(
        spans.iter().all(|s| s.reset_ms == 0.0),
        "{what}: a pool was reset while recording: {spans:#?}"
    );
}

/// Recording threads spin long between frames only where they leave cores
/// to spare, never on a CPU device (whatever the options ask); spinning
/// threads record the same picture, take the next frame however many
/// threads it wants, and stop when the renderer is dropped.
#[test]
fn spinning_threads_record_the_same_picture_and_stop_with_the_renderer() {
    let options = DeviceOptions {
        cores: Some(16),
        ..DeviceOptions::default()
    };
    let mut r = Renderer::with_options(&DeviceChoice::Default, Validation::OnWithSync, options)
        .expect("a device");
    assert_eq!(r.info().device_type, "cpu", "the tests run on lavapipe");
    assert_eq!(
        r.spin_threads(),
        0,
        "a CPU device's rasteriser needs the cores"
    );
    r.set_spin_threads(8);
    let scene = load_scene("mask/mask.gltf");
    let id = r.load(&scene).expect("upload the mask");
    let mut first: Option<image::RgbaImage> = None;
    // 8 spins, then 3 (fewer threads than the last frame), 16 (more than
    // may spin: they park), 2 again, then scoped threads of their own
    // (the spinners are told to park) and the pool once more.
    let runs = [1, 8, 3, 16, 2]
        .map(|t| (Recorder::Pool, t))
        .into_iter()
        .chain([(Recorder::Scoped, 8), (Recorder::Pool, 8)]);
    for (recorder, threads) in runs {
        let mut cfg = RenderConfig::new(64, 64);
        cfg.threads = threads;
        cfg.recorder = recorder;
        cfg.frames = 2;
        let what = format!("{recorder:?}, {threads} threads, spinning");
        let frame = r.render(id, &cfg).unwrap_or_else(|e| panic!("{what}: {e}"));
        assert_no_validation_errors(&r, &what);
        let pic = frame.picture().clone();
        match &first {
            None => first = Some(pic),
            Some(one) => assert_eq!(diff(&pic, one, 0, |_, _| true).count, 0, "{what}"),
        }
    }
    let dropped = std::time::Instant::now();
    drop(r);
    assert!(
        dropped.elapsed() < std::time::Duration::from_secs(5),
        "spinning threads held up the drop for {:?}",
        dropped.elapsed()
    );
}

/// Pools of many draws are reset after each frame's wait by the pool's own
/// threads in parallel (`PARALLEL_RESET_DRAWS` a thread or more), small ones
/// by the caller: either way, under the validation layers, no recording
/// resets a pool inside its own time and the picture stays the same.
#[test]
fn pools_are_reset_after_the_wait_however_many_draws_they_hold() {
    let mut r = renderer();
    let scene = load_scene("box/glTF/BoxTextured.gltf");
    let id = r.load(&scene).expect("upload the box");
    let mut first: Option<image::RgbaImage> = None;
    // 8 and 2,400 instances of the one-chunk box: a few draws per thread
    // (the caller resets), and 1,200 a thread at 2 threads (the pool's
    // threads reset; at one thread the caller resets its one pool).
    for copies in [8usize, 2400] {
        let instances: Vec<glam::Mat4> = (0..copies)
            .map(|i| glam::Mat4::from_translation(glam::Vec3::splat(0.0005 * i as f32)))
            .collect();
        let draws = r.chunk_count(id) * copies;
        for threads in [1, 2] {
            let mut cfg = RenderConfig::new(64, 64);
            cfg.threads = threads;
            cfg.instances = instances.clone();
            cfg.frames = 3;
            let what = format!("{copies} copies, {threads} threads");
            let frame = r.render(id, &cfg).unwrap_or_else(|e| panic!("{what}: {e}"));
            assert_no_validation_errors(&r, &what);
            for t in &frame.timings {
                if let Err(e) = check_spans(&t.threads, threads, draws, Threads::AtMost) {
                    panic!("{what}: {e}");
                }
                assert_no_reset_while_recording(&t.threads, &what);
            }
            if copies == 2400 {
                let pic = frame.picture().clone();
                match &first {
                    None => first = Some(pic),
                    Some(one) => {
                        let d = diff(&pic, one, 0, |_, _| true);
                        assert_eq!(d.count, 0, "{what} vs 1 thread: {d}");
                    }
                }
            }
        }
    }
}

/// A frame that fails after recording, before its wait, leaves its pools
/// holding commands: the next frame on that slot must reset them itself
/// (its first piece does, and its span says so), or it would begin command
/// buffers that were never reset, which the validation layers report.
#[test]
fn a_frame_that_fails_before_its_wait_leaves_the_reset_to_the_next() {
    // Fences instead of a timeline: an injected GPU hang is then refused at
    // submission, after the frame was recorded.
    let options = DeviceOptions {
        timeline_semaphore: false,
        ..DeviceOptions::default()
    };
    let mut r = Renderer::with_options(&DeviceChoice::Default, Validation::OnWithSync, options)
        .unwrap_or_else(|e| panic!("no Vulkan device: {e}"));
    assert!(r.validation().is_some(), "tests need the validation layers");
    let scene = load_scene("box/glTF/BoxTextured.gltf");
    let id = r.load(&scene).expect("upload the box");
    // One thread: the same worker records every frame, so the failed
    // slot's next frame is the one that finds its pool unreset. With two,
    // whichever thread claims first records these four draws; a worker
    // that sits the next frames out has its pool reset after a wait,
    // outside any recording, and the layers check every reuse either way.
    for threads in [1, 2] {
        let mut cfg = RenderConfig::new(64, 64);
        cfg.threads = threads;
        cfg.instances = vec![glam::Mat4::IDENTITY; 4];
        r.render(id, &cfg).expect("a first frame");
        let mut hung = cfg.clone();
        hung.faults.push(Fault::GpuHang);
        let failed = r.render(id, &hung);
        assert!(
            failed.is_err(),
            "the injected hang is refused at submission"
        );
        assert!(!r.is_wedged(), "a refused submission does not wedge");
        cfg.frames = 4;
        let frame = r.render(id, &cfg).expect("frames after the failed one");
        assert_no_validation_errors(&r, "after a frame that failed before its wait");
        let resets = frame
            .timings
            .iter()
            .filter(|t| t.threads.iter().any(|s| s.reset_ms > 0.0))
            .count();
        let expected = if threads == 1 { 1..=1 } else { 0..=1 };
        assert!(
            expected.contains(&resets),
            "{threads} thread(s): {resets} frames reset in their recording, not {expected:?}: {:#?}",
            frame.timings.iter().map(|t| &t.threads).collect::<Vec<_>>()
        );
    }
}

/// A grid of instances is framed by its bounds (`RenderConfig::bounds`):
/// every instance is in the picture, so that a piece a thread dropped
/// shows. The renderer framed the one mesh a grid repeats, and the bench
/// grids showed four boxes of their 10,000 or 90,000.
#[test]
fn a_grid_is_framed_by_its_bounds_so_every_instance_shows() {
    let mut r = renderer();
    let scene = load_scene("box/glTF/BoxTextured.gltf");
    let id = r.load(&scene).expect("upload the box");
    let step = 1.5
        * (0..3)
            .map(|i| scene.bounds.max[i] - scene.bounds.min[i])
            .fold(0.0f32, f32::max);
    let grid: Vec<glam::Mat4> = (0..9)
        .map(|i| {
            let (c, r) = ((i % 3) as f32 - 1.0, (i / 3) as f32 - 1.0);
            glam::Mat4::from_translation(glam::Vec3::new(c * step, 0.0, r * step))
        })
        .collect();
    let mut bounds = scene.bounds;
    for m in &grid {
        for i in 0..3 {
            bounds.min[i] = bounds.min[i].min(scene.bounds.min[i] + m.w_axis[i]);
            bounds.max[i] = bounds.max[i].max(scene.bounds.max[i] + m.w_axis[i]);
        }
    }
    let draw = |r: &mut Renderer, instances: &[glam::Mat4]| {
        let mut cfg = RenderConfig::new(96, 96);
        cfg.threads = 2;
        cfg.camera = Camera::Framed {
            yaw_deg: 0.0,
            pitch_deg: 60.0,
            fov_deg: 45.0,
        };
        cfg.instances = instances.to_vec();
        cfg.bounds = Some(bounds);
        let frame = r.render(id, &cfg).expect("render the grid");
        frame.picture().clone()
    };
    let all = draw(&mut r, &grid);
    assert_no_validation_errors(&r, "the grid");
    // Each corner instance, left out, leaves its own mark on the picture.
    for corner in [0, 2, 6, 8] {
        let mut some = grid.clone();
        some.remove(corner);
        let d = diff(&draw(&mut r, &some), &all, 0, |_, _| true);
        assert!(d.count > 20, "instance {corner} left out changed {d}");
    }
    assert_no_validation_errors(&r, "the grid less a corner");
}
