//! A short FT4 downward test: the blade load is zero above the bed and positive in it,
//! and the flow energy rises with the particles' friction.

use powdersim::run::{run, RunOptions};
use powdersim::scenario::{load, LoadedScenario};
use powdersim::testers::ft4::report::Ft4Report;

/// ft4_coarse made small: 300 particles, a 12 mm bed, the blade from 15 mm to 7 mm.
fn small_ft4(mu: f64) -> LoadedScenario {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ft4_coarse.ron");
    let sets: Vec<String> = [
        "particles.count=300".to_string(),
        "particles.region.Cylinder.height=0.04".to_string(),
        "particles.split_height=0.012".to_string(),
        "walls.2.motion.Ft4Helix.start_height=0.015".to_string(),
        "walls.2.motion.Ft4Helix.stop_height=0.007".to_string(),
        "time.duration=0.95".to_string(),
        format!("materials.powder.mu={mu}"),
        // friction alone decides the comparison
        "physics.rolling_resistance=false".to_string(),
    ]
    .to_vec();
    load(&path, &sets).expect("valid scenario")
}

/// Runs it and returns (summary, rows of ft4.csv as (height mm, penetration mm, axial N, torque mN·m)).
fn run_small(mu: f64) -> (powdersim::run::Summary, Vec<(f64, f64, f64, f64)>) {
    let dir = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        out: dir.path().to_path_buf(),
        progress: false,
        interrupt: Default::default(),
    };
    let s = run(small_ft4(mu), &opts).unwrap();
    let csv = std::fs::read_to_string(dir.path().join("ft4.csv")).unwrap();
    let rows = csv
        .lines()
        .skip(1)
        .map(|l| {
            // the numeric columns; the labels (segment, cycle, kind) follow
            let v: Vec<f64> = l.split(',').take(12).map(|x| x.parse().unwrap()).collect();
            (v[1], v[2], v[3], v[8])
        })
        .collect();
    (s, rows)
}

#[test]
fn blade_load_is_zero_above_the_bed_and_positive_in_it_and_rises_with_friction() {
    let (s, rows) = run_small(0.75);
    assert_eq!(s.status, "completed");
    assert_eq!(s.particles_lost, 0);
    let ft4 = Ft4Report::of(&s).expect("FT4 report");
    // the bed: the robust surface lies below the highest top and is the bed height
    println!(
        "bed: surface {:.3} mm, highest top {:.3} mm, packing {:.3}; at the blade's arrival \
         (t = {:?} s): packing {:?}, surface {:?} mm, speed mean {:?} max {:?} m/s",
        ft4.bed_surface_mm,
        ft4.bed_top_max_mm,
        ft4.bed_packing_fraction,
        ft4.blade_arrival_time_s,
        ft4.bed_packing_at_blade_arrival,
        ft4.bed_surface_at_blade_arrival_mm,
        ft4.bed_mean_speed_at_blade_arrival_m_per_s,
        ft4.bed_max_speed_at_blade_arrival_m_per_s
    );
    assert_eq!(ft4.bed_height_mm, ft4.bed_surface_mm);
    assert!(ft4.bed_surface_mm < ft4.bed_top_max_mm && ft4.bed_surface_mm > 8.0);
    assert!(
        (0.4..0.7).contains(&ft4.bed_packing_fraction),
        "packing {}",
        ft4.bed_packing_fraction
    );
    let arrival_packing = ft4.bed_packing_at_blade_arrival.expect("the blade arrived");
    assert!((0.4..0.7).contains(&arrival_packing), "{arrival_packing}");
    let (mean_v, max_v) = (
        ft4.bed_mean_speed_at_blade_arrival_m_per_s.unwrap(),
        ft4.bed_max_speed_at_blade_arrival_m_per_s.unwrap(),
    );
    assert!(mean_v.is_finite() && max_v >= mean_v, "{mean_v} {max_v}");
    // the arrival is the last sample before the first one with a load on the blade
    let t_arrival = ft4.blade_arrival_time_s.unwrap();
    let h_arrival = ft4.blade_height_at_arrival_mm.unwrap();
    assert!(rows
        .iter()
        .filter(|r| r.0 >= h_arrival)
        .all(|r| r.2 == 0.0 && r.3 == 0.0));
    assert!(t_arrival > 0.0 && h_arrival < 15.0);
    let above: Vec<_> = rows.iter().filter(|r| r.1 < -1.0).collect();
    let deep: Vec<_> = rows.iter().filter(|r| r.1 > 3.0).collect();
    assert!(
        above.len() > 10 && deep.len() > 10,
        "the run must cover both regions"
    );
    assert!(
        above.iter().all(|r| r.2 == 0.0 && r.3 == 0.0),
        "load above the bed: {above:?}"
    );
    let mean = |v: &[&(f64, f64, f64, f64)], f: fn(&(f64, f64, f64, f64)) -> f64| {
        v.iter().map(|r| f(r)).sum::<f64>() / v.len() as f64
    };
    let (axial, torque) = (mean(&deep, |r| r.2), mean(&deep, |r| r.3));
    println!("mean in the bed: axial {axial:.4} N, torque {torque:.4} mN·m; BFE {:?} mJ (thesis formula {:?})", ft4.bfe_mJ, ft4.bfe_thesis_formula_mJ);
    assert!(
        axial > 0.0 && torque > 0.0,
        "the powder must resist the blade: {axial} N, {torque} mN·m"
    );
    let bfe_rough = ft4.bfe_mJ.unwrap();
    // the same integral from the blade's work summed every step (load × velocity × dt)
    // instead of the samples every 5 ms: a sign or factor error in either would show
    let step_work = ft4
        .bfe_step_work_mJ
        .expect("the blade's work summed every step");
    println!(
        "BFE from the samples {bfe_rough:.3} mJ, from the work summed every step {step_work:.3} mJ"
    );
    assert!(
        (step_work - bfe_rough).abs() < 0.05 * bfe_rough,
        "the sampled BFE ({bfe_rough} mJ) and the blade's work ({step_work} mJ) must agree within 5 %"
    );
    let (smooth, _) = run_small(0.05);
    let bfe_smooth = Ft4Report::of(&smooth).unwrap().bfe_mJ.unwrap();
    println!("BFE: μ = 0.75 → {bfe_rough:.2} mJ, μ = 0.05 → {bfe_smooth:.2} mJ");
    assert!(
        bfe_rough > 1.5 * bfe_smooth,
        "BFE must rise with friction: {bfe_rough} vs {bfe_smooth}"
    );
}
