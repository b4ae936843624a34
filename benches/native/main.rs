//! The native benchmarks, one binary (`cargo bench --bench native`) so a build links and
//! optimizes the crate once, not once per benchmark:
//! - `mesh.rs`: criterion, meshing the 8 fixtures and the t-rex at 2048²;
//! - `weights.rs`: criterion, weights against one bone's pass at 256² and 1024²;
//! - `ratios.rs`: no criterion, issue 9's native ratios timed interleaved
//!   (`cargo bench --bench native -- --ratios`).
//!
//! Criterion's arguments (filters, `--noplot`) work as with `criterion_main!`.

#[path = "../common/mod.rs"]
mod common;
mod mesh;
mod ratios;
mod weights;

fn main() {
    if std::env::args().any(|a| a == "--ratios") {
        ratios::run();
        return;
    }
    mesh::benches();
    weights::benches();
    criterion::Criterion::default()
        .configure_from_args()
        .final_summary();
}
