//! The mining ship (docs/model.md#mining-ship, the paper's §4): kinematic. Heave (16) z = z_a sin(2πt/T), or
//! that of an irregular sea through the ship's heave RAO ([`super::sea`], docs/model.md#irregular-seas);
//! surge and sway follow the commanded horizontal velocity through the dynamic-positioning system, modelled
//! as a first-order lag with speed and acceleration limits. Roll, pitch and yaw are not modelled.

use nalgebra::Vector3;

use super::sea::{HeaveRao, IrregularSea, WaveSpectrum};
use crate::config::{SeaSpectrum, ShipConfig};

#[derive(Debug, Clone, PartialEq)]
pub struct Ship {
    pub config: ShipConfig,
    /// The irregular sea's realisation (None in the regular sea of (16)).
    sea: Option<IrregularSea>,
    /// Horizontal position of the hang-off point (x, y), m.
    pub horizontal_m: [f64; 2],
    /// Horizontal velocity (x, y), m/s.
    pub velocity_m_s: [f64; 2],
}

impl Ship {
    pub fn new(c: &ShipConfig, x_m: f64, y_m: f64) -> Self {
        let sea = &c.sea;
        let spectrum = match sea.spectrum {
            SeaSpectrum::Regular => None,
            SeaSpectrum::PiersonMoskowitz => Some(WaveSpectrum::PiersonMoskowitz { hs_m: sea.hs_m, tp_s: sea.tp_s }),
            SeaSpectrum::Jonswap => Some(WaveSpectrum::Jonswap { hs_m: sea.hs_m, tp_s: sea.tp_s, gamma: sea.gamma }),
        };
        let sea = spectrum.map(|s| {
            let rao = HeaveRao {
                period_s: c.heave_rao.period_s.clone(),
                amplitude_ratio: c.heave_rao.amplitude_ratio.clone(),
                phase_rad: c.heave_rao.phase_deg.iter().map(|d| d.to_radians()).collect(),
            };
            IrregularSea::new(&s, &rao, sea.components, sea.seed)
        });
        Ship { config: c.clone(), sea, horizontal_m: [x_m, y_m], velocity_m_s: [0.0, 0.0] }
    }

    /// The ramp's envelope r(t) = (1 − cos(π t / T_r)) / 2 until T_r, then 1, and its rate. Starting the
    /// heave at full speed (sin starts at its steepest) would kick the lift pipe's axial mode.
    fn ramp(&self, t_s: f64) -> (f64, f64) {
        if self.config.heave_ramp_s <= 0.0 || t_s >= self.config.heave_ramp_s {
            return (1.0, 0.0);
        }
        let a = std::f64::consts::PI / self.config.heave_ramp_s;
        (0.5 * (1.0 - (a * t_s).cos()), 0.5 * a * (a * t_s).sin())
    }

    /// The irregular sea's heave and its rate under the ramp: one sum of its components for both.
    fn irregular_heave(&self, sea: &IrregularSea, t_s: f64) -> (f64, f64) {
        let (r, dr) = self.ramp(t_s);
        let (z, v) = sea.heave(t_s);
        (r * z, dr * z + r * v)
    }

    pub fn heave_m(&self, t_s: f64) -> f64 {
        if let Some(sea) = &self.sea {
            return self.irregular_heave(sea, t_s).0;
        }
        let (r, _) = self.ramp(t_s);
        r * self.config.heave_amplitude_m * (std::f64::consts::TAU * t_s / self.config.heave_period_s).sin()
    }

    pub fn heave_rate_m_s(&self, t_s: f64) -> f64 {
        if let Some(sea) = &self.sea {
            return self.irregular_heave(sea, t_s).1;
        }
        let (r, dr) = self.ramp(t_s);
        let w = std::f64::consts::TAU / self.config.heave_period_s;
        self.config.heave_amplitude_m * (dr * (w * t_s).sin() + r * w * (w * t_s).cos())
    }

    /// Hang-off point at time `t_s` (the current horizontal position, heave at `t_s`).
    pub fn hang_off(&self, t_s: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (z, vz) = match &self.sea {
            Some(sea) => self.irregular_heave(sea, t_s),
            None => (self.heave_m(t_s), self.heave_rate_m_s(t_s)),
        };
        (
            Vector3::new(self.horizontal_m[0], self.horizontal_m[1], z),
            Vector3::new(self.velocity_m_s[0], self.velocity_m_s[1], vz),
        )
    }

    /// Moves the ship over `dt_s` towards the commanded velocity; returns whether the command was
    /// beyond the speed limit (and so clipped).
    pub fn advance(&mut self, command_m_s: [f64; 2], dt_s: f64) -> bool {
        let norm = command_m_s[0].hypot(command_m_s[1]);
        let clipped = norm > self.config.max_speed_m_s;
        let scale = if clipped { self.config.max_speed_m_s / norm } else { 1.0 };
        let target = [command_m_s[0] * scale, command_m_s[1] * scale];
        let blend = if self.config.dp_time_constant_s > 0.0 {
            1.0 - (-dt_s / self.config.dp_time_constant_s).exp()
        } else {
            1.0
        };
        let mut change = [(target[0] - self.velocity_m_s[0]) * blend, (target[1] - self.velocity_m_s[1]) * blend];
        let change_norm = change[0].hypot(change[1]);
        let max_change = self.config.max_acceleration_m_s2 * dt_s;
        if change_norm > max_change {
            change = [change[0] * max_change / change_norm, change[1] * max_change / change_norm];
        }
        let old = self.velocity_m_s;
        self.velocity_m_s = [old[0] + change[0], old[1] + change[1]];
        // Trapezoidal position update: exact for the piecewise-linear velocity the lag produces per step.
        self.horizontal_m[0] += 0.5 * (old[0] + self.velocity_m_s[0]) * dt_s;
        self.horizontal_m[1] += 0.5 * (old[1] + self.velocity_m_s[1]) * dt_s;
        clipped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ship() -> Ship {
        let c = crate::test_support::paper_config();
        Ship::new(&c.ship, 0.0, 0.0)
    }

    #[test]
    fn heave_is_harmonic_after_its_ramp() {
        let s = ship();
        let quarter = s.config.heave_period_s / 4.0;
        let after = s.config.heave_ramp_s + 4.0 * s.config.heave_period_s;
        assert!((s.heave_m(after + quarter) - s.config.heave_amplitude_m).abs() < 1e-9);
        assert!(s.heave_m(0.0).abs() < 1e-12 && s.heave_rate_m_s(0.0).abs() < 1e-12, "starts at rest");
        let h = 1e-6;
        for t in [1.0, 0.5 * s.config.heave_ramp_s, after + 1.0] {
            let fd = (s.heave_m(t + h) - s.heave_m(t - h)) / (2.0 * h);
            assert!((fd - s.heave_rate_m_s(t)).abs() < 1e-6, "rate at {t}");
        }
    }

    #[test]
    fn an_irregular_sea_heaves_the_ship_through_its_rao_after_the_ramp() {
        let mut c = crate::test_support::paper_config().ship;
        c.sea.spectrum = crate::config::SeaSpectrum::Jonswap;
        c.sea.hs_m = 4.0;
        let s = Ship::new(&c, 0.0, 0.0);
        assert!(s.heave_m(0.0).abs() < 1e-12 && s.heave_rate_m_s(0.0).abs() < 1e-12, "starts at rest");
        let rao = HeaveRao {
            period_s: c.heave_rao.period_s.clone(),
            amplitude_ratio: c.heave_rao.amplitude_ratio.clone(),
            phase_rad: c.heave_rao.phase_deg.iter().map(|d| d.to_radians()).collect(),
        };
        let spectrum = WaveSpectrum::Jonswap { hs_m: 4.0, tp_s: c.sea.tp_s, gamma: c.sea.gamma };
        let sea = IrregularSea::new(&spectrum, &rao, c.sea.components, c.sea.seed);
        let h = 1e-6;
        for t in [0.5 * c.heave_ramp_s, c.heave_ramp_s + 100.0, 5000.0] {
            if t >= c.heave_ramp_s {
                assert_eq!(s.heave_m(t), sea.heave(t).0);
            }
            let fd = (s.heave_m(t + h) - s.heave_m(t - h)) / (2.0 * h);
            assert!((fd - s.heave_rate_m_s(t)).abs() < 1e-6, "rate at {t}");
        }
        // The regular sea is (16) whatever the sea's other keys hold.
        let mut regular = c.clone();
        regular.sea.spectrum = crate::config::SeaSpectrum::Regular;
        assert_eq!(Ship::new(&regular, 0.0, 0.0).heave_m(100.0), ship().heave_m(100.0));
    }

    #[test]
    fn dp_lag_reaches_command_and_respects_limits() {
        let mut s = ship();
        s.config.max_acceleration_m_s2 = 1e9;
        let dt = 0.01;
        let steps = (s.config.dp_time_constant_s / dt).round() as usize;
        for _ in 0..steps {
            assert!(!s.advance([0.5, 0.0], dt));
        }
        let expected = 0.5 * (1.0 - (-1.0f64).exp());
        assert!((s.velocity_m_s[0] - expected).abs() < 1e-9, "one time constant: {:?}", s.velocity_m_s);
        let mut s = ship();
        assert!(s.advance([3.0, 4.0], 1.0), "5 m/s is beyond the limit and flagged");
        let dv = s.velocity_m_s[0].hypot(s.velocity_m_s[1]);
        assert!(dv <= s.config.max_acceleration_m_s2 * 1.0 + 1e-12);
    }
}
