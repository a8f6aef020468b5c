//! The library behind the `protok` command: draw-call traces (capture/replay and
//! conformance), the benchmark workloads, and the programs they use.
pub mod bench;
pub mod effects_cmd;
pub mod gallery;
pub mod interrupt;
pub mod lights_bench;
pub mod programs;
pub mod render_cmd;
pub mod trace;
