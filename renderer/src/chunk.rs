//! Splitting a scene into draw chunks, and chunks into thread ranges.
//!
//! The seed records the mesh as many draws spread over worker threads. A
//! chunk is a run of at most [`CHUNK_TRIANGLES`] consecutive triangles of one
//! draw group; its indices are rebased on the chunk's smallest vertex so that
//! 16 bits suffice whenever the chunk's vertices span fewer than 65,536
//! entries (for real meshes, almost always). Chunk order is triangle order,
//! and thread ranges are contiguous, so the draw order — and therefore the
//! picture — does not depend on the thread count.

use crate::scene::{Scene, Vertex};
use std::ops::Range;

/// Triangles per chunk: the 100k-triangle mask gives ~200 draws, enough to
/// spread over 16 threads, few enough that a draw is not trivially small.
pub const CHUNK_TRIANGLES: usize = 512;

/// Index width of one chunk.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IndexWidth {
    U16,
    U32,
}

/// One draw: `index_count` indices at `first_index` of the buffer of its
/// width, added to `vertex_offset` in the shared vertex buffer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Chunk {
    pub material: usize,
    pub width: IndexWidth,
    /// First index within the index buffer of `width`.
    pub first_index: u32,
    pub index_count: u32,
    pub vertex_offset: i32,
    /// Position of the chunk's first triangle in the scene's triangle order.
    pub first_triangle: usize,
}

/// A scene flattened for upload: one vertex buffer, one buffer per index width.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ChunkedMesh {
    pub vertices: Vec<Vertex>,
    pub indices16: Vec<u16>,
    pub indices32: Vec<u32>,
    pub chunks: Vec<Chunk>,
}

impl ChunkedMesh {
    pub fn triangle_count(&self) -> usize {
        self.chunks.iter().map(|c| c.index_count as usize / 3).sum()
    }
}

/// Splits every draw group of `scene` into chunks of at most `per_chunk`
/// triangles.
pub fn chunk_scene(scene: &Scene, per_chunk: usize) -> ChunkedMesh {
    let per_chunk = per_chunk.max(1);
    let mut out = ChunkedMesh::default();
    let mut first_triangle = 0;
    for group in &scene.groups {
        let base = out.vertices.len() as i64;
        out.vertices.extend_from_slice(&group.vertices);
        for tris in group.indices.chunks(per_chunk * 3) {
            let lo = tris.iter().copied().min().unwrap_or(0);
            let hi = tris.iter().copied().max().unwrap_or(0);
            let (width, first_index) = if hi - lo <= u16::MAX as u32 {
                let first = out.indices16.len() as u32;
                out.indices16.extend(tris.iter().map(|&i| (i - lo) as u16));
                (IndexWidth::U16, first)
            } else {
                let first = out.indices32.len() as u32;
                out.indices32.extend(tris.iter().map(|&i| i - lo));
                (IndexWidth::U32, first)
            };
            out.chunks.push(Chunk {
                material: group.material,
                width,
                first_index,
                index_count: tris.len() as u32,
                vertex_offset: (base + lo as i64) as i32,
                first_triangle,
            });
            first_triangle += tris.len() / 3;
        }
    }
    out
}

/// Divides `chunks` items into `threads` contiguous ranges whose lengths
/// differ by at most one (earlier ranges take the remainder). Every range is
/// non-empty whenever `chunks >= threads`.
pub fn thread_ranges(chunks: usize, threads: usize) -> Vec<Range<usize>> {
    let threads = threads.max(1);
    let (base, extra) = (chunks / threads, chunks % threads);
    let mut start = 0;
    (0..threads)
        .map(|t| {
            let len = base + usize::from(t < extra);
            let range = start..start + len;
            start += len;
            range
        })
        .collect()
}

/// The most rounds of pieces (see [`pieces`]): each round but the last
/// cuts half of what is left, so a frame has at most `threads` times this
/// many pieces, and the last round's are no smaller than 1/2^(ROUNDS-1)
/// of a thread's share.
pub const MAX_PIECE_ROUNDS: usize = 8;

/// The fewest draws worth a secondary of their own when load balancing: a
/// piece's fixed cost (begin, viewport, binds, end) is a few draws' worth,
/// so smaller scenes keep one piece per thread.
pub const MIN_PIECE_DRAWS: usize = 256;

/// The pieces `draws` draws are recorded in by `threads` threads: contiguous
/// ranges in draw order (so the primary executes them in chunk order and the
/// picture cannot depend on who recorded what). The recording pool's
/// threads claim them in order.
///
/// Guided: the first round cuts half the draws into `threads` pieces, each
/// later round half of what is left, down to pieces of
/// [`MIN_PIECE_DRAWS`]; the last round takes the rest, also in one piece a
/// thread, no larger than the round before's (within a draw). Threads
/// finish within about one last piece of each other, whoever started late
/// or ran slowly. Equal quarters of a thread's share (the H200, 180,000
/// draws at 16 threads) left threads idle at the end for up to a quarter:
/// 0.35 ms of the 1.83 ms frame outside any thread's work. One piece per
/// thread for small scenes; never fewer pieces than threads.
pub fn pieces(draws: usize, threads: usize) -> Vec<Range<usize>> {
    let threads = threads.max(1);
    if threads == 1 {
        return thread_ranges(draws, 1);
    }
    let mut out: Vec<Range<usize>> = vec![];
    let mut start = 0;
    let mut left = draws;
    for round in 0..MAX_PIECE_ROUNDS {
        let half = left / 2;
        let last = half / threads < MIN_PIECE_DRAWS || round + 1 == MAX_PIECE_ROUNDS;
        // The last round, the rest, is one piece a thread too.
        let take = if last { left } else { half };
        out.extend(
            thread_ranges(take, threads)
                .into_iter()
                .map(|r| start + r.start..start + r.end),
        );
        start += take;
        left -= take;
        if last {
            break;
        }
    }
    out
}

/// Whether draw item `index` is redrawn by the `slow-gpu` fault at
/// `fraction` P in (0, 1]: exactly those whose `index * P` crosses an
/// integer on the way to `(index + 1) * P`, so that `floor(n * P)` of any
/// first `n` items are, spread evenly over the mesh (every item at P = 1,
/// every second at 0.5), the same whatever the thread count.
pub(crate) fn slow_gpu_redraws(index: usize, fraction: f32) -> bool {
    let p = f64::from(fraction);
    ((index as f64 + 1.0) * p).floor() > (index as f64 * p).floor()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Aabb, DrawGroup};
    use proptest::prelude::*;

    fn scene_with(groups: &[(usize, usize)]) -> Scene {
        // (vertex count, triangle count) per group; indices walk the vertices.
        let groups = groups
            .iter()
            .enumerate()
            .map(|(m, &(nv, nt))| DrawGroup {
                material: m,
                vertices: (0..nv)
                    .map(|i| Vertex {
                        pos: [i as f32, m as f32, 0.0],
                        uv: [0.0; 2],
                    })
                    .collect(),
                indices: (0..nt * 3).map(|i| ((i * 7919) % nv) as u32).collect(),
            })
            .collect();
        Scene {
            source: "test".into(),
            assets: vec![],
            groups,
            materials: vec![],
            textures: vec![],
            bounds: Aabb {
                min: [0.0; 3],
                max: [1.0; 3],
            },
        }
    }

    /// Expands the chunked mesh back into the global vertex index of every
    /// triangle corner, in draw order.
    fn expand(mesh: &ChunkedMesh) -> Vec<u32> {
        let mut out = vec![];
        for c in &mesh.chunks {
            let range = c.first_index as usize..(c.first_index + c.index_count) as usize;
            match c.width {
                IndexWidth::U16 => out.extend(
                    mesh.indices16[range]
                        .iter()
                        .map(|&i| (i as i64 + c.vertex_offset as i64) as u32),
                ),
                IndexWidth::U32 => out.extend(
                    mesh.indices32[range]
                        .iter()
                        .map(|&i| (i as i64 + c.vertex_offset as i64) as u32),
                ),
            }
        }
        out
    }

    #[test]
    fn wide_groups_fall_back_to_32_bit_indices() {
        let mut scene = scene_with(&[(70_000, 2)]);
        scene.groups[0].indices = vec![0, 1, 69_999, 5, 6, 7];
        let mesh = chunk_scene(&scene, 512);
        assert_eq!(mesh.chunks.len(), 1);
        assert_eq!(mesh.chunks[0].width, IndexWidth::U32);
        let mesh = chunk_scene(&scene, 1);
        assert_eq!(mesh.chunks[0].width, IndexWidth::U32);
        assert_eq!(mesh.chunks[1].width, IndexWidth::U16);
        assert_eq!(mesh.chunks[1].vertex_offset, 5);
    }

    #[test]
    fn ranges_are_balanced_and_contiguous() {
        assert_eq!(thread_ranges(10, 4), vec![0..3, 3..6, 6..8, 8..10]);
        assert_eq!(thread_ranges(2, 4), vec![0..1, 1..2, 2..2, 2..2]);
        assert_eq!(thread_ranges(0, 1), vec![0..0]);
    }

    #[test]
    fn pieces_balance_large_scenes_and_keep_small_ones_whole() {
        assert_eq!(pieces(196, 1), vec![0..196]);
        assert_eq!(pieces(196, 8).len(), 8, "small scene: one piece per thread");
        assert_eq!(pieces(3, 4), vec![0..1, 1..2, 2..3, 3..3]);
        // Guided: halves, quarters, … of the draws, each round cut in
        // `threads` pieces, until a piece would fall below the minimum.
        let sizes = |draws, threads| -> Vec<usize> {
            pieces(draws, threads).iter().map(|r| r.len()).collect()
        };
        assert_eq!(
            sizes(20_000, 2),
            [5000, 5000, 2500, 2500, 1250, 1250, 625, 625, 313, 312, 313, 312]
        );
        let large = sizes(180_000, 16);
        assert_eq!(large.len(), 6 * 16);
        assert_eq!(
            (large[0], large[16], *large.last().unwrap()),
            (5625, 2813, 351)
        );
        // One round when halving would leave pieces below the minimum.
        assert_eq!(sizes(6_000, 16), [375; 16]);
    }

    proptest! {
        /// Pieces cover every draw once, in order, at least one per thread,
        /// none empty while there are as many draws as threads.
        #[test]
        fn pieces_cover_every_draw_once_in_order(draws in 0usize..200_000, threads in 1usize..64) {
            let p = pieces(draws, threads);
            prop_assert!(p.len() >= threads);
            prop_assert!(p.len() <= threads * MAX_PIECE_ROUNDS);
            // Never larger than an earlier piece: the last are the smallest.
            for w in p.windows(2) {
                prop_assert!(w[1].len() <= w[0].len() + 1, "{:?}", p);
            }
            let mut next = 0;
            for r in &p {
                prop_assert_eq!(r.start, next);
                if draws >= p.len() { prop_assert!(!r.is_empty()); }
                next = r.end;
            }
            prop_assert_eq!(next, draws);
        }

        /// Chunking plus thread ranges cover every triangle exactly once, in
        /// order, for any mesh size and thread count.
        #[test]
        fn chunks_and_ranges_cover_every_triangle_once_in_order(
            groups in proptest::collection::vec((1usize..300, 0usize..400), 1..4),
            per_chunk in 1usize..64,
            threads in 1usize..40,
        ) {
            let scene = scene_with(&groups);
            let mesh = chunk_scene(&scene, per_chunk);
            // Global vertex index of every corner, as the scene states it.
            let mut expected = vec![];
            let mut base = 0u32;
            for g in &scene.groups {
                expected.extend(g.indices.iter().map(|&i| i + base));
                base += g.vertices.len() as u32;
            }
            let ranges = thread_ranges(mesh.chunks.len(), threads);
            prop_assert_eq!(ranges.len(), threads);
            let mut next = 0;
            let mut ordered = ChunkedMesh { chunks: vec![], ..mesh.clone() };
            for r in &ranges {
                prop_assert_eq!(r.start, next);
                next = r.end;
                if mesh.chunks.len() >= threads { prop_assert!(!r.is_empty()); }
                ordered.chunks.extend_from_slice(&mesh.chunks[r.clone()]);
            }
            prop_assert_eq!(next, mesh.chunks.len());
            prop_assert_eq!(expand(&ordered), expected);
            let mut tri = 0;
            for c in &ordered.chunks {
                prop_assert_eq!(c.first_triangle, tri);
                prop_assert!(c.index_count as usize <= per_chunk * 3);
                tri += c.index_count as usize / 3;
            }
            prop_assert_eq!(tri, scene.triangle_count());
        }
    }

    #[test]
    fn slow_gpu_redraws_a_spread_fraction() {
        let picked = |n: usize, p: f32| -> Vec<usize> {
            (0..n).filter(|&i| slow_gpu_redraws(i, p)).collect()
        };
        assert_eq!(picked(8, 1.0), (0..8).collect::<Vec<_>>());
        assert_eq!(picked(8, 0.5), vec![1, 3, 5, 7]);
        assert_eq!(picked(9, 0.25), vec![3, 7]);
        for (n, p) in [(200, 0.3f32), (17, 0.5), (1000, 0.01), (5, 0.999)] {
            let count = picked(n, p).len();
            let expected = (n as f64 * f64::from(p)).floor() as usize;
            assert!(
                count.abs_diff(expected) <= 1,
                "n={n} p={p}: {count} redrawn, expected {expected}"
            );
        }
        // Spread: no gap between redrawn items is longer than 1/P + 1.
        let p = 0.1f32;
        let v = picked(500, p);
        assert!(v.windows(2).all(|w| w[1] - w[0] <= 11), "{v:?}");
    }
}
