//! Contact laws (pure functions) and the contact passes that apply them.

pub mod lsd;
pub mod pass;
pub mod system;
