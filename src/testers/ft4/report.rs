//! The FT4 report of a run: ft4.csv (the sampled series with cumulative energies) and
//! the flow energies for summary.json, in mm, N, mN·m and mJ (SI inside). A programme's
//! runs report the energy of every test traverse (`cycles`), BFE from the designated
//! downward test, SE from the first upward one, and SI / FRI where there are enough cycles.
//! The bed is measured by its robust surface (penetration depths, bed height, CBD), with
//! its packing and its state when the blade arrived. The plots are drawn by
//! [`super::plots`].

use super::experiment::Experiment;
use crate::io::write_atomic;
use crate::scenario::MotionSpec;
use crate::testers::ft4::analysis::arrival::Arrival;
use crate::testers::ft4::analysis::cycles::{
    cycle_energies, flow_rate_index, stability_index, CycleEnergy,
};
use crate::testers::ft4::analysis::energy::{
    cumulative_energy, interval_energies, intervals_of_running_work, thesis_interval_energies,
    traverse_energy, Ft4Sample, IntervalEnergy, Traverse,
};
use crate::testers::ft4::analysis::gradient::sample_energy_gradient;
use crate::testers::ft4::analysis::means::downward_test_means;
use crate::testers::ft4::programme::{Ft4Programme, SegmentKind, SegmentLabel};
use powdersim_systems::bed::{cross_section_area, BedState};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The blade's programme: a programme motion itself, a single helix as a one-segment
/// programme, None for any other motion.
pub fn blade_programme(motion: &MotionSpec) -> Option<Ft4Programme> {
    if let Some(h) = motion.ft4_helix() {
        return Some(Ft4Programme::from_helix(
            h.tip_speed,
            h.helix_angle,
            h.blade_radius,
            h.direction,
            (h.start_height, h.stop_height),
            h.axis,
        ));
    }
    match motion {
        MotionSpec::Ft4Programme(p) => Some(p.clone()),
        _ => None,
    }
}

/// The labelled series of a run and which downward test is the BFE.
#[derive(Clone, Copy, Debug)]
pub struct Ft4Series<'a> {
    /// The samples.
    pub samples: &'a [Ft4Sample],
    /// One label per sample.
    pub labels: &'a [SegmentLabel],
    /// The blade's running work (summed every step) at each sample, J; empty when not
    /// recorded.
    pub work: &'a [IntervalEnergy],
    /// The blade's programme (None: every sample counts as one downward test).
    pub programme: Option<&'a Ft4Programme>,
    /// Cycle whose downward test is the BFE (None: the first downward test).
    pub bfe_cycle: Option<u32>,
}

/// The energy of one test traverse, for summary.json.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[allow(non_snake_case)]
pub struct Ft4CycleReport {
    /// Test cycle, 1-based.
    pub index: u32,
    /// "TestDown" or "TestUp".
    pub kind: String,
    /// Tip speed, mm/s.
    pub tip_speed: f64,
    /// Physically correct energy of the traverse, mJ.
    pub energy_mJ: f64,
    /// Thesis-formula energy of the traverse, mJ.
    pub energy_thesis_formula_mJ: f64,
}

impl From<&CycleEnergy> for Ft4CycleReport {
    fn from(c: &CycleEnergy) -> Self {
        Self {
            index: c.cycle,
            kind: format!("{:?}", c.kind),
            tip_speed: 1e3 * c.tip_speed,
            energy_mJ: 1e3 * c.energy,
            energy_thesis_formula_mJ: 1e3 * c.energy_thesis_formula,
        }
    }
}

/// Flow energies and bed figures of an FT4 run.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[allow(non_snake_case)]
pub struct Ft4Report {
    /// Basic Flowability Energy, physically correct (axial work + torque × angle rotated), mJ.
    pub bfe_mJ: Option<f64>,
    /// BFE by the thesis's eq. 3.3/3.5/3.8 (|F|, angle ω Δt cot α), mJ, for comparison.
    pub bfe_thesis_formula_mJ: Option<f64>,
    /// The BFE's integral from the blade's work summed every step instead of the samples
    /// every `sample_interval` (same downward intervals), mJ: free of the sampling's
    /// noise on a force that changes within a sample interval.
    pub bfe_step_work_mJ: Option<f64>,
    /// Energy of the upward traverse, mJ.
    pub upward_energy_mJ: Option<f64>,
    /// Specific Energy = upward energy / bed mass, mJ/g.
    pub se_mJ_per_g: Option<f64>,
    /// Bed mass, g.
    pub bed_mass_g: f64,
    /// Bed height at the start of the test: the robust surface, as `bed_surface_mm`, mm.
    pub bed_height_mm: f64,
    /// Bed surface at the start of the test: the mean over columns 1.5 largest
    /// diameters wide of the highest particle top in each, mm.
    pub bed_surface_mm: f64,
    /// Highest particle top at the start of the test (the old bed height), mm.
    pub bed_top_max_mm: f64,
    /// Packing fraction of the bed below its surface at the start of the test.
    pub bed_packing_fraction: f64,
    /// Packing fraction when the blade arrived (the last sample before it first touched
    /// particles).
    pub bed_packing_at_blade_arrival: Option<f64>,
    /// Bed surface when the blade arrived, mm.
    pub bed_surface_at_blade_arrival_mm: Option<f64>,
    /// Mean particle speed when the blade arrived (residual motion), m/s.
    pub bed_mean_speed_at_blade_arrival_m_per_s: Option<f64>,
    /// Largest particle speed when the blade arrived, m/s.
    pub bed_max_speed_at_blade_arrival_m_per_s: Option<f64>,
    /// Time of the arrival sample, s.
    pub blade_arrival_time_s: Option<f64>,
    /// Height of the blade's lowest point at the arrival sample, mm.
    pub blade_height_at_arrival_mm: Option<f64>,
    /// Conditioned bulk density: bed mass over the vessel volume below the surface, g/ml.
    pub cbd_g_per_ml: f64,
    /// Time-averaged axial force over the BFE downward traverse, N.
    pub mean_axial_force_N: Option<f64>,
    /// Time-averaged torque over the BFE downward traverse, mN·m.
    pub mean_torque_mNm: Option<f64>,
    /// Largest axial force on the blade over all samples, N.
    pub peak_axial_force_N: Option<f64>,
    /// Largest number of particles touching the blade and another wall (vessel, floor) at
    /// one sample: particles wedged in the blade–wall gap.
    pub wedged_particles_max: u32,
    /// Time of the sample with the most wedged particles, s.
    pub wedged_particles_max_time_s: Option<f64>,
    /// Number of samples.
    pub ft4_samples: usize,
    /// Energy of every test traverse, in programme order.
    pub cycles: Vec<Ft4CycleReport>,
    /// Stability Index E7/E1 (downward tests), where there are seven.
    pub stability_index: Option<f64>,
    /// Flow Rate Index E11/E8 (downward tests), where there are eleven.
    pub flow_rate_index: Option<f64>,
    /// BFE of the experiment named by `tester.Ft4.experiment` (same formula), mJ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bfe_experiment_mJ: Option<f64>,
    /// Folder of the plots ("DIR/plots/"), if they were written.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plots: Option<String>,
}

impl Ft4Report {
    /// The FT4 report in a run's summary (None when the run had no FT4 tester).
    pub fn of(summary: &crate::run::Summary) -> Option<Ft4Report> {
        summary.tester.get("bfe_mJ")?;
        serde_json::from_value(serde_json::Value::Object(summary.tester.clone())).ok()
    }
}

/// Height of the FT4 vessel's floor, m: bed heights, blade heights and the CBD are
/// measured from z = 0 (every FT4 scenario puts its floor there).
pub const FLOOR: f64 = 0.0;

/// The bed of an FT4 test, SI units.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ft4Bed {
    /// Bed mass, kg.
    pub mass: f64,
    /// Robust surface ([`powdersim_systems::bed::bed_surface`]) at the start of the test, m.
    pub surface: f64,
    /// Highest particle top at the start of the test, m.
    pub top_max: f64,
    /// Packing fraction below the surface at the start of the test.
    pub packing: f64,
    /// The bed when the blade arrived, if it did.
    pub arrival: Option<Arrival>,
}

impl Ft4Bed {
    /// The bed of `mass` kg in the state `state` (None: an empty bed), with the arrival.
    pub fn new(mass: f64, state: Option<BedState>, arrival: Option<Arrival>) -> Self {
        let s = state.unwrap_or_default();
        Ft4Bed {
            mass,
            surface: s.surface,
            top_max: s.top_max,
            packing: s.packing,
            arrival,
        }
    }
}

/// Computes the report and writes `out/ft4.csv`; depths are measured from `bed.surface`.
pub fn write_report(
    series: Ft4Series,
    bed: &Ft4Bed,
    vessel_diameter: f64,
    helix_angle: f64,
    experiment: Option<&Experiment>,
    out: &Path,
) -> anyhow::Result<Ft4Report> {
    let samples = series.samples;
    let (bed_mass, bed_height) = (bed.mass, bed.surface - FLOOR);
    let area = cross_section_area(vessel_diameter);
    let arrival = |f: fn(&Arrival) -> f64| bed.arrival.as_ref().map(f);
    let mut report = Ft4Report {
        bfe_mJ: None,
        bfe_thesis_formula_mJ: None,
        bfe_step_work_mJ: None,
        upward_energy_mJ: None,
        se_mJ_per_g: None,
        bed_mass_g: 1e3 * bed_mass,
        bed_height_mm: 1e3 * bed.surface,
        bed_surface_mm: 1e3 * bed.surface,
        bed_top_max_mm: 1e3 * bed.top_max,
        bed_packing_fraction: bed.packing,
        bed_packing_at_blade_arrival: arrival(|a| a.bed.packing),
        bed_surface_at_blade_arrival_mm: arrival(|a| 1e3 * a.bed.surface),
        bed_mean_speed_at_blade_arrival_m_per_s: arrival(|a| a.bed.mean_speed),
        bed_max_speed_at_blade_arrival_m_per_s: arrival(|a| a.bed.max_speed),
        blade_arrival_time_s: arrival(|a| a.time),
        blade_height_at_arrival_mm: arrival(|a| 1e3 * a.blade_height),
        cbd_g_per_ml: if bed_height > 0.0 {
            1e-3 * bed_mass / (area * bed_height)
        } else {
            0.0
        },
        mean_axial_force_N: None,
        mean_torque_mNm: None,
        peak_axial_force_N: samples.iter().map(|s| s.axial_force).reduce(f64::max),
        wedged_particles_max: 0,
        wedged_particles_max_time_s: None,
        ft4_samples: samples.len(),
        cycles: Vec::new(),
        stability_index: None,
        flow_rate_index: None,
        bfe_experiment_mJ: experiment.map(|x| 1e3 * x.energy.bfe),
        plots: None,
    };
    let mut csv = String::from(
        "time_s,height_mm,penetration_mm,axial_force_N,force_x_N,force_y_N,force_z_N,force_magnitude_N,\
         torque_mNm,omega_rad_s,energy_mJ,energy_thesis_formula_mJ,energy_gradient_mJ_per_mm,segment,cycle,kind,\
         step_work_mJ\n",
    );
    if let Some(m) = downward_test_means(samples, series.labels, series.bfe_cycle) {
        report.mean_axial_force_N = Some(m.axial_force);
        report.mean_torque_mNm = Some(1e3 * m.torque);
    }
    let (mut cum, mut cum_thesis) = (vec![0.0], vec![0.0]);
    let mut gradient = vec![None; samples.len()];
    if samples.len() >= 2 {
        let e = interval_energies(samples)?;
        let et = thesis_interval_energies(samples, helix_angle)?;
        let moved = |d: Traverse| {
            samples.windows(2).any(|w| {
                matches!(d, Traverse::Down) == (w[1].height < w[0].height)
                    && w[1].height != w[0].height
            })
        };
        if moved(Traverse::Down) {
            report.bfe_mJ = Some(1e3 * traverse_energy(samples, &e, Traverse::Down)?);
            report.bfe_thesis_formula_mJ =
                Some(1e3 * traverse_energy(samples, &et, Traverse::Down)?);
            if series.work.len() == samples.len() {
                let w = intervals_of_running_work(series.work);
                report.bfe_step_work_mJ = Some(1e3 * traverse_energy(samples, &w, Traverse::Down)?);
            }
        }
        if moved(Traverse::Up) {
            let up = traverse_energy(samples, &e, Traverse::Up)?;
            report.upward_energy_mJ = Some(1e3 * up);
            report.se_mJ_per_g = (bed_mass > 0.0).then(|| up / bed_mass);
        }
        if let Some(p) = series.programme {
            let cycles = cycle_energies(p, samples, series.labels, &e, &et)?;
            programme_energies(&mut report, &cycles, series.bfe_cycle, bed_mass);
        }
        gradient = sample_energy_gradient(samples, &e)?;
        // cumulative_energy already starts at 0 at the first sample
        cum = cumulative_energy(&e);
        cum_thesis = cumulative_energy(&et);
    }
    for (k, s) in samples.iter().enumerate() {
        let label = series.labels.get(k);
        csv.push_str(&format!(
            "{:.6},{:.4},{:.4},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6},{:.6e},{:.6e},{:.6e},{},{},{:?},{:.6e}\n",
            s.time,
            1e3 * s.height,
            1e3 * (bed.surface - s.height),
            s.axial_force,
            s.force.x,
            s.force.y,
            s.force.z,
            s.force.length(),
            1e3 * s.torque,
            s.omega,
            1e3 * cum.get(k).copied().unwrap_or(0.0),
            1e3 * cum_thesis.get(k).copied().unwrap_or(0.0),
            gradient[k].unwrap_or(f64::NAN), // J/m = mJ/mm; NaN where the blade did not move
            label.map_or(0, |l| l.segment),
            label.map_or(1, |l| l.cycle),
            label.map_or(SegmentKind::TestDown, |l| l.kind),
            // the running work from the first sample; NaN where it was not recorded
            series.work.get(k).map_or(f64::NAN, |w| {
                1e3 * (w.total() - series.work.first().map_or(0.0, |w0| w0.total()))
            }),
        ));
    }
    write_atomic(&out.join("ft4.csv"), csv.as_bytes())?;
    report.plots = super::plots::write_plots_or_warn(samples, bed.surface, experiment, out);
    Ok(report)
}

/// The console line on the bed: its surface (and the highest top), packing, and its
/// packing and residual motion when the blade arrived.
pub fn bed_line(r: &Ft4Report) -> String {
    let mut line = format!(
        "FT4 bed: surface {:.2} mm (highest top {:.2} mm), packing {:.3}",
        r.bed_surface_mm, r.bed_top_max_mm, r.bed_packing_fraction
    );
    match (
        r.bed_packing_at_blade_arrival,
        r.bed_surface_at_blade_arrival_mm,
        r.bed_mean_speed_at_blade_arrival_m_per_s,
        r.bed_max_speed_at_blade_arrival_m_per_s,
    ) {
        (Some(p), Some(h), Some(v), Some(vmax)) => line.push_str(&format!(
            "; when the blade arrived: packing {p:.3}, surface {h:.2} mm, particle speed mean {:.3} mm/s, max {:.3} mm/s",
            1e3 * v,
            1e3 * vmax
        )),
        _ => line.push_str("; the blade never touched the bed"),
    }
    line
}

/// The lines the CLI prints after an FT4 run: BFE, the bed, SE, a programme's cycles,
/// SI / FRI, the experiment's BFE, where the series and plots are.
pub fn console_lines(f: &Ft4Report, out: &Path) -> Vec<String> {
    let mut lines = Vec::new();
    if let (Some(bfe), Some(thesis)) = (f.bfe_mJ, f.bfe_thesis_formula_mJ) {
        lines.push(format!(
            "FT4: BFE = {bfe:.1} mJ (thesis eq. 3.8 formula: {thesis:.1} mJ), bed {:.2} g, CBD {:.3} g/ml",
            f.bed_mass_g, f.cbd_g_per_ml
        ));
    }
    lines.push(bed_line(f));
    if let Some(se) = f.se_mJ_per_g {
        lines.push(format!("FT4: SE = {se:.2} mJ/g"));
    }
    if f.cycles.len() > 1 {
        for c in &f.cycles {
            lines.push(format!(
                "FT4 cycle {}: {} at {:.0} mm/s, {:.1} mJ",
                c.index, c.kind, c.tip_speed, c.energy_mJ
            ));
        }
    }
    if let Some(si) = f.stability_index {
        lines.push(format!("FT4: stability index SI = E7/E1 = {si:.3}"));
    }
    if let Some(fri) = f.flow_rate_index {
        lines.push(format!("FT4: flow rate index FRI = E11/E8 = {fri:.3}"));
    }
    if let Some(x) = f.bfe_experiment_mJ {
        lines.push(format!("FT4: experiment BFE = {x:.1} mJ (same formula)"));
    }
    lines.push(format!(
        "FT4 series (force, torque, energy against height): {}",
        out.join("ft4.csv").display()
    ));
    if let Some(dir) = &f.plots {
        lines.push(format!("plots: {dir}"));
    }
    lines
}

/// Fills BFE (the designated or first downward test), SE (the first upward test over the
/// bed mass), the cycle list and SI / FRI from a programme's test energies.
fn programme_energies(
    report: &mut Ft4Report,
    cycles: &[CycleEnergy],
    bfe_cycle: Option<u32>,
    bed_mass: f64,
) {
    let down = cycles
        .iter()
        .find(|c| c.kind == SegmentKind::TestDown && bfe_cycle.is_none_or(|k| c.cycle == k));
    report.bfe_mJ = down.map(|c| 1e3 * c.energy);
    report.bfe_thesis_formula_mJ = down.map(|c| 1e3 * c.energy_thesis_formula);
    let up = cycles.iter().find(|c| c.kind == SegmentKind::TestUp);
    report.upward_energy_mJ = up.map(|c| 1e3 * c.energy);
    report.se_mJ_per_g = up.and_then(|c| (bed_mass > 0.0).then(|| c.energy / bed_mass));
    report.cycles = cycles.iter().map(Ft4CycleReport::from).collect();
    report.stability_index = stability_index(cycles);
    report.flow_rate_index = flow_rate_index(cycles);
}
