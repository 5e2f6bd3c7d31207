//! The FT4 tester's plugin (blade sampling, the bed the blade meets, particles wedged
//! between blade and wall) and the state it gathers, saved for `run --resume`.

use crate::testers::ft4::analysis::arrival::{record_blade_arrival, Arrival, BladeArrival};
use crate::testers::ft4::analysis::energy::{Ft4Sample, IntervalEnergy};
use crate::testers::ft4::analysis::sampler::{sample_ft4_blade, Ft4Sampler};
use crate::testers::ft4::analysis::wedge::{record_blade_wedging, BladeWedging};
use crate::testers::ft4::programme::{Ft4Programme, SegmentLabel};
use bevy_app::{App, Plugin};
use bevy_ecs::prelude::*;
use powdersim_systems::bed::BedState;
use powdersim_systems::sets::{Step, StepSet};
use powdersim_systems::Vec3;
use serde::{Deserialize, Serialize};

/// The FT4 rheometer tester: samples the blade's height, force and torque every
/// `interval` seconds for the flow-energy report, and measures the bed the blade meets.
#[derive(Clone, Debug)]
pub struct Ft4TesterPlugin {
    /// Index of the blade wall body.
    pub blade: u16,
    /// Sampling interval, s (thesis: 0.005 s).
    pub interval: f64,
    /// The blade's programme, whose segments and cycles label the samples.
    pub programme: Option<Ft4Programme>,
    /// Vessel cross-section for the bed's packing when the blade arrives, m².
    pub vessel_area: f64,
    /// Height of the vessel floor, m.
    pub floor: f64,
}

impl Plugin for Ft4TesterPlugin {
    fn build(&self, app: &mut App) {
        powdersim_plugins::register_plugin_name(app, "ft4_tester");
        app.insert_resource(Ft4Sampler {
            blade: self.blade,
            axis: self.programme.as_ref().map_or(Vec3::Z, |p| p.axis),
            interval: self.interval,
            next: 0.0,
            samples: Vec::new(),
            programme: self.programme.clone(),
            labels: Vec::new(),
            work: IntervalEnergy::default(),
            work_at_sample: Vec::new(),
        });
        app.insert_resource(BladeWedging::default());
        app.insert_resource(BladeArrival {
            area: self.vessel_area,
            floor: self.floor,
            ..Default::default()
        });
        app.insert_resource(Ft4TestBed::default());
        app.add_systems(
            Step,
            (sample_ft4_blade, record_blade_arrival, record_blade_wedging)
                .chain()
                .in_set(StepSet::Statistics),
        );
    }
}

/// The bed the test starts with (after the fill and each split): its mass and state.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq)]
pub struct Ft4TestBed {
    /// Bed mass, kg.
    pub mass: f64,
    /// Surface, top and packing (None: an empty bed).
    pub state: Option<BedState>,
}

/// What the FT4 tester has gathered, as run_state.json keeps it (the field names are
/// those of the files written before the tester had its own module).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Ft4State {
    /// The sampler's samples.
    pub samples: Vec<Ft4Sample>,
    /// One label per sample.
    pub labels: Vec<SegmentLabel>,
    /// The blade's running work, J (absent from files written before it existed).
    #[serde(default)]
    pub work: IntervalEnergy,
    /// The running work at each sample, J.
    #[serde(default)]
    pub work_at_sample: Vec<IntervalEnergy>,
    /// Time of the next sample, s.
    pub sample_next: f64,
    /// The blade-arrival record: samples seen, the bed before, the arrival.
    pub arrival: (usize, Option<Arrival>, Option<Arrival>),
    /// The wedging record.
    pub wedging: Option<BladeWedging>,
    /// Bed mass at the start of the test, kg.
    pub bed_mass: f64,
    /// Bed state at the start of the test.
    pub bed_state: Option<BedState>,
}

impl Ft4State {
    /// The state in `world` now.
    pub fn capture(world: &World) -> Self {
        let sampler = world.get_resource::<Ft4Sampler>();
        let arrival = world.get_resource::<BladeArrival>();
        let bed = world
            .get_resource::<Ft4TestBed>()
            .copied()
            .unwrap_or_default();
        Ft4State {
            samples: sampler.map(|s| s.samples.clone()).unwrap_or_default(),
            labels: sampler.map(|s| s.labels.clone()).unwrap_or_default(),
            work: sampler.map(|s| s.work).unwrap_or_default(),
            work_at_sample: sampler
                .map(|s| s.work_at_sample.clone())
                .unwrap_or_default(),
            sample_next: sampler.map_or(0.0, |s| s.next),
            arrival: arrival.map_or((0, None, None), |a| (a.seen, a.before, a.arrival)),
            wedging: world.get_resource::<BladeWedging>().copied(),
            bed_mass: bed.mass,
            bed_state: bed.state,
        }
    }

    /// Puts the state back into `world`.
    pub fn restore(self, world: &mut World) {
        if let Some(mut sampler) = world.get_resource_mut::<Ft4Sampler>() {
            sampler.samples = self.samples;
            sampler.labels = self.labels;
            sampler.work = self.work;
            sampler.work_at_sample = self.work_at_sample;
            sampler.next = self.sample_next;
        }
        if let Some(mut a) = world.get_resource_mut::<BladeArrival>() {
            (a.seen, a.before, a.arrival) = self.arrival;
        }
        if let (Some(mut w), Some(saved)) = (world.get_resource_mut::<BladeWedging>(), self.wedging)
        {
            *w = saved;
        }
        world.insert_resource(Ft4TestBed {
            mass: self.bed_mass,
            state: self.bed_state,
        });
    }
}
