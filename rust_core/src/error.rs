//! Errors of the core. Every bad input names its source, its dotted key, the value and what is allowed,
//! so the bindings can raise them unchanged as Python exceptions.

use std::fmt;

/// One thing wrong with an input: where it is, what it holds and what would be accepted.
#[derive(Debug, Clone, PartialEq)]
pub struct Problem {
    /// Dotted key path, e.g. `sediment.n` or `controls[2].t_s`.
    pub key: String,
    /// The offending value as written, or empty when the problem is the key itself.
    pub value: String,
    /// What is allowed instead.
    pub allowed: String,
}

/// A configuration or scenario that cannot be used, with every problem found in it.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigError {
    /// The file (or `<scenario>` for an in-memory table) the problems are in.
    pub source_name: String,
    pub problems: Vec<Problem>,
}

impl ConfigError {
    pub fn single(
        source_name: impl Into<String>,
        key: impl Into<String>,
        value: impl Into<String>,
        allowed: impl Into<String>,
    ) -> Self {
        ConfigError {
            source_name: source_name.into(),
            problems: vec![Problem { key: key.into(), value: value.into(), allowed: allowed.into() }],
        }
    }
}

impl fmt::Display for Problem {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.value.is_empty() {
            write!(f, "{}: {}", one_line(&self.key), self.allowed)
        } else {
            write!(f, "{} = {}: {}", one_line(&self.key), shown(&self.value), self.allowed)
        }
    }
}

/// Longest value a message shows whole; a longer one is cut, with its length.
const SHOWN_CHARS: usize = 80;

/// A value as a message shows it: a number to 6 significant digits (`1e+300`, not 301 digits), a long
/// text cut with its length, on one line. The records keep the value as given.
pub fn shown(value: &str) -> String {
    if let Ok(x) = value.parse::<f64>() {
        // An integer is shown whole up to 64 bits' digits (a count or a seed is read digit by digit).
        let integer = value.trim_start_matches('-').bytes().all(|b| b.is_ascii_digit());
        if x.is_finite() && value.len() > if integer { 20 } else { 12 } {
            return significant(x);
        }
    }
    let line = one_line(value);
    let count = line.chars().count();
    if count <= SHOWN_CHARS {
        return line;
    }
    let head: String = line.chars().take(SHOWN_CHARS - 20).collect();
    format!("{head}... ({count} characters)")
}

/// `x` to 6 significant digits, trailing zeros dropped; in exponent form outside [1e-4, 1e6).
pub fn significant(x: f64) -> String {
    let a = x.abs();
    if a != 0.0 && !(1e-4..1e6).contains(&a) {
        let s = format!("{x:.5e}");
        let (mantissa, exponent) = s.split_once('e').unwrap_or((&s, "0"));
        let mantissa = mantissa.trim_end_matches('0').trim_end_matches('.');
        return format!("{mantissa}e{exponent}");
    }
    let digits = (5 - a.log10().floor().max(-5.0) as i32).max(0) as usize;
    let s = format!("{x:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Text kept on one line: line breaks shown as `\n`, so that an error stays the one line the CLI prints.
fn one_line(text: &str) -> String {
    text.replace('\r', "\\r").replace('\n', "\\n")
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.problems.as_slice() {
            [one] => write!(f, "{}: {}", self.source_name, one),
            // One line, as every error the CLI prints: the problems one after another. The list, one per
            // line, is `deepsea --verbose`'s, and the records are ConfigError.errors() in Python.
            many => {
                write!(f, "{}: {} problems: ", self.source_name, many.len())?;
                for (i, p) in many.iter().enumerate() {
                    write!(f, "{}{}", if i == 0 { "" } else { "; " }, p)?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for ConfigError {}

/// Everything the core can report to a caller.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error("{0}")]
    Config(#[from] ConfigError),
    /// A run that produced a non-finite or runaway state; the message says when and what.
    #[error("{0}")]
    Simulation(String),
}

pub type Result<T> = std::result::Result<T, Error>;

/// The message a panic carried (its `String` or `&str` payload), for the places that turn a panic into a
/// reported error: the bindings and a sweep's episodes.
pub fn panic_message(panic: &(dyn std::any::Any + Send)) -> String {
    panic
        .downcast_ref::<String>()
        .cloned()
        .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_else(|| "unknown panic".to_string())
}

#[cfg(test)]
mod tests {
    use super::shown;

    #[test]
    fn values_are_shown_short_and_on_one_line() {
        assert_eq!(shown("1e300"), "1e300");
        assert_eq!(shown(&1e300.to_string()), "1e300");
        assert_eq!(shown("754.4000000000001"), "754.4");
        assert_eq!(shown("0.30000000000000004"), "0.3");
        assert_eq!(shown("-123456.78901234"), "-123457");
        assert_eq!(shown("0.000012345678901"), "1.23457e-5");
        assert_eq!(shown("42"), "42");
        assert_eq!(shown("1099511627776"), "1099511627776");
        assert_eq!(shown("1180591620717411303424"), "1.18059e21");
        assert_eq!(shown("a\nb"), "a\\nb");
        let long = "x".repeat(200_000);
        let s = shown(&long);
        assert!(s.ends_with("... (200000 characters)") && s.len() < 100, "{s}");
    }
}
