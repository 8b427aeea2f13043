//! The error for invalid input, shared by the library and the file reader.

/// Invalid input: which field, and what is wrong with it.
///
/// `field` uses the problem file's JSON path notation (`contacts[2].normal`,
/// `external_wrench.force`, `friction_margin`), so that a library caller and
/// a file user read the same message.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{field}: {problem}")]
pub struct InputError {
    /// The offending field, as a JSON path.
    pub field: String,
    /// What is wrong with it, in a few words.
    pub problem: String,
}

impl InputError {
    /// An error for `field` saying `problem`.
    pub fn new(field: impl Into<String>, problem: impl Into<String>) -> InputError {
        InputError {
            field: field.into(),
            problem: problem.into(),
        }
    }

    /// The same error with `prefix` put in front of its field path
    /// (`contacts[2]` + `normal` gives `contacts[2].normal`).
    pub fn within(mut self, prefix: &str) -> InputError {
        self.field = if self.field.is_empty() {
            prefix.to_string()
        } else if self.field.starts_with('[') {
            format!("{prefix}{}", self.field)
        } else {
            format!("{prefix}.{}", self.field)
        };
        self
    }
}
