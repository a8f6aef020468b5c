//! The error type of protok-fx: every message names the file, the object and the value at
//! fault.
use std::path::PathBuf;

/// Result with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Everything that can go wrong loading or running an effect.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A problem at a place in an effect file (syntax, a missing field, a bad value, an
    /// unknown program or target name).
    #[error("{}:{line}:{column}: {message}", file.display())]
    At {
        /// The effect (or included) file.
        file: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What was wrong and what was expected.
        message: String,
    },
    /// An effect file or include could not be read.
    #[error("cannot read {}: {source}", file.display())]
    Io {
        /// The file.
        file: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// No effect of that name.
    #[error("unknown effect `{name}`; the built-in effects are: {}", valid.join(", "))]
    UnknownEffect {
        /// The name asked for.
        name: String,
        /// The names that exist.
        valid: Vec<String>,
    },
    /// No technique of that name in the effect.
    #[error("effect `{effect}` has no technique `{name}`; its techniques are: {}", valid.join(", "))]
    UnknownTechnique {
        /// The effect.
        effect: String,
        /// The name asked for.
        name: String,
        /// The techniques it has.
        valid: Vec<String>,
    },
    /// A technique was asked for (or every technique needs) a capability this pipeline
    /// lacks.
    #[error("effect `{effect}`: technique `{technique}` needs {missing}, which this pipeline does not have")]
    Unsupported {
        /// The effect.
        effect: String,
        /// The technique.
        technique: String,
        /// The first missing capability.
        missing: String,
    },
    /// No parameter of that name.
    #[error("effect `{effect}` has no parameter `{name}`; its parameters are: {}", valid.join(", "))]
    UnknownParameter {
        /// The effect.
        effect: String,
        /// The name asked for.
        name: String,
        /// The parameters it has.
        valid: Vec<String>,
    },
    /// A value of the wrong type for a parameter.
    #[error("parameter `{name}` is a {expected}, not a {got}")]
    ParameterType {
        /// The parameter.
        name: String,
        /// Its declared type.
        expected: &'static str,
        /// The type of the value given.
        got: &'static str,
    },
    /// A value that does not parse as the parameter's type.
    #[error("parameter `{name}` ({ty}): cannot read `{value}`: {why}")]
    BadValue {
        /// The parameter.
        name: String,
        /// Its declared type.
        ty: &'static str,
        /// The text given.
        value: String,
        /// What was expected.
        why: String,
    },
    /// A `--set` argument without `=`.
    #[error("`{0}` is not of the form name=value")]
    BadAssignment(String),
    /// A texture parameter names neither a built-in texture nor a readable image.
    #[error("texture parameter `{name}`: {why}")]
    Texture {
        /// The parameter.
        name: String,
        /// Why it could not be made.
        why: String,
    },
    /// A program needed something the pass does not provide.
    #[error("pass `{pass}`, program `{program}`: {why}")]
    Program {
        /// The pass.
        pass: String,
        /// The program.
        program: String,
        /// What is missing.
        why: String,
    },
    /// The pipeline refused a draw.
    #[error(transparent)]
    Pipeline(#[from] protok::Error),
    /// A scene could not be made.
    #[error(transparent)]
    Scene(#[from] protok_scene::Error),
}
