//! External forces. Gravity has no pass of its own: the store refresh starts every
//! particle's force at m g when the [`Gravity`](crate::resources::Gravity) resource is
//! present (see [`crate::neighbour::system::refresh_store_and_lists`]). Further body
//! forces add into `Force` in `StepSet::ExternalForces`.
