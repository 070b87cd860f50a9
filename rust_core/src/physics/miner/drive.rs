//! The track drives: each sprocket's speed follows its clipped command through a first-order lag and an
//! acceleration limit.

use super::{Miner, StepInfo};

impl Miner {
    /// First-order lag towards the clipped command, then the acceleration limit; exact for the lag.
    pub(super) fn advance_drive(&mut self, command_m_s: [f64; 2], dt_s: f64) -> StepInfo {
        let p = &self.params;
        let mut info = StepInfo::default();
        let blend = if p.drive_time_constant_s > 0.0 { 1.0 - (-dt_s / p.drive_time_constant_s).exp() } else { 1.0 };
        let max_change = p.drive_max_acceleration_m_s2 * dt_s;
        for (speed, &command) in self.state.track_speed_m_s.iter_mut().zip(command_m_s.iter()) {
            let target = command.clamp(-p.drive_max_speed_m_s, p.drive_max_speed_m_s);
            info.command_clipped |= target != command;
            let change = ((target - *speed) * blend).clamp(-max_change, max_change);
            *speed += change;
        }
        info
    }
}
