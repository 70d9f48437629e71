//! The error type of CLI commands: what went wrong and whether it was the input's fault
//! (exit code 2) or a runtime failure (exit code 1).

use std::error::Error;

/// Whose fault a failure is; decides the exit code.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorClass {
    /// Bad input: a file, argument or profile that cannot be used. Exit code 2.
    BadInput,
    /// A failure while running: I/O, network, hardware, a safety stop. Exit code 1.
    Runtime,
}

/// A command's failure: its class and the error with its cause chain.
#[derive(Debug)]
pub struct CommandError {
    /// Whose fault it is.
    pub class: ErrorClass,
    /// The error; its `source()` chain is printed as causes.
    pub error: Box<dyn Error + Send + Sync + 'static>,
}

impl CommandError {
    /// A bad-input failure (exit code 2).
    pub fn input(error: impl Into<Box<dyn Error + Send + Sync + 'static>>) -> Self {
        Self { class: ErrorClass::BadInput, error: error.into() }
    }

    /// A runtime failure (exit code 1).
    pub fn runtime(error: impl Into<Box<dyn Error + Send + Sync + 'static>>) -> Self {
        Self { class: ErrorClass::Runtime, error: error.into() }
    }

    /// The process exit code for this failure.
    pub fn exit_code(&self) -> u8 {
        match self.class {
            ErrorClass::BadInput => 2,
            ErrorClass::Runtime => 1,
        }
    }

    /// `error: <what>` followed by one `  caused by: <cause>` line per source, except a source
    /// its error already prints at the end of its own message (`...: <cause>`).
    pub fn report(&self) -> String {
        let mut out = format!("error: {}", self.error);
        let mut last = self.error.to_string();
        let mut source = self.error.source();
        while let Some(s) = source {
            let text = s.to_string();
            if !last.ends_with(&format!(": {text}")) {
                out.push_str(&format!("\n  caused by: {text}"));
            }
            last = text;
            source = s.source();
        }
        out
    }
}

impl std::fmt::Display for CommandError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.error)
    }
}

/// Result of a CLI command.
pub type CommandResult = Result<(), CommandError>;

#[cfg(test)]
mod tests {
    use super::CommandError;

    #[derive(Debug, thiserror::Error)]
    enum Inner {
        #[error("unexpected end of file")]
        Eof,
    }

    #[derive(Debug, thiserror::Error)]
    enum Outer {
        #[error("cannot decode the image: {0}")]
        Inline(#[source] Inner),
        #[error("cannot decode the image")]
        Separate(#[source] Inner),
    }

    #[test]
    fn a_cause_already_in_the_message_is_not_repeated() {
        let r = CommandError::input(Outer::Inline(Inner::Eof)).report();
        assert_eq!(r, "error: cannot decode the image: unexpected end of file");
        let r = CommandError::input(Outer::Separate(Inner::Eof)).report();
        assert_eq!(r, "error: cannot decode the image\n  caused by: unexpected end of file");
    }
}
