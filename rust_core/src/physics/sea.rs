//! Irregular seas (docs/model.md#irregular-seas): a wave spectrum (Pierson–Moskowitz or JONSWAP in
//! DNV-RP-C205's forms), its seeded random-phase realisation as a sum of harmonic components, and the
//! ship's heave through a heave response amplitude operator (RAO). Long-crested, linear waves.

use std::f64::consts::TAU;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A sea state's wave spectrum, one-sided, in angular frequency: S(ω), m²·s.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WaveSpectrum {
    /// S_PM(ω) = 5/16 Hs² ωp⁴ ω⁻⁵ exp(−5/4 (ω/ωp)⁻⁴) (DNV-RP-C205 §3.5.5.1).
    PiersonMoskowitz { hs_m: f64, tp_s: f64 },
    /// S_J(ω) = A_γ S_PM(ω) γ^exp(−(ω − ωp)² / (2 σ² ωp²)), A_γ = 1 − 0.287 ln γ, σ = 0.07 below the peak
    /// and 0.09 above (DNV-RP-C205 §3.5.5.2); γ = 1 is Pierson–Moskowitz.
    Jonswap { hs_m: f64, tp_s: f64, gamma: f64 },
}

impl WaveSpectrum {
    pub fn peak_period_s(&self) -> f64 {
        match *self {
            WaveSpectrum::PiersonMoskowitz { tp_s, .. } | WaveSpectrum::Jonswap { tp_s, .. } => tp_s,
        }
    }

    pub fn density_m2_s(&self, omega_rad_s: f64) -> f64 {
        let (hs, tp, gamma) = match *self {
            WaveSpectrum::PiersonMoskowitz { hs_m, tp_s } => (hs_m, tp_s, 1.0),
            WaveSpectrum::Jonswap { hs_m, tp_s, gamma } => (hs_m, tp_s, gamma),
        };
        if omega_rad_s <= 0.0 {
            return 0.0;
        }
        let wp = TAU / tp;
        let ratio = omega_rad_s / wp;
        let pm = 5.0 / 16.0 * hs * hs * wp.powi(4) * omega_rad_s.powi(-5) * (-1.25 * ratio.powi(-4)).exp();
        if gamma == 1.0 {
            return pm;
        }
        let sigma = if omega_rad_s <= wp { 0.07 } else { 0.09 };
        let peak = (-(omega_rad_s - wp).powi(2) / (2.0 * sigma * sigma * wp * wp)).exp();
        (1.0 - 0.287 * gamma.ln()) * pm * gamma.powf(peak)
    }
}

/// The band the components cover, as multiples of the peak frequency: below half of it the spectrum holds
/// less than 1e-7 of its energy, above six times 0.1 %.
pub const BAND_OF_PEAK: [f64; 2] = [0.5, 6.0];

/// A heave RAO: the ship's heave per unit wave amplitude and its phase lead, by wave period, interpolated
/// linearly in the period and held at the table's ends (so the phases must not wrap at ±180° between
/// points).
#[derive(Debug, Clone, PartialEq)]
pub struct HeaveRao {
    pub period_s: Vec<f64>,
    pub amplitude_ratio: Vec<f64>,
    pub phase_rad: Vec<f64>,
}

impl HeaveRao {
    /// (|H|, arg H) at the wave period `period_s`.
    pub fn at(&self, period_s: f64) -> (f64, f64) {
        let p = &self.period_s;
        let last = p.len() - 1;
        if period_s <= p[0] {
            return (self.amplitude_ratio[0], self.phase_rad[0]);
        }
        if period_s >= p[last] {
            return (self.amplitude_ratio[last], self.phase_rad[last]);
        }
        let i = p.partition_point(|&x| x <= period_s) - 1;
        let f = (period_s - p[i]) / (p[i + 1] - p[i]);
        let lerp = |v: &[f64]| v[i] + f * (v[i + 1] - v[i]);
        (lerp(&self.amplitude_ratio), lerp(&self.phase_rad))
    }
}

/// One harmonic of a realised sea: elevation a cos(ω t + φ), and the heave it causes.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Component {
    omega_rad_s: f64,
    amplitude_m: f64,
    phase_rad: f64,
    heave_amplitude_m: f64,
    heave_phase_rad: f64,
}

/// A realised irregular sea: `count` components, one in each equal band of [`BAND_OF_PEAK`], each at a
/// frequency drawn uniformly inside its band (so the record does not repeat after 2π/Δω, DNV-RP-C205
/// §3.3.2) with amplitude √(2 S(ω) Δω) and a phase drawn uniformly, all from `seed`.
#[derive(Debug, Clone, PartialEq)]
pub struct IrregularSea {
    components: Vec<Component>,
}

impl IrregularSea {
    pub fn new(spectrum: &WaveSpectrum, rao: &HeaveRao, count: usize, seed: u64) -> Self {
        let wp = TAU / spectrum.peak_period_s();
        let (lo, hi) = (BAND_OF_PEAK[0] * wp, BAND_OF_PEAK[1] * wp);
        let width = (hi - lo) / count as f64;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let components = (0..count)
            .map(|i| {
                let omega = lo + (i as f64 + rng.random::<f64>()) * width;
                let phase = TAU * rng.random::<f64>();
                let amplitude = (2.0 * spectrum.density_m2_s(omega) * width).sqrt();
                let (ratio, lead) = rao.at(TAU / omega);
                Component {
                    omega_rad_s: omega,
                    amplitude_m: amplitude,
                    phase_rad: phase,
                    heave_amplitude_m: ratio * amplitude,
                    heave_phase_rad: phase + lead,
                }
            })
            .collect();
        IrregularSea { components }
    }

    /// The wave elevation at the ship, m, and its rate, m/s.
    pub fn elevation(&self, t_s: f64) -> (f64, f64) {
        self.sum(t_s, |c| (c.amplitude_m, c.phase_rad))
    }

    /// The ship's heave, m, and its rate, m/s.
    pub fn heave(&self, t_s: f64) -> (f64, f64) {
        self.sum(t_s, |c| (c.heave_amplitude_m, c.heave_phase_rad))
    }

    /// Σ a cos(ω t + φ) and its rate, with each component's (a, φ) as `pick` takes them.
    fn sum(&self, t_s: f64, pick: impl Fn(&Component) -> (f64, f64)) -> (f64, f64) {
        self.components.iter().fold((0.0, 0.0), |(z, v), c| {
            let (a, phase) = pick(c);
            let (s, co) = (c.omega_rad_s * t_s + phase).sin_cos();
            (z + a * co, v - a * c.omega_rad_s * s)
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const THREE_HOURS_S: f64 = 3.0 * 3600.0;

    fn unit_rao() -> HeaveRao {
        HeaveRao { period_s: vec![1.0, 100.0], amplitude_ratio: vec![1.0, 1.0], phase_rad: vec![0.0, 0.0] }
    }

    /// ∫ ωⁿ S(ω) dω by the midpoint rule on a fine grid to 50 ωp: the input spectrum's own moments.
    fn spectrum_moment(s: &WaveSpectrum, n: i32) -> f64 {
        let wp = TAU / s.peak_period_s();
        let (lo, hi, steps) = (0.05 * wp, 50.0 * wp, 400_000);
        let h = (hi - lo) / steps as f64;
        (0..steps).map(|i| lo + (i as f64 + 0.5) * h).map(|w| w.powi(n) * s.density_m2_s(w) * h).sum()
    }

    /// The realised record's periodogram moments m₋₁ and m₀ up to 7 ωp (past the components' 6 ωp), from
    /// samples every 0.4 s of a 3 h record (a plain DFT at the record's own frequency spacing).
    fn record_moments(sea: &IrregularSea, wp: f64) -> [f64; 2] {
        let dt = 0.4;
        let n = (THREE_HOURS_S / dt) as usize;
        let samples: Vec<f64> = (0..n).map(|k| sea.elevation(k as f64 * dt).0).collect();
        let d_omega = TAU / (n as f64 * dt);
        let mut moments = [0.0; 2];
        let bins = (7.0 * wp / d_omega) as usize;
        for j in 1..bins {
            let omega = j as f64 * d_omega;
            // One rotation per sample: the DFT term at ω by recurrence, exact to rounding.
            let (step_s, step_c) = (omega * dt).sin_cos();
            let (mut s, mut c, mut re, mut im) = (0.0f64, 1.0f64, 0.0, 0.0);
            for &x in &samples {
                re += x * c;
                im -= x * s;
                (s, c) = (s * step_c + c * step_s, c * step_c - s * step_s);
            }
            // One-sided density: 2 |X|² dt / (N) per unit ω, times the bin width.
            let power = 2.0 * (re * re + im * im) * dt / (n as f64 * TAU) * d_omega;
            moments[0] += power / omega;
            moments[1] += power;
        }
        moments
    }

    #[test]
    fn the_spectra_hold_their_significant_height() {
        // DNV's A_γ normalises JONSWAP to about its Hs: within 1 % for γ from 1 to 7 (DNV-RP-C205 §3.5.5.2).
        for gamma in [1.0, 2.0, 3.3, 5.0, 7.0] {
            let s = WaveSpectrum::Jonswap { hs_m: 4.0, tp_s: 10.0, gamma };
            let hs = 4.0 * spectrum_moment(&s, 0).sqrt();
            eprintln!("JONSWAP gamma {gamma}: 4 sqrt(m0) = {hs:.4} m for Hs 4 m");
            assert!((hs / 4.0 - 1.0).abs() < 0.01, "gamma {gamma}: Hs {hs}");
        }
        let pm = WaveSpectrum::PiersonMoskowitz { hs_m: 2.5, tp_s: 8.0 };
        let same = WaveSpectrum::Jonswap { hs_m: 2.5, tp_s: 8.0, gamma: 1.0 };
        for w in [0.3, 0.785, 1.2, 3.0] {
            assert_eq!(pm.density_m2_s(w), same.density_m2_s(w));
        }
        // Pierson–Moskowitz's closed form: m₀ = Hs²/16 exactly.
        assert!((spectrum_moment(&pm, 0) / (2.5f64.powi(2) / 16.0) - 1.0).abs() < 1e-4);
    }

    #[test]
    fn a_three_hour_record_has_the_input_hs_and_tp_within_3_percent() {
        // Hs = 4 √m₀ of the record; Tp from the record's energy period m₋₁/m₀ · 2π and the input spectrum's
        // own ratio of Tp to it (a moment ratio, so no peak is picked from a noisy periodogram).
        for (spectrum, seed) in [
            (WaveSpectrum::Jonswap { hs_m: 4.0, tp_s: 10.0, gamma: 3.3 }, 1),
            (WaveSpectrum::PiersonMoskowitz { hs_m: 2.5, tp_s: 8.0 }, 2),
            (WaveSpectrum::Jonswap { hs_m: 6.0, tp_s: 12.0, gamma: 1.5 }, 3),
        ] {
            let sea = IrregularSea::new(&spectrum, &unit_rao(), 200, seed);
            let wp = TAU / spectrum.peak_period_s();
            let [m_1, m0] = record_moments(&sea, wp);
            let (hs_in, tp_in) = match spectrum {
                WaveSpectrum::PiersonMoskowitz { hs_m, tp_s } | WaveSpectrum::Jonswap { hs_m, tp_s, .. } => {
                    (hs_m, tp_s)
                }
            };
            let hs = 4.0 * m0.sqrt();
            let tp_over_te = tp_in / (TAU * spectrum_moment(&spectrum, -1) / spectrum_moment(&spectrum, 0));
            let tp = TAU * m_1 / m0 * tp_over_te;
            eprintln!("{spectrum:?}, seed {seed}: Hs {hs:.4} m, Tp {tp:.4} s");
            assert!((hs / hs_in - 1.0).abs() < 0.03, "{spectrum:?}: Hs {hs} against {hs_in}");
            assert!((tp / tp_in - 1.0).abs() < 0.03, "{spectrum:?}: Tp {tp} against {tp_in}");
        }
    }

    #[test]
    fn the_heave_is_the_elevation_through_the_rao() {
        let spectrum = WaveSpectrum::Jonswap { hs_m: 3.0, tp_s: 9.0, gamma: 3.3 };
        let same = IrregularSea::new(&spectrum, &unit_rao(), 64, 7);
        for t in [0.0, 13.7, 1000.0] {
            assert_eq!(same.heave(t), same.elevation(t));
        }
        // A quarter period's lead on one harmonic: the heave is half the elevation a quarter period later.
        let lead = HeaveRao {
            period_s: vec![1.0, 100.0],
            amplitude_ratio: vec![0.5, 0.5],
            phase_rad: vec![std::f64::consts::FRAC_PI_2; 2],
        };
        let (one, one_plain) =
            (IrregularSea::new(&spectrum, &lead, 1, 7), IrregularSea::new(&spectrum, &unit_rao(), 1, 7));
        let quarter_s = std::f64::consts::FRAC_PI_2 / one.components[0].omega_rad_s;
        for t in [0.0, 13.7, 1000.0] {
            assert!((one.heave(t).0 - 0.5 * one_plain.elevation(t + quarter_s).0).abs() < 1e-9, "lead at {t}");
        }
        // A constant ratio: the heave is that times the elevation; the heave's rate is the derivative of
        // its heave (checked by a central difference).
        let rao = HeaveRao { period_s: vec![1.0, 100.0], amplitude_ratio: vec![0.5, 0.5], phase_rad: vec![0.0, 0.0] };
        let half = IrregularSea::new(&spectrum, &rao, 64, 7);
        for t in [0.0, 13.7, 1000.0] {
            assert!((half.heave(t).0 - 0.5 * same.elevation(t).0).abs() < 1e-12);
            let h = 1e-5;
            let fd = (half.heave(t + h).0 - half.heave(t - h).0) / (2.0 * h);
            assert!((fd - half.heave(t).1).abs() < 1e-6, "rate at {t}");
        }
        // The same seed, the same sea; another, another.
        assert_eq!(IrregularSea::new(&spectrum, &rao, 64, 7), half);
        assert_ne!(IrregularSea::new(&spectrum, &rao, 64, 8).heave(10.0), half.heave(10.0));
    }

    #[test]
    fn the_rao_interpolates_in_period_and_holds_its_ends() {
        let rao =
            HeaveRao { period_s: vec![4.0, 8.0, 16.0], amplitude_ratio: vec![0.0, 0.8, 1.0], phase_rad: vec![0.0; 3] };
        assert_eq!(rao.at(2.0).0, 0.0);
        assert!((rao.at(6.0).0 - 0.4).abs() < 1e-12);
        assert!((rao.at(12.0).0 - 0.9).abs() < 1e-12);
        assert_eq!(rao.at(40.0).0, 1.0);
    }
}
