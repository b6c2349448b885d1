//! Measuring commands built on the gate: Table 2 and its floors and
//! ceilings, the interleaved speedup, the comparison of a run's timings with
//! base runs and its calibration, the load bench, accuracy, and the
//! calibration of the comparison methods. Each keeps its table's row model
//! here; the writers render it.

pub mod accuracy;
pub mod bench;
pub mod calibrate;
pub mod ceiling;
pub mod draw_cost;
pub mod error;
pub mod gen_mesh;
pub mod load_bench;
pub mod render_timings;
pub mod scaling;
pub mod timing_compare;
pub mod timing_gate;
