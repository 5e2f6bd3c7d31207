//! The fill's compaction criterion: a settle that also waits for the bed surface to stop
//! moving runs past the moment the kinetic-energy criterion alone ends it, and reports
//! which criterion ended it and the surface's speed.

use powdersim::run::{run, FillReport, RunOptions};
use powdersim::scenario::load;

/// fill_quick made small (300 spheres), settled with a loose kinetic-energy threshold
/// and the given extra `--set`s, without a main run; returns the fill's report.
fn settle(extra: &[&str]) -> FillReport {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/fill_quick.ron");
    let mut sets: Vec<String> = [
        "particles.count=300",
        "particles.region.Cylinder.height=0.012",
        "particles.settle.mean_kinetic_energy=1e-8",
        "particles.settle.max_time=0.4",
        "time.duration=0.0",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    sets.extend(extra.iter().map(|s| s.to_string()));
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out: dir.path().to_path_buf(),
        progress: false,
        interrupt: Default::default(),
    };
    let s = run(load(&path, &sets).expect("valid scenario"), &opts).unwrap();
    assert_eq!(s.status, "completed");
    s.fill.expect("a fill report")
}

#[test]
fn the_compaction_criterion_keeps_the_fill_settling_until_the_surface_stops() {
    let ke = settle(&[]);
    println!("kinetic energy alone: {ke:?}");
    assert_eq!(ke.ended_by, "kinetic_energy");
    assert_eq!(ke.compaction_rate, None);
    let surface = ke.bed_surface.expect("a bed surface");
    assert!(
        surface > 0.0 && surface <= ke.bed_top,
        "surface {surface} m, top {} m",
        ke.bed_top
    );

    // 10 % of the bed's depth per second
    let rate = 0.1;
    let both = settle(&[
        &format!("particles.settle.compaction_rate={rate}"),
        "particles.settle.compaction_window=0.02",
    ]);
    println!("with the compaction criterion: {both:?}");
    assert_eq!(both.ended_by, "kinetic_energy+compaction");
    let measured = both
        .compaction_rate
        .expect("the compaction rate is reported");
    assert!(measured < rate, "compaction rate {measured} /s");
    assert!(
        both.bed_surface.unwrap() < surface,
        "the bed went on compacting after the kinetic-energy criterion: {:?} m against {surface} m",
        both.bed_surface
    );
    assert!(
        both.settle_time > ke.settle_time,
        "the compaction criterion ended the fill at {} s, no later than the kinetic energy alone ({} s)",
        both.settle_time,
        ke.settle_time
    );
}
