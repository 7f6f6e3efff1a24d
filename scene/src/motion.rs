//! Prescribed rigid motion along a line: the speed rises linearly in time to `speed` over
//! `ramp_time`, then stays constant (the piston of every case, the platens of the tests).

/// A linear speed ramp followed by constant speed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Steady speed, mm/s.
    pub speed: f64,
    /// Duration of the linear speed ramp, s (0: a step).
    pub ramp_time: f64,
}

impl Motion {
    /// A wall that does not move.
    pub const FIXED: Motion = Motion { speed: 0.0, ramp_time: 0.0 };

    /// Distance travelled at time `t`, mm.
    pub fn travel(&self, t: f64) -> f64 {
        let tr = self.ramp_time;
        if t < tr { 0.5 * self.speed * t * t / tr } else { self.speed * (t - 0.5 * tr) }
    }

    /// Time at which the travel reaches `travel` mm (inverse of [`Motion::travel`]), s.
    pub fn time_at(&self, travel: f64) -> f64 {
        let tr = self.ramp_time;
        if travel < 0.5 * self.speed * tr {
            (2.0 * travel * tr / self.speed).sqrt()
        } else {
            travel / self.speed + 0.5 * tr
        }
    }

    /// Speed at time `t`, mm/s.
    pub fn velocity(&self, t: f64) -> f64 {
        let tr = self.ramp_time;
        if t < tr { self.speed * t / tr } else { self.speed }
    }
}
