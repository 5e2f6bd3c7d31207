//! powdersim: the facade crate — scenario schema and loading, building an app from a
//! scenario, the run driver, `check` and `bench`. The `powdersim` binary is a thin CLI
//! over these.

pub mod app;
pub mod bench;
pub mod bench_costs;
pub mod bench_scene;
pub mod calibrate;
pub mod check;
pub mod fill_checkpoint;
pub mod gfx_import;
pub mod guards;
pub mod io;
pub mod lowess;
pub mod mesh_cmd;
pub mod numfmt;
pub mod outputs;
pub mod plot;
pub mod render;
pub mod restart_file;
pub mod resume;
pub mod run;
pub mod scenario;
pub mod simulation;
pub mod stability;
pub mod study;
pub mod sweep;
pub mod testers;
pub mod workers;

pub use powdersim_plugins as plugins;
pub use powdersim_systems as systems;
