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
            write!(f, "{}: {}", self.key, self.allowed)
        } else {
            write!(f, "{} = {}: {}", self.key, self.value, self.allowed)
        }
    }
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
