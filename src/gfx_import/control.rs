//! GFX `Control.in`: one entry per data line, in the fixed order of the thesis's
//! appendix A.1 (define, initialize, solve, export).

use super::lines::Reader;
use super::GfxError;

/// One particle group of the initialization section.
#[derive(Clone, Debug, PartialEq)]
pub struct GfxGroup {
    /// Size distribution: 1 = constant (uniform in the radius range), 2 = Rosin–Rammler.
    pub size_distribution: i64,
    /// Number fraction of the group.
    pub fraction: f64,
    /// GFX material index.
    pub material: i64,
    /// Particle type (1 = solid sphere).
    pub kind: i64,
    /// Radius range (lower, upper), m.
    pub radius: [f64; 2],
    /// Line of the material/type entry.
    pub material_line: usize,
}

/// The values of a `Control.in` that the import maps or reports.
#[derive(Clone, Debug, PartialEq)]
pub struct ControlFile {
    /// Particle spin enabled.
    pub spin: bool,
    /// Rolling friction enabled (→ `physics.rolling_resistance`).
    pub rolling: bool,
    /// Cohesive forces enabled (→ `physics.cohesion`).
    pub cohesion: bool,
    /// Gravity, m/s².
    pub gravity: [f64; 3],
    /// Bounding box source: 1 = geometry file, 2 = the limits below.
    pub box_source: i64,
    /// Bounding box limits (x, y, z as (min, max)), m.
    pub box_limits: [[f64; 2]; 3],
    /// Particle initialization: 1 = read, 2 = create, 3 = read + create.
    pub particle_init: i64,
    /// Line of the particle initialization.
    pub particle_init_line: usize,
    /// Velocity of created particles, m/s.
    pub created_velocity: [f64; 3],
    /// Colour index of created particles.
    pub created_colour: i64,
    /// Maximum number of particles created.
    pub max_particles: i64,
    /// Line of the particle count.
    pub max_particles_line: usize,
    /// Container shape: 1 = box, 2 = cylinder.
    pub container_shape: i64,
    /// Centre of the box/cylinder cross-section and start of stacking, m.
    pub centre: [f64; 3],
    /// Box side lengths, m.
    pub box_sides: [f64; 3],
    /// Cylinder radius and length, m.
    pub cylinder: [f64; 2],
    /// The particle groups.
    pub groups: Vec<GfxGroup>,
    /// Simulated duration, s.
    pub duration: f64,
    /// Initial time step, s (< 0: GFX calculates it).
    pub dt: f64,
    /// Near-neighbour update interval, steps (< 0: GFX calculates it).
    pub neighbour_update: i64,
    /// Time integration scheme (1 = first order).
    pub integration: i64,
    /// Logfile export interval, s.
    pub log_interval: f64,
    /// Restart export interval, s.
    pub restart_interval: f64,
    /// Unsupported settings that are switched on or differ from what powdersim does.
    pub unsupported: Vec<String>,
    /// Settings changed on the way in (the output says what was used instead).
    pub warnings: Vec<String>,
}

/// The switches of section 2.1 after the contact model, in file order: (name, the plugin
/// that will take it or why it is unsupported; empty for the supported ones), reported
/// when on.
const SWITCHES: [(&str, &str); 10] = [
    ("2D computation", "unsupported (powdersim is 3D only)"),
    ("particle clustering", "unsupported (no clustering plugin)"),
    ("particle spin", ""),
    ("rolling friction", ""),
    ("cohesive forces", ""),
    ("particle bonding", "unsupported (no bond plugin)"),
    ("fluid damping", "unsupported (no fluid plugin)"),
    ("fluid buoyancy", "unsupported (no fluid plugin)"),
    ("particle growth", "unsupported (no growth plugin)"),
    ("particle interaction", ""),
];

fn arr3(v: &[f64]) -> [f64; 3] {
    [v[0], v[1], v[2]]
}

/// Parses the text of a `Control.in` file named `file` (used in messages).
pub fn parse_control_in(text: &str, file: &str) -> Result<ControlFile, GfxError> {
    let mut r = Reader::new(text, file);
    let mut unsupported = Vec::new();
    let mut warnings = Vec::new();
    r.num("the version number")?;
    let (l, model) = r.int("the contact model (1 = spring-dashpot)")?;
    if model != 1 {
        return Err(r.error(
            l,
            format!("contact model {model} is not supported; use 1 (spring-dashpot)"),
        ));
    }
    let mut spin = true;
    let (mut rolling, mut cohesion) = (false, false);
    for (name, note) in SWITCHES {
        let (l, on) = r.flag(&format!("`{name} enabled` (T/F)"))?;
        match name {
            "particle spin" => spin = on,
            "particle interaction" if !on => {
                return Err(r.error(
                    l,
                    "particle interaction disabled (F) is not supported; set it to T".into(),
                ))
            }
            "rolling friction" => rolling = on,
            "cohesive forces" => cohesion = on,
            _ if on && !note.is_empty() => {
                unsupported.push(format!("{file}:{l}: {name} enabled = T: {note}"))
            }
            _ => {}
        }
    }
    let (_, g) = r.nums("the (x,y,z) components of gravity", 3)?;
    r.nums("the (x,y,z) fluid velocity", 3)?;
    r.num("the fluid density")?;
    r.num("the fluid viscosity")?;
    r.num("the fluid damping coefficient")?;
    let (l, extra) = r.int("the additional number of materials")?;
    if extra != 0 {
        return Err(r.error(
            l,
            format!("{extra} additional materials in Control.in are not supported; put every material in Material.in and set this to 0"),
        ));
    }
    let (_, box_source) = r.int("the bounding box source (1 = geometry file, 2 = below)")?;
    let (l, status) = r.int("the bounding box status (0 fixed, 1 updated, 2 periodic)")?;
    if status != 0 {
        unsupported.push(format!(
            "{file}:{l}: bounding box status {status}: unsupported (powdersim's domain box is fixed)"
        ));
    }
    let mut box_limits = [[0.0; 2]; 3];
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        let (_, v) = r.nums(
            &format!("the min & max {axis} limits of the bounding box"),
            2,
        )?;
        box_limits[k] = [v[0], v[1]];
    }
    let (l, per) = r.ints("the (x,y,z) periodicity flags", 3)?;
    if per.iter().any(|&p| p != 0) {
        unsupported.push(format!("{file}:{l}: periodic boundaries: unsupported"));
    }
    let (particle_init_line, particle_init) =
        r.int("the particle initialization (1 read, 2 create, 3 both)")?;
    let (_, v) = r.nums("the (x,y,z) created particle velocity", 3)?;
    let created_velocity = arr3(&v);
    let (l, w) = r.nums("the (x,y,z) created particle spin", 3)?;
    if w.iter().any(|&x| x != 0.0) {
        unsupported.push(format!(
            "{file}:{l}: initial spin of created particles: unsupported (they start at rest)"
        ));
    }
    r.flag("`read particle velocity & spin re-initialized` (T/F)")?;
    let (_, created_colour) = r.int("the created particle colour index")?;
    r.flag("`read particle colour re-initialized` (T/F)")?;
    let (max_particles_line, max_particles) = r.int("the maximum number of particles created")?;
    let (_, container_shape) = r.int("the container shape (1 box, 2 cylinder)")?;
    let (l, stacking) = r.int("the stacking direction (1 x, 2 y, 3 z)")?;
    if stacking != 3 {
        return Err(r.error(
            l,
            format!("stacking direction {stacking} is not supported; use 3 (z, against gravity)"),
        ));
    }
    let (_, c) = r.nums("the centre coordinates of the box/cylinder", 3)?;
    let (_, s) = r.nums("the side lengths of the box", 3)?;
    let (_, cyl) = r.nums("the radius and length of the cylinder", 2)?;
    let (l, random) = r.flag("`random component added` (T/F)")?;
    if !random {
        warnings.push(format!(
            "{file}:{l}: random component = F: powdersim's fill always jitters positions (fixed by the scenario seed)"
        ));
    }
    let (l, ngroups) = r.int("the number of particle groups")?;
    if ngroups < 1 {
        return Err(r.error(l, "the number of particle groups must be at least 1".into()));
    }
    let mut groups = Vec::new();
    for gi in 1..=ngroups {
        let (_, sd) = r.nums(
            &format!("group {gi}: size distribution and number fraction"),
            2,
        )?;
        let (ml, mt) = r.ints(&format!("group {gi}: material and type"), 2)?;
        let (rl, rad) = r.nums(&format!("group {gi}: radius range (lower & upper)"), 2)?;
        if !(rad[0] > 0.0 && rad[1] >= rad[0]) {
            return Err(r.error(
                rl,
                format!(
                    "group {gi}: radius range {} {} must satisfy 0 < lower ≤ upper",
                    rad[0], rad[1]
                ),
            ));
        }
        groups.push(GfxGroup {
            size_distribution: sd[0] as i64,
            fraction: sd[1],
            material: mt[0],
            kind: mt[1],
            radius: [rad[0], rad[1]],
            material_line: ml,
        });
    }
    r.int("the particle growth update interval")?;
    r.nums("the growth overlap limits", 2)?;
    r.nums("the growth factors", 2)?;
    r.nums("the desired particle radius range", 2)?;
    let (_, duration) = r.num("the time duration of the simulation [s]")?;
    let (_, dt) = r.num("the initial timestep [s]")?;
    let (_, neighbour_update) = r.int("the near neighbour list update interval (timesteps)")?;
    let (l, nl) = r.int("the near neighbour list type (1 = cartesian grid)")?;
    if nl != 1 {
        warnings.push(format!(
            "{file}:{l}: near neighbour list type {nl}: powdersim always uses its cell grid"
        ));
    }
    let (_, integration) = r.int("the time integration scheme (1 = first order)")?;
    r.int("the parallel partitioning direction")?;
    r.flag("`check status of particles` (T/F)")?;
    r.flag("`check for discarded particles` (T/F)")?;
    let (l, vis) = r.num("the visualization export interval [s]")?;
    unsupported.push(format!(
        "{file}:{l}: visualization export every {vis} s (OpenDX/Ensight files) and the 5.2–5.4 visualization quantities: unsupported (powdersim writes log.csv, timing.csv and restart files)"
    ));
    let (_, log_interval) = r.num("the logfile export interval [s]")?;
    let (_, restart_interval) = r.num("the restart export interval [s]")?;
    read_export_tail(&mut r, &mut unsupported, &mut warnings);
    Ok(ControlFile {
        spin,
        rolling,
        cohesion,
        gravity: arr3(&g),
        box_source,
        box_limits,
        particle_init,
        particle_init_line,
        created_velocity,
        created_colour,
        max_particles,
        max_particles_line,
        container_shape,
        centre: arr3(&c),
        box_sides: arr3(&s),
        cylinder: [cyl[0], cyl[1]],
        groups,
        duration,
        dt,
        neighbour_update,
        integration,
        log_interval,
        restart_interval,
        unsupported,
        warnings,
    })
}

/// Reads the export entries after the restart interval, all unsupported: missing ones
/// are not an error (they change nothing in powdersim).
fn read_export_tail(r: &mut Reader, unsupported: &mut Vec<String>, warnings: &mut Vec<String>) {
    let file = r.file().to_string();
    let mut tail = || -> Result<(), GfxError> {
        let (l, t) = r.num("the temporal data averaging interval [s]")?;
        unsupported.push(format!(
            "{file}:{l}: temporal statistics every {t} s and the angular data averaging: unsupported"
        ));
        r.nums("the angular data averaging start and stop times", 2)?;
        r.int("the visualization file format")?;
        r.flag("`subroutine profiling enabled`")?;
        let (l, bin) = r.flag("`binary restart data`")?;
        if bin {
            unsupported.push(format!(
                "{file}:{l}: binary restart data = T: powdersim writes its own restart format"
            ));
        }
        Ok(())
    };
    if let Err(e) = tail() {
        warnings.push(format!(
            "{}:{}: the export section ends early ({}); its entries are unsupported, so nothing changes",
            e.file, e.line, e.message
        ));
    }
}
