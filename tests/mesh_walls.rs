//! Acceptance tests of issue 3 (DESIGN.md §6): mesh walls behave like the analytic
//! surfaces they tessellate, a concave corner holds a particle with two contacts, and a
//! rotating mesh body pushes with the velocity of its contact point (ω × r).
//!
//! Meshes are written as OBJ files by hand with `{:?}` formatting (shortest round-trip
//! representation of each f64), so the vertices the engine reads are bit-identical to the
//! ones built here. They go to absolute temporary paths (relative paths resolve against the
//! scenario path).

mod common;
use common::*;
use powdersim::scenario::MotionSpec as Motion;
use powdersim::scenario::{DtSpec, PoseSpec, Scenario, WallShape, WallSpec};
use powdersim::systems::contact::lsd::collision_time;
use powdersim::systems::neighbour::system::ContactLists;
use powdersim::systems::resources::Integrator;
use powdersim::systems::walls::{BodyLoad, WallBody};
use powdersim::systems::Vec3;
use std::path::PathBuf;

const R: f64 = 1e-3;
const RHO: f64 = 2500.0;
const KN: f64 = 1e5;
const G: f64 = 9.81;

fn mass(r: f64) -> f64 {
    RHO * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3)
}

/// Writes `vertices`/`triangles` (0-based) as an OBJ with full f64 precision; returns its
/// absolute path.
fn write_obj(name: &str, vertices: &[Vec3], triangles: &[[u32; 3]]) -> PathBuf {
    use std::fmt::Write;
    let mut s = String::new();
    for v in vertices {
        writeln!(s, "v {:?} {:?} {:?}", v.x, v.y, v.z).unwrap();
    }
    for t in triangles {
        writeln!(s, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1).unwrap();
    }
    // unique per call: tests run in parallel and each removes its own file
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let path = std::env::temp_dir().join(format!(
        "powdersim_mesh_walls_{}_{call}_{name}.obj",
        std::process::id()
    ));
    std::fs::write(&path, s).unwrap();
    path
}

/// The square [-half, half]² at z = 0 as an n×n grid of squares, each split in two along
/// its (x+, y+) diagonal (2 n² triangles, normals +z).
fn floor_obj(n: usize, half: f64) -> PathBuf {
    let h = 2.0 * half / n as f64;
    let coord = |k: usize| {
        if 2 * k == n {
            0.0
        } else {
            -half + h * k as f64
        }
    };
    let mut v = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            v.push(Vec3::new(coord(i), coord(j), 0.0));
        }
    }
    let id = |i: usize, j: usize| (j * (n + 1) + i) as u32;
    let mut t = Vec::new();
    for j in 0..n {
        for i in 0..n {
            t.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            t.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
    write_obj(&format!("floor{n}"), &v, &t)
}

/// A mesh wall of material "w" read from `file` (metres).
fn mesh_wall(file: &std::path::Path) -> WallSpec {
    WallSpec {
        name: "mesh".into(),
        material: "w".into(),
        shape: WallShape::Mesh {
            file: file.to_str().unwrap().into(),
            scale: 1.0,
        },
        pose: Default::default(),
        motion: Default::default(),
        after_fill: false,
    }
}

/// One particle with spin, the given walls and gravity, dt = t_col/50.
fn one_particle(
    x: Vec3,
    v: Vec3,
    w: Vec3,
    walls: Vec<WallSpec>,
    gravity: Option<Vec3>,
    e: f64,
    mu: f64,
) -> Scenario {
    let mut p = particle(x, v, R);
    p.angular_velocity = w;
    let m = material(RHO, KN, e, mu);
    scenario(
        m.clone(),
        m,
        vec![p],
        walls,
        gravity,
        Integrator::Gfx,
        DtSpec::CollisionFraction(50.0),
    )
}

/// The only particle's (position, velocity, spin).
fn state(sim: &mut powdersim::run::Simulation) -> (Vec3, Vec3, Vec3) {
    let s = states(sim);
    (s[0].1, s[0].2, s[0].3)
}

/// Contacts of particle slot 0 with wall body 0 (0 if not listed).
fn contact_count(sim: &mut powdersim::run::Simulation) -> u8 {
    let l = &sim.world().resource::<ContactLists>().walls;
    if l.row_start.len() < 2 {
        return 0;
    }
    l.row(0)
        .filter(|&k| l.wall[k] == 0)
        .map(|k| l.history[k].count)
        .sum()
}

/// Total force of the particles on the body named `name`.
fn body_force(sim: &mut powdersim::run::Simulation, name: &str) -> Vec3 {
    let w = sim.world();
    w.query::<(&WallBody, &BodyLoad)>()
        .iter(w)
        .find(|(b, _)| b.name == name)
        .map(|(_, l)| l.force)
        .expect("body")
}

/// Drops the sphere at `(x, y)` onto `wall`, returns the (velocity, spin) after the bounce.
fn drop_on(wall: WallSpec, x: f64, y: f64) -> (Vec3, Vec3) {
    let s = one_particle(
        Vec3::new(x, y, R + 2e-6),
        Vec3::new(0.05, 0.0, -0.1),
        Vec3::new(30.0, -50.0, 20.0),
        vec![wall],
        Some(Vec3::new(0.0, 0.0, -G)),
        0.5,
        0.3,
    );
    let mut sim = simulation(s);
    let steps = (1.2e-4 / dt(&sim)).ceil() as usize;
    for _ in 0..steps {
        sim.step();
    }
    let (_, v, w) = state(&mut sim);
    (v, w)
}

/// A 2, 200 and 20 000 triangle floor bounces a spinning, sliding sphere exactly as the
/// analytic plane does, landing inside a face, on a diagonal edge and on a vertex.
#[test]
fn mesh_floor_bounce_matches_analytic_plane() {
    let half = 5e-3;
    for n in [1usize, 10, 100] {
        let file = floor_obj(n, half);
        let h = 2.0 * half / n as f64;
        // face interior; on the diagonal edge of a cell; on the grid vertex at the origin
        // (for n = 1 the origin is the midpoint of the single diagonal)
        for (label, x, y) in [
            ("face", 0.37 * h, 0.21 * h),
            ("edge", 0.37 * h, 0.37 * h),
            ("vertex", 0.0, 0.0),
        ] {
            let (vp, wp) = drop_on(plane(Vec3::ZERO, Vec3::Z), x, y);
            let (vm, wm) = drop_on(mesh_wall(&file), x, y);
            let speed = vp.length();
            let dv = (vm - vp).length() / speed;
            let dw = (wm - wp).length() * R / speed;
            println!(
                "n={n:3} {label:6}: v_plane={vp:?} w_plane={wp:?} |dv|/|v|={dv:.2e} R|dw|/|v|={dw:.2e}"
            );
            // the bounce happened and the tangential law acted on the spin
            assert!(vp.z > 0.0, "no bounce");
            assert!((wp - Vec3::new(30.0, -50.0, 20.0)).length() > 1.0);
            assert!(dv < 1e-9 && dw < 1e-9, "n={n} {label}: dv={dv:e} dw={dw:e}");
        }
        let _ = std::fs::remove_file(file);
    }
}

/// On the 20 000-triangle floor a sphere resting over a vertex loads the floor with
/// exactly m g, and one rolling without slip across many seams keeps m g and its speed;
/// rolling down an incline (loaded tangential spring) it matches the analytic plane.
#[test]
fn resting_and_rolling_on_a_tessellated_floor_feel_m_g() {
    let file = floor_obj(100, 5e-3);
    let m = mass(R);
    let mg = m * G;
    let delta = mg / KN;
    let gravity = Some(Vec3::new(0.0, 0.0, -G));

    // resting over the grid vertex at the origin (8 triangles meet there)
    let s = one_particle(
        Vec3::new(0.0, 0.0, R - delta),
        Vec3::ZERO,
        Vec3::ZERO,
        vec![mesh_wall(&file)],
        gravity,
        0.5,
        0.3,
    );
    let mut sim = simulation(s);
    let mut worst = 0.0f64;
    for step in 0..2000 {
        sim.step();
        let fz = -body_force(&mut sim, "mesh").z;
        let err = (fz - mg).abs() / mg;
        worst = worst.max(err);
        assert!(err < 1e-6, "resting step {step}: F={fz:e} mg={mg:e}");
        assert_eq!(contact_count(&mut sim), 1, "resting step {step}");
    }
    println!("resting: mg={mg:e} N, worst |F_z - mg|/mg = {worst:.2e} over 2000 steps");

    // rolling without slip at 0.05 m/s along a direction 20° off the grid, from the vertex
    let v0 = 0.05;
    let a = 20f64.to_radians();
    let dir = Vec3::new(a.cos(), a.sin(), 0.0);
    let s = one_particle(
        Vec3::new(0.0, 0.0, R - delta),
        dir * v0,
        Vec3::Z.cross(dir) * (v0 / R),
        vec![mesh_wall(&file)],
        gravity,
        0.5,
        0.3,
    );
    let mut sim = simulation(s);
    let steps = (0.02 / dt(&sim)).ceil() as usize;
    let (mut worst_f, mut worst_v) = (0.0f64, 0.0f64);
    for step in 0..steps {
        sim.step();
        let fz = -body_force(&mut sim, "mesh").z;
        let (_, v, _) = state(&mut sim);
        let ef = (fz - mg).abs() / mg;
        let ev = (v - dir * v0).length() / v0;
        worst_f = worst_f.max(ef);
        worst_v = worst_v.max(ev);
        assert!(ef < 1e-6, "rolling step {step}: F={fz:e} mg={mg:e}");
        assert!(ev < 1e-6, "rolling step {step}: v={v:?}");
        assert_eq!(contact_count(&mut sim), 1, "rolling step {step}");
    }
    let (x, _, _) = state(&mut sim);
    let seams_x = (x.x / 1e-4).floor() as i64;
    println!(
        "rolling: {steps} steps, travelled to {x:?} (≈{seams_x} x-seams plus y-seams and diagonals), \
         worst |F_z - mg|/mg = {worst_f:.2e}, worst |v - v0|/v0 = {worst_v:.2e}"
    );
    assert!(x.x > 0.9e-3, "did not cross many seams: {x:?}");

    // the same roll down a 10° incline (gravity tilted along the roll): static friction
    // now holds a loaded tangential spring (2/7 m g sin θ); losing it at a seam would let
    // the sphere slip. Mesh and analytic plane must agree at every step.
    let th = 10f64.to_radians();
    let g = dir * (G * th.sin()) - Vec3::Z * (G * th.cos());
    let x0 = Vec3::new(0.0, 0.0, R - mg * th.cos() / KN);
    let run = |wall: WallSpec| {
        let s = one_particle(
            x0,
            dir * v0,
            Vec3::Z.cross(dir) * (v0 / R),
            vec![wall],
            Some(g),
            0.5,
            0.3,
        );
        simulation(s)
    };
    let mut mesh = run(mesh_wall(&file));
    let mut flat = run(plane(Vec3::ZERO, Vec3::Z));
    let steps = (0.02 / dt(&mesh)).ceil() as usize;
    let (mut worst_v, mut worst_f) = (0.0f64, 0.0f64);
    for step in 0..steps {
        mesh.step();
        flat.step();
        let (_, vm, wm) = state(&mut mesh);
        let (_, vp, wp) = state(&mut flat);
        let ev = ((vm - vp).length() + (wm - wp).length() * R) / vp.length();
        let (fm, fp) = (
            body_force(&mut mesh, "mesh"),
            body_force(&mut flat, "plane"),
        );
        let ef = (fm - fp).length() / fp.length();
        worst_v = worst_v.max(ev);
        worst_f = worst_f.max(ef);
        assert!(
            ev < 1e-6 && ef < 1e-6,
            "incline step {step}: ev={ev:e} ef={ef:e}"
        );
    }
    let (x, v, w) = state(&mut mesh);
    let t = steps as f64 * dt(&mesh);
    let a_rolling = 5.0 / 7.0 * G * th.sin();
    let slip = (v + w.cross(-Vec3::Z * R)).length();
    println!(
        "incline: travelled to {x:?}, |v|={:.6} (v0 + 5/7 g sinθ t = {:.6}), slip speed {slip:.2e}, \
         worst mesh-vs-plane: velocity {worst_v:.2e}, floor force {worst_f:.2e}",
        v.length(),
        v0 + a_rolling * t
    );
    // it rolled without slip at the rolling acceleration across the seams (measured with
    // the spring history dropped at every step: slip 1.05e-5 m/s, speed +4e-5 relative)
    let ea = (v.length() - (v0 + a_rolling * t)).abs() / v.length();
    println!("incline: |v - (v0 + 5/7 g sinθ t)|/|v| = {ea:.2e}");
    assert!(slip < 1e-6 * v0, "slip {slip:e}");
    assert!(ea < 1e-6, "speed off the rolling law by {ea:e}");
    assert!(x.x > 1.0e-3);
    let _ = std::fs::remove_file(file);
}

/// Runs the corner case for 20 000 steps with `walls` (wall at distance `wall_r` from the
/// axis along azimuth `phi`), asserting two contacts at every step (two entries of one
/// contact each when `two_entries`, else one entry with two); returns (final, equilibrium).
fn corner_run(walls: Vec<WallSpec>, wall_r: f64, phi: f64, two_entries: bool) -> (Vec3, Vec3) {
    // gravity tilted 10° towards the wall (a tilted vessel) so the corner is an equilibrium
    let tilt = 10f64.to_radians();
    let radial = Vec3::new(phi.cos(), phi.sin(), 0.0);
    let g = radial * (G * tilt.sin()) - Vec3::Z * (G * tilt.cos());
    let m = mass(R);
    let (db, dw) = (m * G * tilt.cos() / KN, m * G * tilt.sin() / KN);
    // start 1.5× deeper than the equilibrium overlaps: the particle must settle there
    let x0 = radial * (wall_r - R + 1.5 * dw) + Vec3::Z * (R - 1.5 * db);
    let x_eq = radial * (wall_r - R + dw) + Vec3::Z * (R - db);
    let s = one_particle(x0, Vec3::ZERO, Vec3::ZERO, walls, Some(g), 0.5, 0.3);
    let mut sim = simulation(s);
    for step in 0..20_000 {
        sim.step();
        let l = &sim.world().resource::<ContactLists>().walls;
        let counts: Vec<u8> = l.row(0).map(|k| l.history[k].count).collect();
        if two_entries {
            assert_eq!(counts, vec![1, 1], "analytic step {step}");
        } else {
            assert_eq!(counts, vec![2], "mesh step {step}");
        }
    }
    let (x, _, _) = state(&mut sim);
    (x, x_eq)
}

/// A particle in the base–wall corner of the meshed FT4 vessel keeps exactly two contacts
/// in its vessel entry and settles at the equilibrium overlaps over 20 000 steps, exactly as
/// with an analytic floor + cylinder (gravity tilted 10° towards the wall so the corner is
/// an equilibrium: with vertical gravity nothing presses the particle on the wall).
#[test]
fn particle_in_the_vessel_corner_is_held_by_two_contacts() {
    let vp = powdersim::testers::ft4::geometry::VesselParams::default();
    let n = vp.segments as f64;
    // the middle of the first wall facet (vertices at azimuths 2πi/n, radius D/2)
    let phi = std::f64::consts::PI / n;
    let facet_r = vp.inner_diameter / 2.0 * phi.cos();
    let vessel = WallSpec {
        name: "vessel".into(),
        material: "w".into(),
        shape: WallShape::Ft4Vessel(Default::default()),
        pose: PoseSpec::default(),
        motion: Motion::Fixed,
        after_fill: false,
    };
    let (xm, xem) = corner_run(vec![vessel], facet_r, phi, false);
    // the analytic pair, the cylinder through the facet's mid-line
    let mut floor = plane(Vec3::ZERO, Vec3::Z);
    floor.name = "floor".into();
    let cyl = WallSpec {
        name: "cyl".into(),
        material: "w".into(),
        shape: WallShape::CylinderInside {
            base: Vec3::ZERO,
            axis: Vec3::Z,
            radius: facet_r,
            height: vp.height,
        },
        pose: PoseSpec::default(),
        motion: Motion::Fixed,
        after_fill: false,
    };
    let (xa, xea) = corner_run(vec![floor, cyl], facet_r, phi, true);
    let (dm, da) = ((xm - xem).length(), (xa - xea).length());
    let delta = mass(R) * G / KN;
    println!(
        "corner: after 20000 steps |x - x_eq| mesh {dm:.3e} m, analytic {da:.3e} m, \
         |x_mesh - x_analytic| = {:.3e} m (m g/kn = {delta:.3e} m)",
        (xm - xa).length()
    );
    // neither sinks into a surface: both settle at the frictionless equilibrium overlaps
    // to 5 % of m g/kn (static friction holds a small preload: 1 % measured), and mesh and
    // analytic agree to 1e-3 of m g/kn
    assert!(dm < 0.05 * delta && da < 0.05 * delta);
    assert!((xm - xa).length() < 1e-3 * delta);
}

/// A plate rotating about z through its inner end at ω hits a resting particle: it leaves
/// with normal velocity (1 + ε) ω ρ. The wall has infinite mass and its surface at the
/// contact point moves at ω × r, whose normal component is ω ρ (ρ: the contact point's
/// distance along the plate from the axis); in the wall's frame the particle arrives at
/// ω ρ and leaves at ε ω ρ, so in the lab it leaves at (1 + ε) ω ρ along the normal.
#[test]
fn rotating_paddle_pushes_with_the_contact_point_velocity() {
    let (len, half_t, half_h) = (10e-3, 0.375e-3, 1.5e-3);
    let mut v = Vec::new();
    for &z in &[-half_h, half_h] {
        for &(x, y) in &[(0.0, -half_t), (len, -half_t), (len, half_t), (0.0, half_t)] {
            v.push(Vec3::new(x, y, z));
        }
    }
    // box faces (outward): bottom, top, then the four sides
    let t = vec![
        [0, 2, 1],
        [0, 3, 2],
        [4, 5, 6],
        [4, 6, 7],
        [0, 1, 5],
        [0, 5, 4],
        [1, 2, 6],
        [1, 6, 5],
        [2, 3, 7],
        [2, 7, 6],
        [3, 0, 4],
        [3, 4, 7],
    ];
    let file = write_obj("paddle", &v, &t);
    let (omega, rho) = (20.0, 5e-3);
    let gap = 0.05e-3;
    // particle centre at distance rho from the axis, `gap` ahead of the +y face
    let th0 = ((half_t + R + gap) / rho).asin();
    let x0 = Vec3::new(rho * th0.cos(), rho * th0.sin(), 0.0);
    // radial coordinate of the face contact point when the contact starts
    let rho_c = (rho * rho - (half_t + R).powi(2)).sqrt();
    // ε = 0.9 is the asked case. The plate's pose alone pushes the particle, and at ε = 0.9
    // the damping term is too weak for the wall velocity in it to matter (measured: with
    // ω × r removed from the contact velocity the ε = 0.9 result moves by 0.5 % only);
    // at ε = 0.5 a wrong wall velocity leaves the particle stuck to the plate (1·ω ρ).
    for e in [0.9, 0.5] {
        let mut wall = mesh_wall(&file);
        wall.motion = Motion::Constant {
            linear: Vec3::ZERO,
            angular: Vec3::Z * omega,
        };
        let mut s = one_particle(x0, Vec3::ZERO, Vec3::ZERO, vec![wall], None, e, 0.0);
        // GFX overestimates ε near 1 (≈ +3 % on ε at t_col/50, measured): a finer step keeps
        // the integrator's error well inside the 2 % the wall velocity is held to
        s.time.dt = DtSpec::CollisionFraction(200.0);
        let mut sim = simulation(s);
        let h = dt(&sim);
        let t_col = collision_time(e, mass(R), KN);
        let max_steps = ((gap / (omega * rho_c) + 5.0 * t_col) / h) as usize;
        let expected = (1.0 + e) * omega * rho_c;
        let (mut touched, mut steps) = (false, 0usize);
        while steps < max_steps {
            sim.step();
            steps += 1;
            let c = contact_count(&mut sim);
            if c > 0 {
                touched = true;
            } else if touched {
                break;
            }
        }
        assert!(touched, "no collision");
        let (_, vel, _) = state(&mut sim);
        let ang = omega * steps as f64 * h;
        let normal = Vec3::new(-ang.sin(), ang.cos(), 0.0);
        let vn = vel.dot(normal);
        let rel = (vn - expected).abs() / expected;
        println!(
            "paddle e={e}: after {steps} steps (contact {}), v={vel:?}, v_n={vn:.6} m/s, \
             (1+e) w rho_c={expected:.6} m/s, rel err={rel:.3e}, t_col={t_col:.3e} s",
            if contact_count(&mut sim) > 0 {
                "still on"
            } else {
                "ended"
            }
        );
        assert!(rel < 0.02, "e={e}: v_n={vn} expected={expected}");
    }
    let _ = std::fs::remove_file(file);
}
