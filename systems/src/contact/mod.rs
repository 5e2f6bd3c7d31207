//! Contact laws (pure functions) and the contact passes that apply them.

pub mod extra;
pub mod lsd;
pub mod pass;
pub mod rolling;
pub mod system;
pub mod wall_pass;
