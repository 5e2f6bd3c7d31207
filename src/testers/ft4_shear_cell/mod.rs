//! The FT4 rotational shear cell (ASTM D7891): its analysis so far — the yield locus
//! through the shear points, the Mohr circles, cohesion, unconfined yield strength,
//! major principal stress, flow function and angles of internal friction
//! ([`yield_locus`], pure functions with hand-computed tests). The tester that shears
//! a consolidated bed with the bladed head is not built yet (issue 15, item 3).

pub mod yield_locus;
