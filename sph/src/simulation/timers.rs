//! The solver's stage timers: which stage of a step each measured interval belongs to,
//! under the common stage names of [`ecap_scene::timers::stage`].

/// Indices of the solver's stage timers.
#[derive(Clone, Copy)]
pub(super) enum Stage {
    Search = 0,
    Stress = 1,
    Assembly = 2,
    Contact = 3,
    Integrate = 4,
}

/// The common names of the stages, in [`Stage`] order.
pub(super) const STAGE_NAMES: [&str; 5] = [
    ecap_scene::timers::stage::SEARCH,
    ecap_scene::timers::stage::STRESS,
    ecap_scene::timers::stage::ASSEMBLY,
    ecap_scene::timers::stage::CONTACT,
    ecap_scene::timers::stage::INTEGRATE,
];
